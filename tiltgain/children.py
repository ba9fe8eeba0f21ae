"""Child processes that end with their parent.

A forked child (a local study worker, a plot child) waits on a pipe or a queue whose other
end its siblings inherited too, so when the parent is killed with SIGKILL (which it cannot
pass on) the child would wait for ever. :func:`exit_with_parent` makes it watch its parent
and exit within half a second of it.
"""

from __future__ import annotations

import os
import signal
import threading
import time

__all__ = ["exit_with_parent"]

POLL_S = 0.5
"""How often the child looks at its parent [s]."""


def exit_with_parent(parent: int, terminate_at_once: bool = True) -> None:
    """In a child process: exit (status 1, no clean-up) once ``parent`` is no longer this
    process's parent, checked every :data:`POLL_S` on a daemon thread (at once when it is
    already gone); SIGTERM ends the child at once again (the command line's handler, which
    the fork copied, would make it an interrupt to catch), unless ``terminate_at_once`` is
    False (a child with a SIGTERM handler of its own, installed before)."""
    if terminate_at_once:
        signal.signal(signal.SIGTERM, signal.SIG_DFL)   # the parent's turns it into Ctrl-C
    if os.getppid() != parent:
        os._exit(1)

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(POLL_S)
        os._exit(1)

    threading.Thread(target=watch, name="tiltgain-parent-watch", daemon=True).start()
