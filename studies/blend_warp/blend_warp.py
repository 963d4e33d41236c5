"""Experiment (issue 5, stage b): does a band-limited alignment warp make blends less jerky?

Result (9 walk/run pairs of subject 16, shape space, s = 0.25/0.5/0.75, measured before the
movement/detail split of ``mocapgeo.blending.blend``; printed by
``main``): marginal and mixed.  With K = 2 harmonics the low-passed foot jerk falls to
1.19x the worse input at most (1.31x with the smoothed DP warp) and 8/9 pairs keep the
low-passed jerk within 1.1x the worse input (7/9), but 16_24/16_37 gets worse, the aligned
distance rises by 0.03-0.09 rad and the geodesic stays 1.2-1.7x the linear blend's low-passed
jerk on every pair.  So ``mocapgeo.blending.blend`` keeps the smoothed DP warp.

The warp tried: the best circle warp whose log-speed has only a few harmonics.

The DP / refined warp of :func:`mocapgeo.manifold.reparam.align` matches two gait cycles as
closely as the SRV metric allows, and does so by changing B's playback speed many times per
cycle (phi' from ~0 to ~9 on CMU walk/run pairs).  A blend plays B along that warp (its
registration clock, :meth:`mocapgeo.blending.blend.Geometry.blend_time_inverse`), so every such
speed change reaches the output as jerk.  Here the warp is restricted to

    gamma(t) = shift + phi(t),  phi'(t) = exp(h(t)) / mean(exp h),
    h(t) = sum_{k=1..K} a_k cos(2 pi k t) + b_k sin(2 pi k t),

(phi' > 0, phi(0) = 0, phi(1) = 1 by construction) and the K-harmonic h and the shift that
maximize the cosine between A's SRV and B's warped SRV are found by L-BFGS, starting from the
projection of the (smoothed) DP warp onto the same harmonics.  The objective samples
(q_b o gamma) sqrt(gamma') at cell midpoints (cheap; band-limited warps vary slowly), the
caller applies the exact action (:func:`reparam.warp`) to the result.
"""

from __future__ import annotations

from mocapgeo.threads import single_blas_thread

single_blas_thread()              # one BLAS thread, as the command line runs (before numpy)

import numpy as np

#: harmonics of the warp's log-speed h (2: speed changes at most twice per gait cycle)
HARMONICS = 2
#: slowest and fastest playback speed phi' the starting point is built from (log-clipped)
SPEED_CLIP = (0.05, 20.0)
#: L-BFGS iteration budget
MAX_ITER = 200


def _basis(m: int, harmonics: int) -> tuple[np.ndarray, np.ndarray]:
    """cos and sin of 2 pi k t at the m cell midpoints t = (j + 1/2)/m: two (K, m) arrays."""
    t = (np.arange(m) + 0.5) / m
    arg = 2.0 * np.pi * np.outer(np.arange(1, harmonics + 1), t)
    return np.cos(arg), np.sin(arg)


def warp_of(coef: np.ndarray, cos_b: np.ndarray, sin_b: np.ndarray) -> np.ndarray:
    """Warp samples phi (m+1,) on the uniform grid from log-speed coefficients (2K,)."""
    k = cos_b.shape[0]
    h = coef[:k] @ cos_b + coef[k:] @ sin_b
    speed = np.exp(h - h.max())
    speed /= speed.mean()
    m = cos_b.shape[1]
    phi = np.concatenate([[0.0], np.cumsum(speed) / m])
    phi[-1] = 1.0
    return phi


def _sampled_cos(qa: np.ndarray, qb: np.ndarray, phi: np.ndarray, shift: float) -> float:
    """cos between qa and (qb o gamma) sqrt(gamma') sampled at cell midpoints (both (m, n))."""
    m = qa.shape[0]
    speed = np.maximum(np.diff(phi), 0.0) * m
    mid = shift + 0.5 * (phi[1:] + phi[:-1])
    cell = np.floor(np.mod(mid, 1.0) * m).astype(np.intp) % m
    q = qb[cell] * np.sqrt(speed)[:, None]
    nq = np.sqrt(np.sum(q * q))
    return float(np.sum(qa * q) / (nq * np.sqrt(np.sum(qa * qa)))) if nq > 0 else -1.0


