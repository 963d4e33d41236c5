"""Worker processes that end with the run that started them.

A ``-j`` pool must not outlive its parent: a batch scheduler's SIGTERM, a Ctrl-C or a SIGKILL
of the parent would otherwise leave the workers (and the forkserver) running, holding the
caller's stdout and stderr open.  Every ``-j`` pool is made by :func:`worker_pool`, with
three measures:

- :func:`start_worker` (the pool's initializer) makes a worker ignore SIGINT (the parent
  handles Ctrl-C and stops the pool), unwind its task on SIGTERM, asks the kernel to SIGKILL
  it when its parent process dies (``PR_SET_PDEATHSIG`` on Linux), and starts a watchdog
  thread that ends it once the run's main process is gone (every platform; it also covers the
  forkserver outliving that process);
- :func:`stop_pool` cancels the queued tasks and terminates the workers, instead of waiting
  for the tasks in flight, when the parent is interrupted (the SIGTERM unwinds a worker's task,
  so an output it was writing leaves no temporary file, and ends the worker; a SIGTERM that
  lands while numba compiles, inside a callback from C where an exception would be dropped,
  is sent again a moment later);
- finished work is kept by the parent as it comes (the distance pairs in their cache), so a
  rerun resumes.
"""

from __future__ import annotations

import ctypes
import multiprocessing
import os
import signal
import sys
import threading
import time
from concurrent.futures import ProcessPoolExecutor

#: seconds between two looks of a worker's watchdog at the run's main process
WATCHDOG_SECONDS = 0.5
#: prctl(2) option: the signal a process receives when its parent dies (linux/prctl.h)
PR_SET_PDEATHSIG = 1
#: exit status of a worker ended by SIGTERM (128 + the signal number)
EXIT_TERMINATED = 128 + signal.SIGTERM


class _Pool(ProcessPoolExecutor):
    """A ProcessPoolExecutor whose tasks run under :func:`_run_task`."""

    def submit(self, fn, /, *args, **kwargs):
        return super().submit(_run_task, fn, *args, **kwargs)


def worker_pool(workers: int, initializer=None, initargs: tuple = (), *,
                fork: bool = False) -> ProcessPoolExecutor:
    """A pool of ``workers`` processes that end with this run (see the module): each worker
    runs :func:`start_worker`, then ``initializer(*initargs)`` if given.  Functions and
    arguments must be picklable (module-level functions).

    Workers start from a forkserver on POSIX (spawned elsewhere), or with ``fork`` by forking
    this process on Linux: quicker (nothing to import again), and safe only for a parent that
    has started no threads yet (a batch that has only listed its inputs).
    """
    if fork and sys.platform.startswith("linux"):
        ctx = multiprocessing.get_context("fork")
    else:
        ctx = multiprocessing.get_context("forkserver" if os.name == "posix" else "spawn")
    return _Pool(max_workers=workers, mp_context=ctx, initializer=_start,
                 initargs=(os.getpid(), initializer, initargs))


def _start(main_pid: int, initializer, initargs: tuple) -> None:
    start_worker(main_pid)
    if initializer is not None:
        initializer(*initargs)


#: this worker's state: running a task, told to stop (mutated here only)
_STATE = {"task": False, "stopping": False}


class _Stopped(BaseException):
    """Raised in a worker's task by SIGTERM, to unwind it."""


#: seconds before SIGTERM is sent again to a worker that got it inside the JIT compiler
RESEND_SECONDS = 0.05
#: packages whose Python code may run as a callback from C (numba's compiler writing its
#: cache through llvmlite): an exception raised there is printed and dropped, not propagated
_CALLBACK_PACKAGES = (f"{os.sep}llvmlite{os.sep}", f"{os.sep}numba{os.sep}")


def _in_compiler(frame) -> bool:
    while frame is not None:
        if any(part in frame.f_code.co_filename for part in _CALLBACK_PACKAGES):
            return True
        frame = frame.f_back
    return False


def _on_sigterm(signum, frame) -> None:
    _STATE["stopping"] = True
    if not _STATE["task"]:
        os._exit(EXIT_TERMINATED)
    if _in_compiler(frame):
        # unwinding from here would be lost; ask again once the compiler is done
        threading.Timer(RESEND_SECONDS, os.kill, (os.getpid(), signal.SIGTERM)).start()
        return
    raise _Stopped()


def _run_task(fn, *args, **kwargs):
    """``fn(*args, **kwargs)`` in a worker; once SIGTERM has unwound it, the worker ends (an
    interrupted task's result is of no use, and the next task must not start)."""
    if _STATE["stopping"]:
        os._exit(EXIT_TERMINATED)
    _STATE["task"] = True
    try:
        return fn(*args, **kwargs)
    except BaseException:
        if _STATE["stopping"]:
            os._exit(EXIT_TERMINATED)
        raise
    finally:
        _STATE["task"] = False


def start_worker(main_pid: int) -> None:
    """Set up a pool worker of the run whose main process is ``main_pid`` (see the module)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _on_sigterm)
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
