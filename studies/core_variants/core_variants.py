"""Time and quality of variants of the elastic alignment's settings on subject-16 pairs.

Each variant is a set of :class:`mocapgeo.manifold.reparam.AlignOptions` fields; all variants
run alternately on the same pairs (CPU time, best of 2), and each is compared with the first
one: mean / max / min change of the symmetric distance and how many pairs rose by more than
1e-3.  Used for the speed/quality choices in docs/geometry.md.

    .venv/bin/python studies/core_variants/core_variants.py \\
        '[["default", {}], ["sweeps1", {"refine_sweeps": 1}]]'
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

from mocapgeo.threads import single_blas_thread

single_blas_thread()

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "bench"))
import core  # bench/core.py: the subject-16 curves (n = 62) its distance timings use

#: curve samples, pairs, seed of the pair choice
M, PAIRS, SEED = 100, 30, 11


def main() -> int:
    from mocapgeo.manifold import reparam as R

    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("variants", help='JSON list of [name, {field: value, ...}] pairs')
    variants = [(name, R.AlignOptions(**cfg))
                for name, cfg in json.loads(parser.parse_args().variants)]
    names = sorted(f[:-4] for f in os.listdir(core.SUBJECT16) if f.endswith(".amc"))
    rng = np.random.default_rng(SEED)
    pairs = [tuple(rng.choice(len(names), 2, replace=False)) for _ in range(PAIRS)]
    used = sorted(set(np.ravel(pairs)))
    qs = dict(zip(used, core.take_curves([names[i] for i in used], M)))
    for closed in (False, True):
        dist = np.zeros((len(variants), PAIRS))
        cpu = np.full((len(variants), PAIRS), np.inf)
        for p, (i, j) in enumerate(pairs):
            for _ in range(2):
                for v, (_, options) in enumerate(variants):
                    pa = R.prepare(qs[i], closed, options=options)
                    pb = R.prepare(qs[j], closed, options=options)
                    t0 = time.process_time()
                    dist[v, p] = R.pair_distance(pa, pb, options=options)
                    cpu[v, p] = min(cpu[v, p], time.process_time() - t0)
        for v, (name, _) in enumerate(variants):
            dd = dist[v] - dist[0]
            print(f"{'closed' if closed else 'open  '} {name:24s} {cpu[v].mean() * 1e3:6.2f} ms "
                  f"(x{np.median(cpu[v] / cpu[0]):.2f})  change mean {dd.mean():+.1e} "
                  f"max {dd.max():+.1e} min {dd.min():+.1e}  >1e-3: {np.sum(dd > 1e-3)}",
                  flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
