"""Benchmark of BVH input/output: a 100,000-frame BVH read against plain ``numpy.loadtxt``.

The file is generated in a temporary folder (never committed) by repeating the motion rows of
a real BVH (MotionBuilder's ``16_15.bvh`` from the shared data, else the sample ``16_15.amc``
converted).  Reported, all measured in this run (best of ``--repeat``, one core):

- ``read_bvh``: text -> Motion (hierarchy, header, every row checked, non-finite refused);
- ``loadtxt``: ``numpy.loadtxt`` of the same rows only (no hierarchy, no checks): the floor;
- ``load``: ``mocapgeo.io.load`` of the file (includes reading it from disk);
- ``write_bvh`` of the motion and ``to_bvh`` of the 16_15 ASF/AMC take;
- ``read_bvh`` and ``loadtxt`` again on a file of as many rows of the sample ``16_15.amc`` as
  ``write_bvh`` writes them: shortest round-trip form, up to 17 significant digits (the case
  that needs the compiled reader's Eisel-Lemire path);
- ``read_bvh`` through each reader (``loadtxt``, the compiled one of ``io/_fastparse.py``),
  and fresh Python processes loading each file with the default choice and with the compiled
  reader forced (numba's start-up is then part of the time);
- the compiled row reader's one-off costs in a fresh process: importing it (numba) and its
  first call, compiling (empty cache) and loading the cached machine code.

    .venv/bin/python bench/io.py [--frames 100000] [--repeat 3]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time

from mocapgeo.threads import single_blas_thread

single_blas_thread()              # one BLAS thread, as the command line runs (before numpy)

import numpy as np
from _paths import ROOT, SAMPLES, SHARED

sys.path.insert(0, str(ROOT))
SOURCE_BVH = os.path.join(SHARED, "bvh", "cmu-imusim-motionbuilder", "16_15.bvh")
SAMPLE_AMC = os.path.join(SAMPLES, "16_15.amc")
#: the target for reading the 100,000-frame file
TARGET_S = 1.0


def best(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def big_bvh(folder: str, frames: int, text: str | None = None,
            name: str = "big.bvh") -> tuple[str, str]:
    """Write a ``frames``-row BVH into ``folder`` by repeating the rows of BVH ``text``
    (default: the source file); returns (path, its rows only as text)."""
    from mocapgeo.io import load, read_text
    from mocapgeo.io.bvh import write_bvh

    if text is None and os.path.isfile(SOURCE_BVH):
        text = read_text(SOURCE_BVH)
    elif text is None:
        text = write_bvh(load(SAMPLE_AMC))
    lines = text.split("\n")
    at = next(i for i, ln in enumerate(lines) if ln.strip().lower().startswith("frame time"))
    head = [ln for ln in lines[:at + 1]]
    rows = [ln for ln in lines[at + 1:] if ln.strip()]
    rows = (rows * (frames // len(rows) + 1))[:frames]
    head = [f"Frames: {frames}" if ln.strip().lower().startswith("frames") else ln
            for ln in head]
    body = "\n".join(rows) + "\n"
    path = os.path.join(folder, name)
    with open(path, "w") as fh:
        fh.write("\n".join(head) + "\n" + body)
    return path, body


#: run in a fresh Python: import the compiled row reader, then its first call on a tiny block
_PROBE = ("import time; t = time.perf_counter(); from mocapgeo.io._fastparse import parse_rows; "
          "t1 = time.perf_counter(); parse_rows(b'1 2.5', 2, 1); "
          "print(t1 - t, time.perf_counter() - t1)")
#: run in a fresh Python: import mocapgeo.io and load sys.argv[1] (compiled reader forced: argv[2])
_FRESH_LOAD = ("import sys, time; t = time.perf_counter(); from mocapgeo.io import bvh, load; "
               "bvh.COLD_MIN_BYTES = 0 if sys.argv[2] == 'forced' else bvh.COLD_MIN_BYTES; "
               "load(sys.argv[1]); "
               "print(time.perf_counter() - t, time.process_time())")


def _fresh(code: str, *args: str, env: dict | None = None) -> list[float]:
    import subprocess

    out = subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True,
                         cwd=ROOT, check=True, env={**os.environ, **(env or {})}).stdout
    return [float(x) for x in out.split()]


def kernel_costs(tmp: str) -> str:
    """Import and first-call times of the compiled row reader in fresh Pythons, as text:
    with an empty numba cache (compiling) and with the cache that run left."""
    env = {"NUMBA_CACHE_DIR": os.path.join(tmp, "numba-cache")}
    imp, cold = _fresh(_PROBE, env=env)
    _, cached = _fresh(_PROBE, env=env)
    return f"import {imp:.3f} s, first call {cold:.3f} s compiling, {cached:.3f} s cached"


def fresh_load(path: str, repeat: int) -> str:
    """Best wall time of a fresh Python importing mocapgeo.io and loading ``path``, with the
    reader chosen by the default policy and with the compiled reader forced."""
    def run(mode: str) -> str:
        times = [_fresh(_FRESH_LOAD, path, mode) for _ in range(repeat)]
        return (f"{min(t[0] for t in times):.3f} s "
                f"({min(t[1] for t in times):.3f} s CPU)")

    return f"default choice {run('default')}, compiled reader forced {run('forced')}"


def read_both_ways(text: str, path: str, repeat: int) -> tuple[float, float]:
    """Best read_bvh times of ``text`` through ``loadtxt`` and through the compiled reader."""
    from mocapgeo.io import bvh
    from mocapgeo.io._fastparse import parse_rows

    parse_rows(b"1", 1, 1)  # load the machine code before timing
    fast_rows, cold = bvh._fast_rows, bvh.COLD_MIN_BYTES
    try:
        bvh._fast_rows = lambda *a: None
        t_slow = best(lambda: bvh.read_bvh(text, path), repeat)
        bvh._fast_rows, bvh.COLD_MIN_BYTES = fast_rows, 0
        t_fast = best(lambda: bvh.read_bvh(text, path), repeat)
    finally:
        bvh._fast_rows, bvh.COLD_MIN_BYTES = fast_rows, cold
    return t_slow, t_fast


def _verdict(t: float) -> str:
    return f"target <= {TARGET_S:g} s: {'met' if t <= TARGET_S else 'MISSED'}"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=100_000)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)

    from mocapgeo.io import load, read_text
    from mocapgeo.io.bvh import read_bvh, write_bvh
    from mocapgeo.body.convert import to_bvh

    with tempfile.TemporaryDirectory() as tmp:
        path, body = big_bvh(tmp, args.frames)
        text = read_text(path)
        size_mb = len(text) / 1e6
        rows = body.split("\n")
        t_loadtxt = best(lambda: np.loadtxt(rows, comments=None, ndmin=2), args.repeat)
        # first, as a fresh process chooses (numba not loaded yet)
        t_read = best(lambda: read_bvh(text, path), args.repeat)
        t_load = best(lambda: load(path), args.repeat)
        t_slow, t_fast = read_both_ways(text, path, args.repeat)
        motion = read_bvh(text, path)
        t_write = best(lambda: write_bvh(motion), 1)
        fresh = fresh_load(path, args.repeat)
        # the AMC converted: full-precision angles, written with up to 17 significant digits
        path_w, body_w = big_bvh(tmp, args.frames, write_bvh(load(SAMPLE_AMC)), "ours.bvh")
        written = read_text(path_w)
        wrows = body_w.split("\n")
        t_loadtxt_w = best(lambda: np.loadtxt(wrows, comments=None, ndmin=2), args.repeat)
        t_slow_w, t_fast_w = read_both_ways(written, path_w, args.repeat)
        size_w = len(written) / 1e6
        fresh_w = fresh_load(path_w, args.repeat)
        costs = kernel_costs(tmp)
    amc = load(SAMPLE_AMC)
    t_conv = best(lambda: to_bvh(amc), args.repeat)
    print(f"BVH of {args.frames} frames x {motion.skeleton.n_channels} channels "
          f"({size_mb:.1f} MB), source {'16_15.bvh' if os.path.isfile(SOURCE_BVH) else '16_15.amc'}")
    print(f"  numpy.loadtxt of the rows   {t_loadtxt:7.3f} s   (baseline)")
    print(f"  read_bvh (text -> Motion)   {t_read:7.3f} s   ratio {t_read / t_loadtxt:5.2f}"
          f"   {_verdict(t_read)}   (reader as a fresh process chooses)")
    print(f"    through loadtxt           {t_slow:7.3f} s   ratio {t_slow / t_loadtxt:5.2f}")
    print(f"    compiled reader           {t_fast:7.3f} s   ratio {t_fast / t_loadtxt:5.2f}"
          f"   {_verdict(t_fast)}")
    print(f"  load (file -> Motion)       {t_load:7.3f} s   ratio {t_load / t_loadtxt:5.2f}")
    print(f"  write_bvh                   {t_write:7.3f} s   ratio {t_write / t_loadtxt:5.2f}")
    print(f"  fresh python, import + load: {fresh}")
    print(f"16_15.amc as write_bvh writes it, rows repeated to {args.frames} frames "
          f"({size_w:.1f} MB, up to 17 significant digits)")
    print(f"  numpy.loadtxt of the rows   {t_loadtxt_w:7.3f} s   (baseline)")
    print(f"  read_bvh through loadtxt    {t_slow_w:7.3f} s   ratio {t_slow_w / t_loadtxt_w:5.2f}")
    print(f"  read_bvh, compiled reader   {t_fast_w:7.3f} s   ratio {t_fast_w / t_loadtxt_w:5.2f}")
    print(f"  fresh python, import + load: {fresh_w}")
    print(f"compiled row reader in a fresh python: {costs}")
    print(f"to_bvh of 16_15.amc ({amc.n_frames} frames, 31 joints): {t_conv * 1e3:.1f} ms")
    return 0


if __name__ == "__main__":
    sys.exit(main())
