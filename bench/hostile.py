"""Benchmark of the hostile sizes: reading and converting skeletons of 10,000 to 20,000 joints.

Generated inputs (in a temporary folder, never committed), each with 3 frames:

- ``ASF chain``: the sample's ASF header with n bones in one chain (root -> b0 -> b1 -> ...)
  and an AMC of them; again with an ``axis`` on every bone, as CMU skeletons have (then
  ``to_bvh`` re-expresses every joint's angles);
- ``BVH chain``: n joints, each the child of the one before, an End Site at the end;
- ``BVH leaves``: n - 1 joints under the root, each a leaf with zero offset and no End Site
  (the End Sites that ``to_bvh`` adds need the skeleton's height: one forward kinematics);
- the baseline, measured in the same run: the sample take ``16_15.amc`` (31 joints) cut to its
  first 3 frames, as AMC and as the BVH ``write_bvh`` makes of it.

Steps, each the best of ``--repeat`` (CPU seconds, one BLAS thread, as the command line runs):
``read`` (``load``: parse, checks, skeleton, frames), ``info`` (read + the summary ``mocapgeo
info`` prints), ``convert`` (read + ``to_bvh`` + the BVH text).  Printed per case: seconds,
microseconds per joint, and that cost over the baseline's per joint in the same format (1.0 = as
cheap per joint as the 31-joint sample).  Then the same cases as whole ``mocapgeo info`` / ``convert`` runs in
fresh Pythons (CPU of the child, start-up and imports included), and the scaling of ``read``
with n (each size's time over the one before: 2.0 when n doubles = linear).

    .venv/bin/python bench/hostile.py [--chain 10000] [--bvh 20000] [--repeat 3] [--results]

``--results`` writes the tables to docs/results/hostile.md.
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time

from mocapgeo.threads import single_blas_thread

single_blas_thread()              # one BLAS thread, as the command line runs (before numpy)

from _paths import ROOT, SAMPLES, publish

sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests" / "hostile"))     # the generators of the hostile tests

from _tool import big_bvh, chain_amc, chain_asf

from mocapgeo.body.convert import to_bvh
from mocapgeo.cli.info import describe
from mocapgeo.io import dumps, load

RESULTS = ROOT / "docs" / "results" / "hostile.md"
#: frames of every generated take and of the cut baseline
FRAMES = 3
BASELINE_TAKE = SAMPLES / "16_15.amc"


def baseline_files(folder: str) -> tuple[str, str]:
    """(AMC, BVH) of the sample take cut to FRAMES frames, beside a copy of its ASF."""
    lines = BASELINE_TAKE.read_text().split("\n")
    cut = lines.index(str(FRAMES + 1))
    amc = os.path.join(folder, "sample.amc")
    with open(amc, "w", encoding="utf-8") as fh:
        fh.write("\n".join(lines[:cut]) + "\n")
    with open(os.path.join(folder, "sample.asf"), "w", encoding="utf-8") as fh:
        fh.write((SAMPLES / "16.asf").read_text())
    bvh_path = os.path.join(folder, "sample.bvh")
    with open(bvh_path, "w", encoding="utf-8") as fh:
        fh.write(dumps(load(amc, asf=os.path.join(folder, "sample.asf")), "bvh"))
    return amc, bvh_path


def cpu(fn, repeat: int) -> float:
    """Best CPU seconds of ``repeat`` calls of ``fn``."""
    best = float("inf")
    for _ in range(repeat):
        t = time.process_time()
        fn()
        best = min(best, time.process_time() - t)
    return best


def steps(path: str, asf: str | None) -> dict:
    """The timed steps of one input (see the module)."""
    return {
        "read": lambda: load(path, asf=asf),
        "info": lambda: describe(load(path, asf=asf), path, asf),
        "convert": lambda: dumps(to_bvh(load(path, asf=asf)), "bvh"),
    }


def child_cpu(args: list[str], cwd: str) -> float:
    """CPU seconds (user + system) of ``python -m mocapgeo ARGS`` in a fresh process."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run([sys.executable, "-m", "mocapgeo", *args], cwd=cwd, check=True,
                   capture_output=True, env={**os.environ, "PYTHONPATH": str(ROOT)})
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--chain", type=int, default=10_000, help="bones of the ASF chain")
    ap.add_argument("--bvh", type=int, default=20_000, help="joints of the big BVHs")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--results", action="store_true", help=f"write {RESULTS.relative_to(ROOT)}")
    args = ap.parse_args(argv)

    with tempfile.TemporaryDirectory() as tmp:
        def put(name: str, text: str) -> str:
            path = os.path.join(tmp, name)
            with open(path, "w", encoding="utf-8") as fh:
                fh.write(text)
            return path

        sample_amc, sample_bvh = baseline_files(tmp)
        sample_asf = os.path.join(tmp, "sample.asf")
        chain = put("chain.amc", chain_amc(args.chain, FRAMES))
        chain_sk = put("chain.asf", chain_asf(args.chain))
        cases = [
            (f"sample 16_15.amc ({FRAMES} frames)", sample_amc, sample_asf),
            (f"sample as BVH ({FRAMES} frames)", sample_bvh, None),
            (f"ASF chain, {args.chain} bones", chain, chain_sk),
            (f"ASF chain, {args.chain} bones, axis 0 0 30", chain,
             put("chainx.asf", chain_asf(args.chain, "0 0 30"))),
            (f"BVH chain, {args.bvh} joints",
             put("chain.bvh", big_bvh(args.bvh, "chain", FRAMES)), None),
            (f"BVH leaves, {args.bvh} joints",
             put("leaves.bvh", big_bvh(args.bvh, "leaves", FRAMES)), None),
        ]
        table = ["| input | joints | step | CPU s | us per joint | per joint / sample's |",
                 "| --- | ---: | --- | ---: | ---: | ---: |"]
        base: dict[str, float] = {}
        for label, path, asf in cases:
            joints = len(load(path, asf=asf).skeleton.joints)
            for step, fn in steps(path, asf).items():
                t = cpu(fn, args.repeat)
                per = t / joints
                kind = (os.path.splitext(path)[1], step)
                if label.startswith("sample"):
                    base[kind] = per
                ratio = per / base[kind]
                table.append(f"| {label} | {joints} | {step} | {t:.3f} | {per * 1e6:.1f} | "
                             f"{ratio:.2f} |")
                print(table[-1], flush=True)

        fresh = ["| command | CPU s |", "| --- | ---: |"]
        empty = min(child_cpu(["--version"], tmp) for _ in range(args.repeat))
        fresh.append(f"| mocapgeo --version (Python start-up, no numpy) | {empty:.2f} |")
        commands = [
            ["info", "sample.amc", "--asf", "sample.asf"],
            ["info", "chain.amc", "--asf", "chain.asf"],
            ["convert", "chain.amc", "--asf", "chain.asf", "-o", "out.bvh"],
            ["convert", "chain.amc", "--asf", "chainx.asf", "-o", "out.bvh"],
            ["info", "chain.bvh"], ["convert", "chain.bvh", "-o", "out.bvh"],
            ["info", "leaves.bvh"], ["convert", "leaves.bvh", "-o", "out.bvh"],
        ]
        for cmd in commands:
            t = min(child_cpu(cmd, tmp) for _ in range(args.repeat))
            fresh.append(f"| mocapgeo {' '.join(cmd)} | {t:.2f} |")
            print(fresh[-1], flush=True)

        scaling = ["| input | n | read CPU s | over the size before |", "| --- | ---: | ---: | ---: |"]
        for label, make in [("ASF chain", None), ("BVH leaves", "leaves")]:
            before = None
            for n in (args.chain // 4, args.chain // 2, args.chain):
                if make is None:
                    path = put(f"c{n}.amc", chain_amc(n, FRAMES))
                    asf = put(f"c{n}.asf", chain_asf(n))
                else:
                    path, asf = put(f"l{n}.bvh", big_bvh(n, make, FRAMES)), None
                t = cpu(lambda p=path, a=asf: load(p, asf=a), args.repeat)
                ratio = "" if before is None else f"{t / before:.2f}"
                scaling.append(f"| {label} | {n} | {t:.3f} | {ratio} |")
                print(scaling[-1], flush=True)
                before = t

    text = "\n".join([
        "# Hostile sizes: 10,000-bone chains and 20,000-joint BVHs", "",
        (f"Measured by `bench/hostile.py` (CPU seconds, best of {args.repeat}; {FRAMES} frames "
         "each; the baseline is the 31-joint sample, measured in the same run)."), "",
        "In this process:", "", *table, "",
        "Whole command lines, each in a fresh Python:", "", *fresh, "",
        "Reading as the size doubles (2.0 = linear):", "", *scaling, ""])
    publish(text, RESULTS, args.results)
    return 0


if __name__ == "__main__":
    sys.exit(main())
