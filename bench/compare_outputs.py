"""Does this tree write what another commit writes?  Every sub-command, both checkouts, byte by byte.

The other commit (``--ref``, default the previous one, ``HEAD~1``) is checked out with
``git worktree`` into ``build/ref-<commit>``; each checkout then runs the same commands on the
same inputs (this tree's ``data/samples``, and CMU subject 16 when the shared data is there),
each from its own output folder under ``build/compare/``, with ``PYTHONPATH`` set to that
checkout.  Compared: every file written, and each command's stdout, stderr and exit status.
An ``.npz`` index is compared by its arrays (name, dtype, shape, bytes), since the zip format
stamps each member with the time it was written; stderr without its timings ("in 1.5 s") and
the first-run compile notice, which vary from run to run.

Prints one line per case: ``same`` or the differing files (and the first differing line of
the first); exits 0 when everything is the same, 1 otherwise.

    .venv/bin/python bench/compare_outputs.py [--ref REV] [--no-shared] [--jobs 2] [--keep]
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import time
import zipfile
from pathlib import Path

from _paths import ROOT, SAMPLES, SUBJECT16

BUILD = ROOT / "build"
LABELS = ROOT / "data" / "labels" / "subject16.tsv"
#: what varies in stderr from run to run: a duration, and the first run's compile notice
TIMING = re.compile(rb"\bin \d+(?:\.\d+)? s\b")
COMPILING = re.compile(rb"^mocapgeo: compiling kernels.*\n", re.MULTILINE)


def sample_cases() -> list[tuple[str, list[str]]]:
    """(case name, mocapgeo arguments) on the shipped samples: every sub-command."""
    s = {n: str(SAMPLES / f"{n}.amc") for n in ("16_01", "16_15", "16_35")}
    walk, walk2, jump = s["16_15"], s["16_35"], s["16_01"]
    cases = [
        ("info", ["info", walk, walk2, jump]),
        ("convert-bvh", ["convert", walk, "-o", "walk.bvh"]),
        ("convert-amc", ["convert", walk, "-o", "walk.amc"]),
        ("loopify", ["loopify", walk, "-o", "loop.bvh", "--report", "loop.json"]),
        ("loopify-in-place-c0", ["loopify", walk2, "--in-place", "--seam", "c0", "-o",
                                 "loop.bvh", "--report", "loop.json"]),
        ("blend-auto", ["blend", walk, walk2, "-s", "0.25", "-s", "0.5", "-o", "b_{s}.bvh",
                        "--report", "blend.json"]),
        ("blend-open", ["blend", walk, jump, "--space", "open", "-s", "0.5", "-o", "b.bvh",
                        "--report", "blend.json"]),
        ("blend-linear", ["blend", walk, walk2, "--linear", "-s", "0.5", "-o", "b.bvh",
                          "--report", "blend.json"]),
        ("mean", ["mean", walk, walk2, "-w", "1", "-w", "2", "-o", "mean.bvh", "--report",
                  "mean.json"]),
        ("index", ["index", str(SAMPLES), "-o", "index.npz"]),
        ("cluster", ["cluster", str(SAMPLES), "-k", "2", "-o", "clusters.json", "--tree",
                     "tree.json", "--newick", "tree.nwk"]),
        ("distance-query", ["distance", str(SAMPLES), "--query", walk, "-k", "2", "-o",
                            "near.csv"]),
    ]
    cases += [(f"distance-{m}", ["distance", str(SAMPLES), "--metric", m, "-o", "d.json"])
              for m in ("l2", "open", "closed", "shape")]
    return cases


def subject16_cases(jobs: int) -> list[tuple[str, list[str]]]:
    """(case name, arguments) on the 58 takes of CMU subject 16."""
    t = {n: str(SUBJECT16 / f"16_{n:02d}.amc") for n in (15, 35, 55)}
    j = ["-j", str(jobs)]
    cases = [
        ("s16-info", ["info", str(SUBJECT16)]),
        ("s16-loopify", ["loopify", t[15], t[35], t[55], "-o", ".", "--report", "loops.json",
                         *j]),
        ("s16-blend", ["blend", t[15], t[55], "-s", "0.5", "-o", "b.bvh", "--report",
                       "blend.json"]),
        ("s16-index", ["index", str(SUBJECT16), "-o", "index.npz"]),
        ("s16-cluster", ["cluster", str(SUBJECT16), "--metric", "open", "--labels",
                         str(LABELS), "-o", "clusters.json", *j]),
    ]
    cases += [(f"s16-distance-{m}", ["distance", str(SUBJECT16), "--metric", m, "-o",
                                     "d.json", *j]) for m in ("l2", "open", "shape")]
    return cases


def checkout(ref: str) -> tuple[Path, str]:
    """A detached worktree of ``ref`` under build/ (made once, reused), and its commit."""
    sha = subprocess.run(["git", "rev-parse", "--verify", f"{ref}^{{commit}}"], cwd=ROOT,
                         check=True, capture_output=True, text=True).stdout.strip()
    tree = BUILD / f"ref-{sha[:12]}"
    if not (tree / ".git").exists():
        BUILD.mkdir(exist_ok=True)
        subprocess.run(["git", "worktree", "add", "--detach", str(tree), sha], cwd=ROOT,
                       check=True, capture_output=True)
    return tree, sha


def run_case(tree: Path, out: Path, args: list[str]) -> float:
    """Run ``mocapgeo ARGS`` of checkout ``tree`` in the empty folder ``out``; its stdout,
    stderr and exit status go to files there.  Returns the seconds it took."""
    if out.exists():
        shutil.rmtree(out)
    out.mkdir(parents=True)
    env = {**os.environ, "PYTHONPATH": str(tree), "NO_COLOR": "1"}
    t = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "mocapgeo", *args], cwd=out, env=env,
                       capture_output=True, check=False)
    seconds = time.perf_counter() - t
    (out / "_stdout").write_bytes(r.stdout)
    (out / "_stderr").write_bytes(r.stderr)
    (out / "_status").write_text(f"{r.returncode}\n")
    return seconds


def _npz_content(path: Path) -> list[tuple]:
    """The members of an .npz without the zip's timestamps: (name, bytes of the .npy)."""
    with zipfile.ZipFile(path) as z:
        return [(info.filename, z.read(info)) for info in sorted(z.infolist(),
                                                                key=lambda i: i.filename)]


