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


# -- big skeletons --------------------------------------------------------------------------

def chain_asf(n: int, axis: str = "0 0 0") -> str:
    """The sample skeleton's header with n bones in one chain (root -> b0 -> b1 -> ...), each
    with this ``axis`` (CMU skeletons have one on every bone)."""
    text = (SAMPLES / "16.asf").read_text()
    head = text[:text.index(":bonedata")]
    bones = "".join(f"  begin\n     id {i + 1}\n     name b{i}\n     direction 0 1 0\n"
                    f"     length 1\n     axis {axis} XYZ\n    dof rx\n  end\n" for i in range(n))
    chain = "  root b0\n" + "".join(f"  b{i} b{i + 1}\n" for i in range(n - 1))
    return head + ":bonedata\n" + bones + ":hierarchy\n  begin\n" + chain + "  end\n"


def chain_amc(n: int, frames: int) -> str:
    """``frames`` frames of the :func:`chain_asf` root and its n bones."""
    out = [":FULLY-SPECIFIED", ":DEGREES"]
    for f in range(1, frames + 1):
        out += [str(f), "root 0 0 0 0 0 0"] + [f"b{i} {(i * f) % 7}" for i in range(n)]
    return "\n".join(out) + "\n"


def big_bvh(n: int, shape: str, frames: int) -> str:
    """A BVH of n joints: ``chain`` (each joint the child of the one before, an End Site at
    the end) or ``leaves`` (n - 1 leaves without End Site under the root, zero offsets: each
    needs a synthetic End Site from the skeleton's height)."""
    rot = "CHANNELS 3 Zrotation Xrotation Yrotation"
    out = ["HIERARCHY", "ROOT Hips", "{", "OFFSET 0 0 0",
           "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"]
    if shape == "chain":
        for i in range(n - 1):
            out += [f"JOINT j{i}", "{", "OFFSET 0 1 0", rot]
        out += ["End Site", "{", "OFFSET 0 1 0", "}"] + ["}"] * n
    else:
        for i in range(n - 1):
            out += [f"JOINT j{i}", "{", "OFFSET 0 0 0", rot, "}"]
        out += ["}"]
    out += ["MOTION", f"Frames: {frames}", "Frame Time: 0.0083333"]
    out += [" ".join(str((k * f) % 5) for k in range(3 * n + 3)) for f in range(frames)]
    return "\n".join(out) + "\n"
