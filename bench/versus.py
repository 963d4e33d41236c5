"""How fast is this tree against another commit?  The same commands, both checkouts, in turn.

The other commit (``--ref``, default the previous one, ``HEAD~1``) is checked out with
``git worktree`` under ``build/`` (as ``bench/compare_outputs.py`` does).  Each case runs once
per checkout to compile its kernels, then ``--rounds`` times per checkout, alternating, so
that both see the same machine load; the best time of each is kept, and the ratio this tree /
the other is printed (below 1: this tree is faster).  The cases: CMU subject 16's 58 x 58
``shape`` matrix with ``-j 2`` and no cache (when the shared data is there), and ``loopify``,
``blend`` and ``mean`` on the samples.

    .venv/bin/python bench/versus.py [--ref REV] [--rounds 3] [--results]
                                     (--results writes docs/results/versus.md)
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys

from _paths import ROOT, SAMPLES, SUBJECT16
from compare_outputs import BUILD, checkout, run_case

RESULTS = ROOT / "docs" / "results" / "versus.md"


def cases() -> list[tuple[str, list[str]]]:
    """(case name, mocapgeo arguments)."""
    walk, run = str(SAMPLES / "16_15.amc"), str(SAMPLES / "16_35.amc")
    out = [("loopify 16_35", ["loopify", run, "-o", "loop.bvh"]),
           ("blend 16_15 16_35, s = 0.5", ["blend", walk, run, "-s", "0.5", "-o", "b.bvh"]),
           ("mean 16_15 16_35", ["mean", walk, run, "-o", "m.bvh"])]
    if SUBJECT16.is_dir():
        out.insert(0, ("subject 16, 58 x 58 shape matrix, -j 2",
                       ["distance", str(SUBJECT16), "--metric", "shape", "-j", "2",
                        "-o", "d.csv"]))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ref", default="HEAD~1", help="the commit to compare with")
    ap.add_argument("--rounds", type=int, default=3, help="timed runs per checkout and case")
    ap.add_argument("--results", action="store_true", help=f"write {RESULTS.relative_to(ROOT)}")
    args = ap.parse_args(argv)
    ref_tree, sha = checkout(args.ref)
    here = this_commit()
    trees = {"this": ROOT, "ref": ref_tree}
    rows = []
    for name, cmd in cases():
        best = {}
        for tag, tree in trees.items():              # compile each checkout's kernels once
            run_case(tree, BUILD / "versus" / tag, cmd)
        for _ in range(args.rounds):
            for tag, tree in trees.items():
                s = run_case(tree, BUILD / "versus" / tag, cmd)
                best[tag] = min(best.get(tag, s), s)
        rows.append(f"| {name} | {best['this']:.2f} | {best['ref']:.2f} | "
                    f"{best['this'] / best['ref']:.2f} |")
        print(rows[-1], flush=True)
    load = os.getloadavg()[0]
    text = "\n".join([
        "# Speed against another commit", "",
        (f"Written by `bench/versus.py --ref {args.ref} --results`: this tree ({here}) against "
        f"{sha[:12]}, each case run once per checkout to compile, then {args.rounds} times per "
        f"checkout in turn; the best wall time of each (seconds, the whole command). Load "
        f"average {load:.1f} at the end of the run."), "",
        "| case | this tree (s) | other commit (s) | ratio |", "| --- | ---: | ---: | ---: |",
        *rows, ""])
    print(text)
    if args.results:
        sys.path.insert(0, str(ROOT))
        from mocapgeo.io.atomic import write_text

        write_text(str(RESULTS), text)
    return 0


def this_commit() -> str:
    """This tree's commit, with '+' when it has uncommitted changes."""
    sha = subprocess.run(["git", "rev-parse", "--short=12", "HEAD"], cwd=ROOT, check=True,
                         capture_output=True, text=True).stdout.strip()
    dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=ROOT,
                           check=True, capture_output=True, text=True).stdout.strip()
    return sha + ("+" if dirty else "")


if __name__ == "__main__":
    sys.exit(main())
