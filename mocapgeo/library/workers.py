"""Worker processes that end with the run that started them.

A ``-j`` pool must not outlive its parent: a batch scheduler's SIGTERM, a Ctrl-C or a SIGKILL
of the parent would otherwise leave the workers (and the forkserver) running, holding the
caller's stdout and stderr open.  Three measures:

- :func:`start_worker` (the pool's initializer) makes a worker ignore SIGINT (the parent
  handles Ctrl-C and stops the pool), asks the kernel to SIGKILL it when its parent process
  dies (``PR_SET_PDEATHSIG`` on Linux), and starts a watchdog thread that ends it once the run's
  main process is gone (every platform; it also covers the forkserver outliving that process);
- :func:`stop_pool` cancels the queued blocks and terminates the workers, instead of waiting
  for the blocks in flight, when the parent is interrupted;
- finished blocks are stored by the parent as they come (the pair cache), so a rerun resumes.
"""

from __future__ import annotations

import ctypes
import os
import signal
import sys
import threading
import time

#: seconds between two looks of a worker's watchdog at the run's main process
WATCHDOG_SECONDS = 0.5
#: prctl(2) option: the signal a process receives when its parent dies (linux/prctl.h)
PR_SET_PDEATHSIG = 1


def start_worker(main_pid: int) -> None:
    """Set up a pool worker of the run whose main process is ``main_pid`` (see the module)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if sys.platform.startswith("linux"):
        _die_with_parent()
    threading.Thread(target=_watch, args=(main_pid,), name="mocapgeo-watchdog",
                     daemon=True).start()


def _die_with_parent() -> None:
    """SIGKILL from the kernel when this process's parent dies (Linux prctl; best effort)."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    except (OSError, AttributeError):
        pass


def _watch(main_pid: int) -> None:
    """End this process (no cleanup: the parent owns every output) once ``main_pid`` is gone."""
    while _alive(main_pid):
        time.sleep(WATCHDOG_SECONDS)
    os._exit(1)


def _alive(pid: int) -> bool:
    """Whether process ``pid`` runs: exists and, where /proc tells, is no zombie (a killed
    parent that its own parent has not reaped yet has ended all the same)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        pass
    try:
        with open(f"/proc/{pid}/stat", "rb") as fh:
            stat = fh.read()
    except OSError:
        return True                   # no /proc here: existing is all that can be told
    state = stat[stat.rfind(b")") + 2:][:1]
    return state not in (b"Z", b"X")


def stop_pool(pool) -> None:
    """Cancel what ``pool`` (a ProcessPoolExecutor) has queued and terminate its workers now."""
    processes = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for p in processes:
        try:
            p.terminate()
        except (OSError, ValueError):
            pass
    for p in processes:
        try:
            p.join(timeout=WATCHDOG_SECONDS * 4)
        except (OSError, ValueError, AssertionError):
            pass
