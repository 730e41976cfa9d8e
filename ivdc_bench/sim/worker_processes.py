"""How the bench's worker processes start: they die with their parent and leave signals to it.

Used by the executor's simulation pools and the report's figure workers alike.
"""

from __future__ import annotations

import os
import signal
import sys

#: prctl option of Linux: the signal a process gets when its parent dies.
PR_SET_PDEATHSIG = 1


def worker_init(parent_pid: int | None = None) -> None:
    """Pool worker start: die with the parent (SIGKILL on its death, Linux), leave Ctrl-C to it,
    and end quietly when the parent terminates it (SIGTERM back to the default action: a worker
    forked from the CLI inherits its handler, which would raise KeyboardInterrupt and print a
    traceback from the worker while the parent stops).

    ``parent_pid`` is the process that made the pool, when it is the worker's parent: a worker
    whose parent is already another process (that one died) exits at once. None for a worker
    forked by a server process (multiprocessing's forkserver, which itself ends with its client).
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if sys.platform.startswith("linux"):
        import ctypes

        try:
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
        except (OSError, AttributeError):
            pass
    if parent_pid is not None and os.getppid() != parent_pid:   # the parent died before prctl took effect
        os._exit(1)