def _first_line(a: bytes, b: bytes) -> str:
    la, lb = a.split(b"\n"), b.split(b"\n")
    for k, (x, y) in enumerate(zip(la, lb), start=1):
        if x != y:
            return f"line {k}: {x[:120]!r} vs {y[:120]!r}"
    return f"{len(la)} vs {len(lb)} lines"


def _stderr(text: bytes) -> bytes:
    return TIMING.sub(b"in N s", COMPILING.sub(b"", text))


def first_difference(a: Path, b: Path) -> str | None:
    """None if folders ``a`` and ``b`` hold the same files with the same content, else the
    files that differ (in name order) and the first one's first differing line."""
    fa = sorted(p.relative_to(a) for p in a.rglob("*") if p.is_file())
    fb = sorted(p.relative_to(b) for p in b.rglob("*") if p.is_file())
    if fa != fb:
        only = sorted(set(fa) ^ set(fb))
        return f"{only[0]} is written by one checkout only"
    differ = []
    for rel in fa:
        x, y = (a / rel).read_bytes(), (b / rel).read_bytes()
        if rel.name == "_stderr":
            x, y = _stderr(x), _stderr(y)
        if x == y:
            continue
        if rel.suffix == ".npz" and _npz_content(a / rel) == _npz_content(b / rel):
            continue
        differ.append((rel, x, y))
    if not differ:
        return None
    rel, x, y = differ[0]
    return f"{', '.join(str(d[0]) for d in differ)} differ ({rel}: {_first_line(x, y)})"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ref", default="HEAD~1", help="the commit to compare with")
    ap.add_argument("--no-shared", action="store_true", help="the samples only")
    ap.add_argument("--jobs", type=int, default=2, help="-j of the subject-16 commands")
    ap.add_argument("--only", help="run only the cases whose name holds this text")
    ap.add_argument("--keep", action="store_true", help="keep build/compare and the worktree")
    args = ap.parse_args(argv)

    ref_tree, sha = checkout(args.ref)
    here = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, check=True,
                          capture_output=True, text=True).stdout.strip()
    dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=ROOT,
                           check=True, capture_output=True, text=True).stdout.strip()
    cases = sample_cases()
    if not args.no_shared and SUBJECT16.is_dir():
        cases += subject16_cases(args.jobs)
    elif not args.no_shared:
        print(f"(no shared data at {SUBJECT16}: the samples only)")
    if args.only:
        cases = [c for c in cases if args.only in c[0]]
    print(f"this tree {here[:12]}{' + uncommitted changes' if dirty else ''} against "
          f"{args.ref} = {sha[:12]}: {len(cases)} cases")
    compare = BUILD / "compare"
    differ = 0
    for name, cmd in cases:
        t_new = run_case(ROOT, compare / "this" / name, cmd)
        t_ref = run_case(ref_tree, compare / "ref" / name, cmd)
        diff = first_difference(compare / "this" / name, compare / "ref" / name)
        differ += diff is not None
        print(f"{name:24s} {'same' if diff is None else 'DIFFERS: ' + diff}"
              f"   ({t_new:.1f} s, ref {t_ref:.1f} s)", flush=True)
    print(f"{len(cases) - differ} of {len(cases)} cases byte-identical")
    if not args.keep:
        shutil.rmtree(compare, ignore_errors=True)
        subprocess.run(["git", "worktree", "remove", "--force", str(ref_tree)], cwd=ROOT,
                       check=False, capture_output=True)
    return 0 if differ == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
