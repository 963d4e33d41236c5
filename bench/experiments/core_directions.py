"""Refining only the better direction of a symmetric distance: what it would cost.

pair_distance aligns b to a and a to b fully and keeps the smaller distance.  Here both
directions run the DP and the blurred stage; the full refinement would then go only to the
direction whose blurred cosine is better (chosen identically in d(a, b) and d(b, a)), or to
both when their cosines are within a margin.  Printed per margin: how often both are refined,
and the rise of the distance against refining both (mean, max, pairs up by > 1e-3).

    .venv/bin/python bench/experiments/core_directions.py
"""

from __future__ import annotations

import glob
import os
import sys

from mocapgeo.threads import single_blas_thread

single_blas_thread()

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SUBJECT16 = os.path.join(ROOT, "..", "shared", "data", "cmu", "subject16")
#: curve samples, root translation scale (as bench/core.py), pairs, seed of the pair choice
M, TRANSLATION_SCALE, PAIRS, SEED = 100, 10.0, int(os.environ.get("PAIRS", "50")), 11
#: cosine margins within which both directions would still be refined
MARGINS = (0.0, 0.005, 0.01, 0.02, 0.04)


def main() -> int:
    from mocapgeo import io
    from mocapgeo.manifold import curves
    from mocapgeo.manifold import reparam as R

    files = sorted(glob.glob(os.path.join(SUBJECT16, "*.amc")))
    rng = np.random.default_rng(SEED)
    pairs = [tuple(rng.choice(len(files), 2, replace=False)) for _ in range(PAIRS)]
    qs = {i: curves.to_srv(curves.resample(curves.motion_to_curve(io.load(files[i]),
                                                                    TRANSLATION_SCALE), M)).q
          for i in set(np.ravel(pairs))}

    def blurred(pb, pg, s):
        splines = pg.splines()
        dps = R._dp_starts(pb, pg, splines[0], s, R._starts(pb, pg, R.START_CANDIDATES),
                           R.MAX_STEP)
        staged = [R._blur_stage(pb, splines, u, R.REFINE_ITERATIONS)
                  for _, u in R._promising(dps, R.START_MARGIN)]
        return sorted(staged, key=lambda t: -t[0]), splines

    def full(pb, pg, staged, splines):
        done = []
        for i, (f, u) in enumerate(staged):
            if i < R.REFINED_STARTS and f >= staged[0][0] - R.REFINE_MARGIN:
                u, f = R._refine(pb.q, splines[0], u, pb.closed, R.REFINE_ITERATIONS, None)
            done.append((f, u))
        return R._conclude(pb, pg, splines[0], done).distance

    for closed in (False, True):
        prepared = {i: R.prepare(q, closed) for i, q in qs.items()}
        rows = []
        for i, j in pairs:
            pa, pb = prepared[i], prepared[j]
            s = R._inner(pa, pb)
            (sab, gab), (sba, gba) = blurred(pa, pb, s), blurred(pb, pa, s.T)
            dab, dba = full(pa, pb, sab, gab), full(pb, pa, sba, gba)
            gap = sab[0][0] - sba[0][0]
            rows.append([min(dab, dba)] + [dab if gap > mg else dba if gap < -mg
                                            else min(dab, dba) for mg in MARGINS] + [abs(gap)])
        r = np.array(rows)
        for k, mg in enumerate(MARGINS):
            dd = r[:, k + 1] - r[:, 0]
            print(f"{'closed' if closed else 'open'} margin {mg}: both refined "
                  f"{np.mean(r[:, -1] <= mg):.2f}, rise mean {dd.mean():+.1e} max {dd.max():.1e}"
                  f", >1e-3: {np.sum(dd > 1e-3)}/{len(dd)}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