def fit(qa: np.ndarray, qb: np.ndarray, phi0: np.ndarray, shift0: float,
        harmonics: int = HARMONICS) -> tuple[np.ndarray, float]:
    """The band-limited warp aligning closed SRV qb (m, n) to qa (m, n): (phi (m+1,), shift).

    phi0 (m+1,), shift0: a starting warp (e.g. the DP alignment); shift in periods, [0, 1).
    Deterministic; never worse (by the sampled objective) than the start's projection.
    """
    from scipy.optimize import minimize

    qa = np.asarray(qa, dtype=np.float64)
    qb = np.asarray(qb, dtype=np.float64)
    m = qa.shape[0]
    cos_b, sin_b = _basis(m, harmonics)
    speed0 = np.clip(np.diff(np.asarray(phi0, dtype=np.float64)) * m, *SPEED_CLIP)
    h0 = np.log(speed0)
    x0 = np.concatenate([[shift0], 2.0 * (cos_b @ h0) / m, 2.0 * (sin_b @ h0) / m])

    def loss(x):
        return -_sampled_cos(qa, qb, warp_of(x[1:], cos_b, sin_b), x[0])

    res = minimize(loss, x0, method="L-BFGS-B", options={"maxiter": MAX_ITER})
    x = res.x if res.fun <= loss(x0) else x0
    return warp_of(x[1:], cos_b, sin_b), float(x[0] % 1.0)


def main(argv: list[str]) -> int:
    """Geo/linear (mean over s) and geo/worse input (max over s) per pair, K = 0 (the smoothed
    DP warp) and each K in argv (default 2)."""
    import argparse
    import sys
    from pathlib import Path

    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("harmonics", nargs="*", type=int, default=[2],
                        help="harmonics K of the band-limited warp (default 2)")
    argv = [str(k) for k in parser.parse_args(argv).harmonics]
    sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "bench"))
    import blend as bench  # bench/blend.py

    from mocapgeo import io
    from mocapgeo.blending import blend as bl
    from mocapgeo.blending.quality import quality

    keys = ("foot_skating", "jerk_smooth", "foot_jerk_smooth", "jerk_dimless")
    original = bl.smooth_warp
    for an, bn in bench.PAIRS:
        a, b = io.load(str(bench._path(an))), io.load(str(bench._path(bn)))
        ca, cb, _ = bl.cut_clips(a, b, "shape")
        inp = [quality(c.motion.with_frames(c.motion.frames[:c.n_frames])) for c in (ca, cb)]
        lin = [quality(mo) for mo in bl.blend_clips(ca, cb, bench.S_VALUES, space="shape",
                                                     method="linear").motions]
        for k in [0] + [int(x) for x in (argv or ["2"])]:
            if k:
                bl.smooth_warp = _capture(original, [], [], k)
            res = bl.blend_clips(ca, cb, bench.S_VALUES, space="shape")
            bl.smooth_warp = original
            geo = [quality(mo) for mo in res.motions]
            print(f"{an}/{bn} K={k} distance {res.report.geometry['alignment']['distance_after']:.3f} "
                  + " ".join(f"{m} {np.mean([g[m] for g in geo]) / np.mean([x[m] for x in lin]):.2f}"
                             f"/{max(g[m] for g in geo) / max(x[m] for x in inp):.2f}"
                             for m in keys), flush=True)
    return 0


def _capture(original, qa_of, qb_of, k):
    """A stand-in for blend.smooth_warp that fits the band-limited warp to the SRVs that
    blend.geometry aligns (read from reparam.align's arguments)."""
    from mocapgeo.manifold import reparam

    align = reparam.align

    def spy(qa, qb, *args, **kw):
        qa_of[:] = [qa]
        qb_of[:] = [qb]
        reparam.align = align
        return align(qa, qb, *args, **kw)

    reparam.align = spy

    def smoothed(phi, shift, width):
        phi, shift = original(phi, shift, width)
        return fit(qa_of[0], qb_of[0], phi, shift, k)
    return smoothed


if __name__ == "__main__":
    import sys

    sys.exit(main(sys.argv[1:]))
