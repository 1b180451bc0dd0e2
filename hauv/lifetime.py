"""A child process that ends with the launcher that started it, however the launcher ends.

hauv-sitl passes its PID to both children (`--parent PID`). On Linux the kernel sends the
child SIGTERM when its parent dies (prctl PR_SET_PDEATHSIG), so a `kill -9` of hauv-sitl
leaves no autopilot or sim holding its ports; the child's own SIGTERM handler then ends it
cleanly. Elsewhere, and as a second line, the child's loop asks `orphaned()` on its idle path.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import signal
import sys

PR_SET_PDEATHSIG = 1  # linux/prctl.h


def end_with_parent(parent_pid: int) -> None:
    """Be sent SIGTERM when process parent_pid (this one's parent) ends; SIGTERM at once if
    it has already gone (its death came before this call)."""
    if sys.platform.startswith("linux"):
        with contextlib.suppress(OSError, AttributeError):  # no prctl: orphaned() still tells
            ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, int(signal.SIGTERM))
    if orphaned(parent_pid):
        os.kill(os.getpid(), signal.SIGTERM)


def orphaned(parent_pid: int | None) -> bool:
    """True if this process's parent is no longer parent_pid (None: no parent to watch)."""
    return parent_pid is not None and os.getppid() != parent_pid
