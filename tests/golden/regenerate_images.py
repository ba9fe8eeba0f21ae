"""Regenerate the baseline images of tests/test_plot_images.py from the bundled files.

Run from the repository root after a deliberate change of a figure (or of the model), then look
at every image before committing it::

    python tests/golden/regenerate_images.py

Each baseline is a PNG one command writes (:data:`IMAGES`: baseline name -> command and the
file of its output folder).
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).with_name("images")

IMAGES: dict[str, tuple[list[str], str]] = {
    "bode_three_gains.png": (["bode", "configs/clever.yaml", "--speed", "30", "--gain", "0",
                              "--gain", "0.2", "--gain", "0.4"], "bode.png"),
    "sweep_schedule.png": (["sweep", "configs/clever.yaml", "-q"], "schedule.png"),
    "sweep_bode_030kmh.png": (["sweep", "configs/clever.yaml", "-q"], "bode_030kmh.png"),
    "paper_schedule.png": (["sweep", "configs/clever-paper.yaml", "-q"], "schedule.png"),
}
"""Baseline name -> (tiltgain arguments, run from the repository root; the file it writes)."""


def render(args: list[str], name: str, folder: Path) -> Path:
    """Run ``tiltgain args --out folder`` and return the path of ``name`` in it."""
    subprocess.run([sys.executable, "-m", "tiltgain", *args, "--out", str(folder)], cwd=ROOT,
                   check=True, stdout=subprocess.DEVNULL)
    return folder / name


def main() -> None:
    HERE.mkdir(exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        for baseline, (args, name) in IMAGES.items():
            shutil.copyfile(render(args, name, Path(tmp) / baseline), HERE / baseline)
            print(f"wrote {HERE / baseline}")


if __name__ == "__main__":
    main()
