"""Benchmark of reading BVH motion blocks: numpy's parsers against a compiled (numba) one.

Rows read, each as text -> (F, C) float64, every value checked bit for bit against Python's
``float()`` (correctly rounded):

- a 100,000-frame BVH made in a temporary folder by repeating the rows of MotionBuilder's
  ``16_15.bvh`` from the shared data (6 significant digits), else of the sample;
- the sample ``16_15.amc`` as ``write_bvh`` writes it (shortest round-trip form, up to 17
  significant digits), repeated to as many frames;
- each shipped sample (``data/samples/*.amc``) as ``write_bvh`` writes it, as it is.

Readers: ``numpy.loadtxt`` (what ``read_bvh`` uses), ``numpy.fromstring(sep=" ")``,
``numpy.array(text.split(), float)``, and the compiled decimal parser that mocapgeo carried in
``io/_fastparse.py`` (Clinger's fast path and Eisel-Lemire), read from the last commit that
has it (``--baseline``), timed after its machine code is loaded.  Then ``read_bvh`` of the big
file, and in fresh Pythons: importing ``mocapgeo.io`` and loading it, and importing numba and
the compiled parser (the start-up a process pays before the compiled parser can run).

All times are CPU seconds (best of ``--repeat``), so a busy machine slows them little.

    .venv/bin/python bench/io.py [--frames 100000] [--repeat 3] [--results]

``--results`` writes the tables to docs/results/io.md.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
from _history import module_at
from _paths import ROOT, SAMPLES, SHARED, publish

sys.path.insert(0, str(ROOT))

from mocapgeo.io import load, read_text
from mocapgeo.io.bvh import read_bvh, write_bvh

SOURCE_BVH = SHARED / "bvh" / "cmu-imusim-motionbuilder" / "16_15.bvh"
SAMPLE_AMC = SAMPLES / "16_15.amc"
RESULTS = ROOT / "docs" / "results" / "io.md"
#: the compiled parser's module, as it was before numpy's parser replaced it
FASTPARSE = "mocapgeo/io/_fastparse.py"


def cpu(fn, repeat: int):
    """(best CPU seconds of ``repeat`` calls, the last result)."""
    best, out = float("inf"), None
    for _ in range(repeat):
        t = time.process_time()
        out = fn()
        best = min(best, time.process_time() - t)
    return best, out


def split_bvh(text: str) -> tuple[list[str], list[str]]:
    """(header lines up to ``Frame Time``, motion rows) of BVH ``text``."""
    lines = text.split("\n")
    at = next(i for i, ln in enumerate(lines) if ln.strip().lower().startswith("frame time"))
    return lines[:at + 1], [ln for ln in lines[at + 1:] if ln.strip()]


def repeated(text: str, frames: int) -> tuple[str, str]:
    """(BVH text, its rows' text) with the rows of ``text`` repeated to ``frames`` rows."""
    head, rows = split_bvh(text)
    rows = (rows * (frames // len(rows) + 1))[:frames]
    head = [f"Frames: {frames}" if ln.strip().lower().startswith("frames") else ln
            for ln in head]
    body = "\n".join(rows) + "\n"
    return "\n".join(head) + "\n" + body, body


def baseline_commit() -> str:
    """The last commit holding FASTPARSE (HEAD if this tree still has it)."""
    if (ROOT / FASTPARSE).exists():
        return "HEAD"
    gone = subprocess.run(["git", "log", "-1", "--format=%H", "--diff-filter=D", "--",
                           FASTPARSE], cwd=ROOT, check=True, capture_output=True,
                          text=True).stdout.strip()
    return f"{gone}~1"


def readers(fastparse):
    """name -> function(rows text, columns) -> (F, C) float64."""
    def compiled(body, cols):
        out = fastparse.parse_rows(body.encode("ascii"), cols, body.count("\n") + 1)
        if out is None:
            raise ValueError("the compiled parser gave up")
        return out

    return {
        "numpy.loadtxt": lambda body, cols: np.loadtxt(body.split("\n")[:-1], comments=None,
                                                       ndmin=2, dtype=np.float64),
        "numpy.fromstring": lambda body, cols: np.fromstring(body, sep=" ").reshape(-1, cols),
        "numpy.array(split)": lambda body, cols: np.array(body.split(), dtype=np.float64
                                                          ).reshape(-1, cols),
        "compiled (numba)": compiled,
    }


def measure(label: str, body: str, funcs: dict, repeat: int) -> list[str]:
    """Table rows: each reader's CPU time, its ratio to loadtxt, whether every bit is right."""
    cols = len(body.split("\n", 1)[0].split())
    exact = np.array([float(t) for t in body.split()]).reshape(-1, cols)
    rows, base = [], None
    for name, fn in funcs.items():
        t, out = cpu(lambda fn=fn: fn(body, cols), repeat)
        base = t if base is None else base
        same = out.shape == exact.shape and np.array_equal(out.view(np.int64),
                                                           exact.view(np.int64))
        rows.append(f"| {label} | {name} | {t:.3f} | {t / base:.2f} | "
                    f"{'yes' if same else 'NO'} |")
    return rows


def fresh(code: str, *args: str) -> float:
    """CPU seconds a fresh Python reports for ``code`` (its last printed number)."""
    out = subprocess.run([sys.executable, "-c", code, *args], cwd=ROOT, check=True,
                         capture_output=True, text=True,
                         env={**os.environ, "PYTHONPATH": str(ROOT)}).stdout
    return float(out.split()[-1])


#: a fresh Python: import mocapgeo.io and load argv[1]; prints its CPU seconds
FRESH_LOAD = ("import time; from mocapgeo.io import load; import sys; load(sys.argv[1]); "
              "print(time.process_time())")
#: a fresh Python: import numba and the compiled parser (folder argv[1]), parse a tiny block
FRESH_NUMBA = ("import sys, time; sys.path.insert(0, sys.argv[1]); "
               "from baseline_fastparse import parse_rows; parse_rows(b'1 2.5', 2, 1); "
               "print(time.process_time())")
#: a fresh Python that only starts (the floor of both)
FRESH_EMPTY = "import time; print(time.process_time())"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=100_000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--baseline", default=None, help="commit of the compiled parser")
    ap.add_argument("--results", action="store_true", help=f"write {RESULTS.relative_to(ROOT)}")
    args = ap.parse_args(argv)

    commit = subprocess.run(["git", "rev-parse", args.baseline or baseline_commit()], cwd=ROOT,
                            check=True, capture_output=True, text=True).stdout.strip()
    fastparse = module_at(commit, FASTPARSE, "baseline_fastparse")
    fastparse.parse_rows(b"1 2.5", 2, 1)          # compile or load its machine code first
    funcs = readers(fastparse)
    source = read_text(SOURCE_BVH) if SOURCE_BVH.is_file() else write_bvh(load(SAMPLE_AMC))
    big_text, big = repeated(source, args.frames)
    _, ours = repeated(write_bvh(load(SAMPLE_AMC)), args.frames)
    src_name = SOURCE_BVH.name if SOURCE_BVH.is_file() else "16_15.amc"
    table = ["| rows | reader | CPU s | / loadtxt | every bit right |",
             "| --- | --- | ---: | ---: | --- |"]
    table += measure(f"{args.frames} frames of {src_name} ({len(big) / 1e6:.0f} MB)", big,
                     funcs, args.repeat)
    table += measure(f"{args.frames} frames, 17 digits ({len(ours) / 1e6:.0f} MB)", ours,
                     funcs, args.repeat)
    for amc in sorted(SAMPLES.glob("*.amc")):
        _, rows = split_bvh(write_bvh(load(str(amc))))
        body = "\n".join(rows) + "\n"
        table += measure(f"sample {amc.stem} ({len(rows)} frames)", body, funcs, args.repeat)

    t_read, _ = cpu(lambda: read_bvh(big_text, "big.bvh"), args.repeat)
    t_loadtxt, _ = cpu(lambda: funcs["numpy.loadtxt"](big, len(big.split("\n", 1)[0].split())),
                       args.repeat)
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "big.bvh")
        with open(path, "w") as fh:
            fh.write(big_text)
        empty = min(fresh(FRESH_EMPTY) for _ in range(args.repeat))
        t_fresh = min(fresh(FRESH_LOAD, path) for _ in range(args.repeat)) - empty
    kernel = ROOT / "build" / f"baseline-{commit[:7]}"
    t_numba = min(fresh(FRESH_NUMBA, str(kernel)) for _ in range(args.repeat)) - empty
    whole = [
        "| step | CPU s |", "| --- | ---: |",
        f"| numpy.loadtxt of the rows of the {args.frames}-frame file | {t_loadtxt:.3f} |",
        f"| read_bvh of the file's text (hierarchy, header, rows, checks) | {t_read:.3f} |",
        (f"| fresh Python: import mocapgeo.io, load the file (less an empty start) | "
         f"{t_fresh:.3f} |"),
        (f"| fresh Python: import numba and the compiled parser, first call (cached code) | "
         f"{t_numba:.3f} |"),
    ]
    text = "\n".join(["# Reading BVH motion blocks", "",
                      (f"Measured by `bench/io.py` (compiled parser of commit {commit[:12]};"
                       f" numpy {np.__version__}; CPU seconds, best of {args.repeat})."), "",
                      *table, "", *whole, ""])
    publish(text, RESULTS, args.results)
    return 0


if __name__ == "__main__":
    sys.exit(main())
