"""Imported by the pool's forkserver only (``multiprocessing.set_forkserver_preload``, see
:class:`pushlab.engine.executor.LocalPool`): the forkserver asks the kernel to end it when
the process that started it dies (Linux PR_SET_PDEATHSIG). Its workers end with it
(:func:`pushlab.engine.executor.die_with_parent`), so a campaign killed with SIGKILL leaves
no process behind, even while its workers are still starting. Anywhere else (the variable
names another parent) importing it does nothing."""

from __future__ import annotations

import ctypes
import os
import signal
import sys

POOL_PARENT_ENV = "PUSHLAB_POOL_PARENT"
"""The pid of the process that starts the pool, set in its environment for the forkserver."""
PR_SET_PDEATHSIG = 1
"""prctl(2) option: the signal a process gets when its parent dies."""


def die_with_parent_linux() -> None:
    """SIGKILL this process when its parent dies (Linux; elsewhere nothing)."""
    if sys.platform.startswith("linux"):
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)


if os.environ.get(POOL_PARENT_ENV) == str(os.getppid()):
    die_with_parent_linux()
