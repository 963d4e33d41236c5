"""Running the command line on hostile input, inside resource limits, and checking the verdict.

Every case runs ``python -m mocapgeo ...`` in a child whose memory (RLIMIT_DATA) and CPU time
(RLIMIT_CPU) are capped, with a wall-clock guard for hangs (a FIFO costs no CPU).  RLIMIT_DATA
rather than RLIMIT_AS: numba's LLVM reserves address space it never touches.
"""

from __future__ import annotations

import hashlib
import os
import resource
import signal
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SAMPLES = ROOT / "data" / "samples"
#: the bounds of every hostile case: it ends within 10 s of CPU and 500 MB
MEMORY_BYTES = 500 * 2**20
CPU_SECONDS = 10
#: wall-clock guard against a hang (generous: the machine may be loaded)
WALL_SECONDS = 300


def limits(memory: int = MEMORY_BYTES, cpu: int = CPU_SECONDS, file_size: int | None = None):
    """A preexec_fn capping the child's memory, CPU seconds and (optionally) file size."""

    def apply():
        resource.setrlimit(resource.RLIMIT_DATA, (memory, memory))
        resource.setrlimit(resource.RLIMIT_CPU, (cpu, cpu))
        if file_size is not None:
            signal.signal(signal.SIGXFSZ, signal.SIG_IGN)   # EFBIG instead of a kill
            resource.setrlimit(resource.RLIMIT_FSIZE, (file_size, file_size))

    return apply


def env() -> dict:
    return {**os.environ, "PYTHONPATH": str(ROOT), "NO_COLOR": "1"}


def run(*args, cwd=None, stdin=None, stdout=subprocess.PIPE, memory=MEMORY_BYTES,
        cpu=CPU_SECONDS, file_size=None, input_bytes=None) -> subprocess.CompletedProcess:
    """``mocapgeo *args`` within the bounds; stdout/stderr as bytes."""
    return subprocess.run([sys.executable, "-m", "mocapgeo", *map(str, args)], cwd=cwd,
                          stdin=stdin, stdout=stdout, stderr=subprocess.PIPE, input=input_bytes,
                          env=env(), timeout=WALL_SECONDS, check=False,
                          preexec_fn=limits(memory, cpu, file_size))


def state(folder) -> dict:
    """Every file under ``folder`` (hidden ones too) -> (sha256, mode, mtime_ns); FIFOs and
    links by their kind and target, never opened."""
    out = {}
    for dirpath, dirs, files in os.walk(folder):
        for name in dirs + files:
            p = os.path.join(dirpath, name)
            st = os.lstat(p)
            if os.path.islink(p):
                out[p] = ("link", os.readlink(p))
            elif os.path.isfile(p):
                out[p] = (hashlib.sha256(Path(p).read_bytes()).hexdigest(), st.st_mode,
                          st.st_mtime_ns)
            elif os.path.isdir(p):
                out[p] = ("dir", st.st_mode)
            else:
                out[p] = ("special", st.st_mode)
    return out


#: the line a first run prints before it compiles the alignment kernels
KERNELS_NOTICE = "mocapgeo: compiling kernels"


def assert_refused(r: subprocess.CompletedProcess, names, code: int = 1) -> str:
    """Exit ``code``, one line on stderr ``mocapgeo: ...`` naming each of ``names``, no
    traceback; returns the line."""
    err = r.stderr.decode("utf-8", "replace")
    assert r.returncode == code, (r.returncode, err[-2000:])
    assert "Traceback" not in err, err[-2000:]
    # the first run's notice that kernels compile is a message, not part of the error
    lines = [s for s in err.strip().splitlines() if not s.startswith(KERNELS_NOTICE)]
    assert len(lines) == 1, err[-2000:]
    assert lines[0].startswith("mocapgeo: "), lines
    for n in [names] if isinstance(names, str) else names:
        assert str(n) in lines[0], (n, lines[0])
    return lines[0]


def assert_refused_cleanly(folder, args, names, code: int = 1, **kw) -> str:
    """Run ``args`` in ``folder``: refused (see :func:`assert_refused`) and nothing written or
    changed there."""
    before = state(folder)
    r = run(*args, cwd=folder, **kw)
    line = assert_refused(r, names, code)
    assert state(folder) == before
    return line
