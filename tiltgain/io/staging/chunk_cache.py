"""The finished chunks of a study, kept so that an interrupted study resumes where it stopped.

Every finished chunk is saved at once as ``<folder>/<chunk key>.npz`` (written to a temporary
name and renamed, so a file that exists is complete). A rerun of the same study finds the
chunks already done by their content address (:attr:`tiltgain.design.study.Chunk.key`: study
digest and vehicle digests) and runs only the rest, whichever executor ran them before. A file
that cannot be read, or holds arrays of the wrong shape, counts as not done.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from ...design.study import ChunkResult
from ...errors import OutputError

__all__ = ["ChunkCache"]


class ChunkCache:
    """The chunk files of one study in ``folder`` (created by :meth:`open`).

    Parameters
    ----------
    folder : Path
        Where the chunk files are kept, e.g. ``OUT/.tiltgain-chunks``.
    """

    def __init__(self, folder: Path):
        self.folder = Path(folder)

    def path(self, key: str) -> Path:
        """The file of the chunk with address ``key``."""
        return self.folder / f"{key}.npz"

    def open(self) -> None:
        """Create the folder.

        Raises
        ------
        OutputError
            Naming the folder, when it cannot be created.
        """
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise OutputError(str(self.folder), f"cannot create ({exc.strerror})") from None

    def load(self, key: str, vehicles: int, speeds: int, checks: int) -> ChunkResult | None:
        """The finished chunk ``key`` of ``vehicles`` × ``speeds`` (and ``checks`` non-linear
        checks), or None when it is not there or cannot be used (then it is run again)."""
        import numpy as np

        path = self.path(key)
        if not path.exists():
            return None
        try:
            with np.load(path) as z:
                r = ChunkResult(K_dtheta=z["K_dtheta"], status=z["status"],
                                excess_db=z["excess_db"], dfz_ratio=z["dfz_ratio"],
                                metrics=z["metrics"] if "metrics" in z.files else None)
        except (OSError, ValueError, KeyError, EOFError):
            return None  # unreadable: run it again
        if r.K_dtheta.shape != (vehicles, speeds):
            return None
        if checks and (r.metrics is None or r.metrics.shape[:2] != (vehicles, checks)):
            return None
        return r

    def save(self, key: str, result: ChunkResult) -> None:
        """Keep a finished chunk: written under a temporary name, then renamed into place."""
        import numpy as np

        fd, tmp = tempfile.mkstemp(prefix=".chunk-", suffix=".npz", dir=self.folder)
        try:
            arrays = {"K_dtheta": result.K_dtheta, "status": result.status,
                      "excess_db": result.excess_db, "dfz_ratio": result.dfz_ratio}
            if result.metrics is not None:
                arrays["metrics"] = result.metrics
            with os.fdopen(fd, "wb") as fh:
                np.savez(fh, **arrays)  # type: ignore[arg-type]
            os.replace(tmp, self.path(key))
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
