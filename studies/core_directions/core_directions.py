"""Refining only the better direction of a symmetric distance: what it would cost.

Closed pairs align b to a and a to b fully and keep the smaller distance (open pairs now
refine the second direction from the first one's inverse warp, reparam._open_pair).  Here both
directions run the DP and the blurred stage; the full refinement would then go only to the
direction whose blurred cosine is better (chosen identically in d(a, b) and d(b, a)), or to
both when their cosines are within a margin.  Printed per margin: how often both are refined,
and the rise of the distance against refining both (mean, max, pairs up by > 1e-3).

    .venv/bin/python studies/core_directions/core_directions.py
"""

from __future__ import annotations

import argparse
import os
import sys

from mocapgeo.threads import single_blas_thread

single_blas_thread()

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "bench"))
import core  # bench/core.py: the subject-16 curves (n = 62) its distance timings use

#: curve samples, pairs, seed of the pair choice
M, PAIRS, SEED = 100, int(os.environ.get("PAIRS", "50")), 11
#: cosine margins within which both directions would still be refined
MARGINS = (0.0, 0.005, 0.01, 0.02, 0.04)


def main() -> int:
    argparse.ArgumentParser(description=__doc__,
                            formatter_class=argparse.RawDescriptionHelpFormatter).parse_args()
    from mocapgeo.manifold import reparam as R

    names = sorted(f[:-4] for f in os.listdir(core.SUBJECT16) if f.endswith(".amc"))
    rng = np.random.default_rng(SEED)
    pairs = [tuple(rng.choice(len(names), 2, replace=False)) for _ in range(PAIRS)]
    used = sorted(set(np.ravel(pairs)))
    qs = dict(zip(used, core.take_curves([names[i] for i in used], M)))

    opt = R.AlignOptions()

    def blurred(pb, pg, s):
        splines = pg.splines()
        cos = lambda u: R._cos(pb.q, splines[0], u, pb.closed)
        dps = [(cos(u), u) for u in R._dp_knots(pb, pg, s, opt)]
        staged = [(cos(v), v) for v in (
            R._blur_stage(pb, splines, u, opt, opt.blur_tol)
            for _, u in R._promising(dps, opt.start_margin))]
        return sorted(staged, key=lambda t: -t[0]), splines

    def full(pb, pg, staged, splines):
        # as reparam._search after its blurred stage, and never worse than no alignment
        done = [(float(R.sphere.angle_cos(pb.q, pg.q)), np.arange(pg.q.shape[0] + 1.0))]
        for i, (f, u) in enumerate(staged):
            if i < opt.refined_starts and f >= staged[0][0] - opt.refine_margin:
                u, f = R._refine(pb.q, splines[0], u, pb.closed, opt, opt.refine_sweeps)
            done.append((f, u))
        f, u = max(done, key=lambda t: t[0])
        return R._finish(pb.q, pg, f, u).distance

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
