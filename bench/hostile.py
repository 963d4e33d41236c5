"""Benchmark of the hostile sizes: how reading and converting scale with a skeleton's size.

Two generated inputs (in a temporary folder, never committed), each at sizes n, 2n, 4n, ...:

- an ASF whose n bones form one chain (root -> b0 -> b1 -> ...), read by ``load_skeleton``
  (the hierarchy check walks each bone once: linear);
- a BVH of n joints under the root, each a leaf with no End Site, read, normalised by
  ``to_bvh`` and written (each leaf's End Site from one skeleton height: linear).

Printed for each size: the best of ``--repeat`` times (one core) and the ratio to the size
before it (2.0 = linear, 4.0 = quadratic), all measured in this run.

    .venv/bin/python bench/hostile.py [--sizes 1000 2000 4000 8000] [--repeat 3] [--out FILE]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time

from mocapgeo.threads import single_blas_thread

single_blas_thread()              # one BLAS thread, as the command line runs (before numpy)

from _paths import ROOT, SAMPLES, append_lines

sys.path.insert(0, str(ROOT))


def chain_asf(n: int) -> str:
    """The sample skeleton's header with n bones in one chain."""
    text = (SAMPLES / "16.asf").read_text()
    head = text[:text.index(":bonedata")]
    bones = "".join(f"  begin\n     id {i + 1}\n     name b{i}\n     direction 0 1 0\n"
                    f"     length 1\n     axis 0 0 0 XYZ\n    dof rx\n  end\n" for i in range(n))
    chain = "  root b0\n" + "".join(f"  b{i} b{i + 1}\n" for i in range(n - 1))
    return head + ":bonedata\n" + bones + ":hierarchy\n  begin\n" + chain + "  end\n"


def leaves_bvh(n: int) -> str:
    """A BVH of n leaf joints (zero offset, no End Site) under the root, two frames."""
    out = ["HIERARCHY", "ROOT Hips", "{", "\tOFFSET 0 0 0",
           "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation",
           "\tJOINT Spine", "\t{", "\t\tOFFSET 0 1 0", "\t\tCHANNELS 3 Zrotation Xrotation "
           "Yrotation"]
    for i in range(n):
        out += [f"\t\tJOINT j{i}", "\t\t{", "\t\t\tOFFSET 0 0 0",
                "\t\t\tCHANNELS 3 Zrotation Xrotation Yrotation", "\t\t}"]
    out += ["\t}", "}", "MOTION", "Frames: 2", "Frame Time: 0.0083333"]
    row = " ".join(["0"] * (9 + 3 * n))
    return "\n".join(out + [row, row]) + "\n"


def best(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[1000, 2000, 4000, 8000])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--out", help="Append the result lines to this file.")
    args = ap.parse_args()

    from mocapgeo.body.convert import to_bvh
    from mocapgeo.io import dumps, load, load_skeleton

    lines = []
    with tempfile.TemporaryDirectory() as tmp:
        for label, make, work in [
            ("ASF chain read", chain_asf, lambda p: load_skeleton(p)),
            ("BVH leaves read + to_bvh + write", leaves_bvh,
             lambda p: dumps(to_bvh(load(p)), "bvh")),
        ]:
            before = None
            for n in args.sizes:
                path = os.path.join(tmp, f"x{n}.{'asf' if 'ASF' in label else 'bvh'}")
                with open(path, "w", encoding="utf-8") as fh:
                    fh.write(make(n))
                t = best(lambda p=path: work(p), args.repeat)
                ratio = "" if before is None else f"  x{t / before:.2f} for x{n / prev:g} n"
                lines.append(f"{label}: n = {n}: {t:.3f} s{ratio}")
                print(lines[-1], flush=True)
                before, prev = t, n
    if args.out:
        append_lines(args.out, lines)


if __name__ == "__main__":
    main()
