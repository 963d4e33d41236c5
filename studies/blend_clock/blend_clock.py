"""Experiment (issue 5, session 3): how smooth must a blend's warp be, and what is left?

For the 9 walk/run pairs of ``bench/blend.py`` (shape space, s = 0.25/0.5/0.75) and each
warp smoothing in ``WIDTHS`` (periods; 1.0 leaves the start shift only), this prints, with the
band limit of ``blend.blend_curve`` in place:

- per pair, the geodesic blend / plain linear blend (mean over s) of DJ, DJ of the feet and
  foot skating, and the largest foot skating / worse input over pairs and s;
- on four pairs, phi' (B's playback speed against A's) and how much jerkier each input gets
  when played at the s = 0.5 blend's clock instead of its own pace (DJ, smooth jerk).

Result (final tree): at 0.03 (session 2) phi' spans 0.16-2.1 and the clock makes the inputs
1.2-2.0x as jerky per unit of movement (1.4-2.4x smooth jerk); at 0.08 phi' spans 0.56-1.4 and
the clock adds at most 1.06x (1.13x).  Below linear on DJ: 0.03: 5/9, 0.08: 6/9 (the other
three 1.03-1.06x), 1.0: 6/9 (1.01-1.04x), but then the worst foot skating is 1.37x the worse
input (0.87x at 0.08).  So ``BlendOptions.warp_smoothing`` = 0.08; what no warp setting
removes is the geodesic's own sharpening of the knee within the movement band and the plain
linear blend's cancellation (see the README's "Where the jerk came from").

    .venv/bin/python studies/blend_clock/blend_clock.py
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from mocapgeo.threads import single_blas_thread

single_blas_thread()

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "bench"))
import blend as bench  # bench/blend.py: the pairs and the file lookup

#: warp smoothing widths tried (periods of the gait cycle)
WIDTHS = (0.03, 0.08, 1.0)
#: pairs on which the clock's own jerk is measured
CLOCK_PAIRS = [("16_15", "16_35"), ("16_21", "16_45"), ("16_22", "16_46"), ("16_32", "16_46")]
KEYS = ("jerk_dimless", "foot_jerk_dimless", "foot_skating")


def _clips():
    from mocapgeo import io
    from mocapgeo.blending import blend as bl

    return {p: bl.cut_clips(io.load(str(bench._path(p[0]))), io.load(str(bench._path(p[1]))),
                            "shape")[:2] for p in bench.PAIRS}


def _measures(ca, cb, **kw) -> list[dict]:
    from mocapgeo.blending import blend as bl
    from mocapgeo.blending import quality as bq

    res = bl.blend_clips(ca, cb, bench.S_VALUES, space="shape", **kw)
    return [bq.quality(m) for m in res.motions]


def _clock_factors(ca, cb, options) -> tuple[float, float, list[float]]:
    """(min phi', max phi', [DJ and smooth jerk of A and B at the s = 0.5 clock / own pace])."""
    from mocapgeo.blending import blend as bl
    from mocapgeo.blending import quality as bq
    from mocapgeo.manifold import curves

    g = bl.geometry(ca, cb, "shape", ca.n_frames, [0.5], options=options)
    ft, sk = ca.motion.frame_time, ca.motion.skeleton
    n = bl.output_frames(0.5 * (ca.duration + cb.duration), ft, True)
    u = g.blend_time_inverse(curves.sample_times(n, True), 0.5)
    out = []
    for end, w in ((g.srv_a.curve() + g.detail_a, (1.0, 0.0)),
                   (g.srv_b.curve() + g.detail_b, (0.0, 1.0))):
        own = bq.quality(bl.to_motion(end, g, ca, cb, w, ft, sk, n, "own")[0])
        clock = bq.quality(bl.assemble(end, u, [ca, cb], w, [lambda v: v, g.b_time], ft, sk,
                                       "clock")[0])
        out += [clock["jerk_dimless"] / own["jerk_dimless"],
                clock["jerk_smooth"] / own["jerk_smooth"]]
    speed = np.diff(g.phi) * (len(g.phi) - 1)
    return float(speed.min()), float(speed.max()), out


def main() -> int:
    argparse.ArgumentParser(description=__doc__,
                            formatter_class=argparse.RawDescriptionHelpFormatter).parse_args()
    from mocapgeo.blending import blend as bl

    clips = _clips()
    linear = {p: _measures(ca, cb, method="linear", fit_feet=False)
              for p, (ca, cb) in clips.items()}
    inputs = {p: [bench._quality(c.motion.with_frames(c.motion.frames[:c.n_frames]))
                  for c in cl] for p, cl in clips.items()}
    for width in WIDTHS:
        options = bl.BlendOptions(warp_smoothing=width)
        print(f"== warp smoothing {width} periods")
        worst = 0.0
        for p, (ca, cb) in clips.items():
            geo = _measures(ca, cb, options=options)
            ratios = [np.mean([q[k] for q in geo]) / np.mean([q[k] for q in linear[p]])
                      for k in KEYS]
            worst = max(worst, max(q["foot_skating"] for q in geo)
                        / max(q["foot_skating"] for q in inputs[p]))
            print(f"  {p[0]} -> {p[1]}  geo/linear " + "  ".join(
                f"{k} {r:.2f}" for k, r in zip(KEYS, ratios)))
        print(f"  foot skating / worse input, max over pairs and s: {worst:.2f}")
        for p in CLOCK_PAIRS:
            lo, hi, f = _clock_factors(*clips[p], options)
            print(f"  {p[0]} -> {p[1]}  phi' {lo:.2f}..{hi:.2f}  at the clock / own pace: "
                  f"A DJ {f[0]:.2f} smooth {f[1]:.2f}, B DJ {f[2]:.2f} smooth {f[3]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
