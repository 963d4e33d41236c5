"""Benchmark of ``mocapgeo blend``: geodesic blends against linear blending, and speed.

For walk/run pairs of CMU subject 16 (the issue's two and seven more) each take is cut to
one gait cycle and made a loop (as ``blend --space shape`` does); then, at s = 0.25, 0.5,
0.75, world-space foot skating and jerk, raw and dimensionless (``mocapgeo.blending.quality``),
of:

- geo      : the shape-space geodesic blend with the foot-fitted root (the default);
- geo-raw  : the same without the foot fit (root from the blended speed and turn only);
- linear   : the plain linear blend of the joint angles (``--linear``, the baseline);
- lin-reg  : linear blend after the same alignment and clock (a registration-curve blend);

and the inputs' own loops.  Measures: foot skating (units/s; also with half and double the
contact height, and with one floor for all foot points, the former rule), foot slide fraction,
raw / low-passed / dimensionless jerk of all joints and of the foot points, motion speed
(mean |v - vbar|).  Ratios are against the worse input, against the linear blend in the same
run and against the inputs interpolated geometrically (A^(1-s) B^s).

Stages (issue 5: where does the geodesic pipeline add jerk?), on three pairs: B through A's
grid and back (resampling); A and B each at the blend's duration at their own pace, and at
the blend's clock (what the alignment warp and clock do to them); the geodesic without path
straightening (slerp of the projected ends), without the foot fit (geo-raw), without the
detail split (the SRV geometry on the raw curves, as before session 2), without the band
limit of its departure from the linear mix (as before session 3), with the lower legs' angles
taken from the registration linear mix (the knee diagnosis), with the foot fit (geo); the
registration-curve and the plain linear blend; where in the loop the largest low-passed jerk
sits (fraction of the cycle); and the jerk by frequency band, geodesic / registration
linear, with and without the split and the band limit.  Then a take blended with itself five
frames later (what a linear mix does to jerk when the phases differ a little).  Last, per
pair and s, the dimensionless jerk of all joints and of the feet, geodesic / linear.

Held-out pairs: all 35 walk x run combinations of the subject-16 takes no session tuned on
(``UNSEEN_PAIRS``), summary only.  Start offsets: a loop has no first frame, and the plain
linear blend depends on where B's loop starts (the geodesic aligns the start): at s = 0.5 the
linear blend with B's loop started k/16 of a cycle later, k = 0..15 (k = 0 is ``--linear``),
against the geodesic, for the 9 pairs and the held-out ones.

Speed: one blend of two 500-frame takes at M = 200 (open and shape), after compilation,
single-threaded, CPU time (time.process_time), with and without cutting the takes to loops.

    .venv/bin/python bench/blend.py [--quick]
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from mocapgeo.threads import single_blas_thread

single_blas_thread()

import numpy as np
from _paths import SAMPLES, SUBJECT16

PAIRS = [("16_15", "16_35"), ("16_21", "16_45"), ("16_16", "16_36"), ("16_31", "16_55"),
         ("16_22", "16_46"), ("16_58", "16_56"), ("16_24", "16_37"), ("16_32", "16_46"),
         ("16_11", "16_38")]
#: held-out pairs: every straight or veering walk and run of subject 16 that no session looked
#: at while tuning the blend (walks 16_12-14, 16_23, 16_25, 16_26, 16_47; runs 16_39, 16_40,
#: 16_48-50), all 35 combinations; only their summary is printed
UNSEEN_WALKS = ("16_12", "16_13", "16_14", "16_23", "16_25", "16_26", "16_47")
UNSEEN_RUNS = ("16_39", "16_40", "16_48", "16_49", "16_50")
UNSEEN_PAIRS = [(w, r) for w in UNSEEN_WALKS for r in UNSEEN_RUNS]
#: start offsets (periods) of B's loop at which the plain linear blend is measured: a loop
#: has no distinguished first frame, and the linear blend, unlike the geodesic, depends on it
OFFSETS = tuple(k / 16 for k in range(16))
#: measures of the start-offset study (s = 0.5)
OFFSET_METRICS = ("foot_skating", "jerk", "jerk_dimless", "foot_jerk_dimless", "jerk_smooth")
#: measures printed per pair (see mocapgeo.blending.quality); the skating at half and double
#: the contact height, and with the former single floor, checks that the contact detection
#: does not decide the comparison
METRICS = ("foot_skating", "skating_H/2", "skating_2H", "foot_skating_take_floor", "foot_slide",
           "jerk", "jerk_smooth", "jerk_dimless", "foot_jerk", "foot_jerk_smooth",
           "foot_jerk_dimless", "motion_speed")
#: the issue's criteria: geodesic below linear and within 1.1x the worse input
CRITERIA = ("foot_skating", "jerk", "jerk_smooth", "jerk_dimless", "foot_jerk",
            "foot_jerk_smooth", "foot_jerk_dimless")
WORSE_INPUT_BOUND = 1.1
#: pairs of the stage analysis, and its measures
STAGE_PAIRS = [("16_15", "16_35"), ("16_21", "16_45"), ("16_11", "16_38")]
STAGE_METRICS = ("jerk_smooth", "foot_jerk_smooth", "jerk_dimless", "motion_speed")
#: band edges (Hz) of the jerk spectrum: the movement band and above (the measure's low-pass
#: has half power near 8 Hz)
BAND_EDGES = (0.0, 4.0, 8.0, 16.0, 60.0)
#: frames by which the self-blend's second take is delayed
SELF_SHIFT = 5
S_VALUES = (0.25, 0.5, 0.75)
#: guards the ratios against a zero measure
TINY = 1e-300
METHODS = ("geo", "geo-raw", "linear", "lin-reg")


def _path(name: str) -> Path:
    p = SUBJECT16 / f"{name}.amc"
    return p if p.is_file() else SAMPLES / f"{name}.amc"


def _quality(motion) -> dict:
    from mocapgeo.blending import quality as bq

    q = bq.quality(motion)
    q["skating_H/2"] = bq.foot_skating(motion, contact_height=bq.POINT_CONTACT_HEIGHT / 2)
    q["skating_2H"] = bq.foot_skating(motion, contact_height=bq.POINT_CONTACT_HEIGHT * 2)
    return q


def pair_table(a_name: str, b_name: str) -> dict:
    from mocapgeo import io
    from mocapgeo.blending import blend as bl
    a, b = io.load(str(_path(a_name))), io.load(str(_path(b_name)))
    ca, cb, _ = bl.cut_clips(a, b, "shape")
    inputs = {"A": _quality(ca.motion), "B": _quality(cb.motion)}
    runs = {"geo": {"method": "geodesic", "fit_feet": True},
            "geo-raw": {"method": "geodesic", "fit_feet": False},
            "linear": {"method": "linear", "fit_feet": False},
            "lin-reg": {"method": "linear-aligned", "fit_feet": False}}
    out = {"inputs": inputs}
    for name, kw in runs.items():
        res = bl.blend_clips(ca, cb, S_VALUES, space="shape", **kw)
        out[name] = [_quality(m) for m in res.motions]
    return out


def pair_rows(t: dict, metric: str, show: bool = True) -> tuple[float, float, float, float]:
    """Print one measure (if ``show``); return (geo / linear mean over s, max over s of
    geo / worse input, max over s of geo and of linear / the inputs interpolated
    geometrically, A^(1-s) B^s)."""
    a, b = t["inputs"]["A"][metric], t["inputs"]["B"][metric]
    worst = max(a, b, TINY)
    interp = [max(a, TINY) ** (1 - s) * max(b, TINY) ** s for s in S_VALUES]
    if show:
        print(f"  {metric:<18} inputs A {a:10.4g}  B {b:10.4g}   A^(1-s) B^s "
              + "  ".join(f"{v:10.4g}" for v in interp))
    for name in METHODS if show else ():
        vals = [q[metric] for q in t[name]]
        print(f"    {name:<8} " + "  ".join(f"s={s:.2f} {v:10.4g}" for s, v in
                                             zip(S_VALUES, vals))
              + f"   max/worse input {max(vals) / worst:5.2f}")
    geo = [q[metric] for q in t["geo"]]
    lin = [q[metric] for q in t["linear"]]
    return (np.mean(geo) / max(np.mean(lin), TINY), max(geo) / worst,
            max(g / i for g, i in zip(geo, interp)), max(v / i for v, i in zip(lin, interp)))


def offset_study(a_name: str, b_name: str, t: dict) -> dict:
    """{metric: (geodesic at s = 0.5, (len(OFFSETS),) plain linear blends at s = 0.5 with B's
    loop started each offset later)}; t: the pair's :func:`pair_table` (its geodesic).

    The linear blend with B's loop started delta periods later: B's curve and root read at
    clip time delta + t (periodically, with the per-cycle drift), at equal normalized time;
    delta = 0 is ``--linear`` itself.
    """
    import dataclasses

    from mocapgeo import io
    from mocapgeo.blending import blend as bl
    from mocapgeo.manifold import curves

    a, b = io.load(str(_path(a_name))), io.load(str(_path(b_name)))
    ca, cb, _ = bl.cut_clips(a, b, "shape")
    s, m = 0.5, ca.n_frames
    g = bl.geometry(ca, cb, "shape", m, [s], method="linear")
    ft, sk = ca.motion.frame_time, ca.motion.skeleton
    n = bl.output_frames((1 - s) * ca.duration + s * cb.duration, ft, True)
    grid = curves.sample_times(m, True)

    def linear_at(delta: float) -> dict:
        gd = dataclasses.replace(g, cb=curves.evaluate(g.cb, delta + grid, True,
                                                       bl.RESAMPLE_KIND), shift=delta)
        return _quality(bl.to_motion(bl.blend_curve(gd, s, method="linear"), gd, ca, cb,
                                     (1 - s, s), ft, sk, n, "linear")[0])

    lin = [linear_at(delta) for delta in OFFSETS]
    shift = bl.geometry(ca, cb, "shape", m, [s], method="linear-aligned").shift
    at_aligned = linear_at(shift)
    geo = t["geo"][S_VALUES.index(s)]
    out = {k: (geo[k], np.array([q[k] for q in lin])) for k in OFFSET_METRICS}
    out["aligned_start"] = (shift, at_aligned["jerk_dimless"],
                            t["lin-reg"][S_VALUES.index(s)]["jerk_dimless"])
    return out


def print_offsets(studies: list, label: str, per_pair: bool) -> None:
    """Print the start-offset study of several pairs (see :func:`offset_study`)."""
    print(f"== {label}: geodesic vs the plain linear blend with B's loop started "
          f"{len(OFFSETS)} ways (offsets k/{len(OFFSETS)} of its cycle; 0 = --linear), s = 0.5")
    if per_pair:
        print(f"  {'pair':<16}" + "".join(f"{k:>24}" for k in OFFSET_METRICS))
        for a_name, b_name, st in studies:
            cells = [f"{geo / np.median(lin):5.2f} {geo / lin.min():5.2f} "
                     f"{int((geo < lin).sum()):2d}/{len(lin)}" for geo, lin in
                     (st[k] for k in OFFSET_METRICS)]
            print(f"  {a_name + '->' + b_name:<16}" + "".join(f"{c:>24}" for c in cells))
        print("  (each cell: geodesic / linear median over the offsets, geodesic / the lowest "
              "linear, and at how many offsets the geodesic is lower)")
        print("  DJ at s = 0.5: --linear; the linear blend with B's loop started at the aligned "
              "start (no warp); the registration blend; the geodesic")
        for a_name, b_name, st in studies:
            shift, dj_start, dj_reg = st["aligned_start"]
            print(f"  {a_name + '->' + b_name:<16}{st['jerk_dimless'][1][0]:8.1f}  start "
                  f"{shift:+.3f} cycles {dj_start:8.1f}  {dj_reg:8.1f}  "
                  f"{st['jerk_dimless'][0]:8.1f}")
    print_lower_cases(studies)
    for k in OFFSET_METRICS:
        geo = np.array([st[k][0] for _, _, st in studies])
        lin = np.array([st[k][1] for _, _, st in studies])
        below = geo[:, None] < lin
        print(f"  {k:<18} geodesic lower at {int(below.sum())}/{below.size} (pair, offset); "
              f"below the linear median on {int((geo < np.median(lin, axis=1)).sum())}"
              f"/{len(geo)} pairs, below every offset on {int(below.all(axis=1).sum())}"
              f"/{len(geo)}; geodesic / linear median {np.min(geo / np.median(lin, axis=1)):.2f}"
              f"..{np.max(geo / np.median(lin, axis=1)):.2f}")


def print_lower_cases(studies: list) -> None:
    """Where the linear blend's DJ is the lower one: how far B's start is from the aligned
    start (cycles, circular)."""
    dist = []
    for _, _, st in studies:
        geo, lin = st["jerk_dimless"]
        lose = np.array(OFFSETS)[geo >= lin]
        dist += list(np.abs((lose - st["aligned_start"][0] + 0.5) % 1.0 - 0.5))
    if dist:
        d = np.array(dist)
        print(f"  where the linear DJ is lower ({len(d)} cases): distance of B's start from the "
              f"aligned start, median {np.median(d):.3f}, 90 % within {np.quantile(d, 0.9):.3f}, "
              f"{int((d > 0.4).sum())} beyond 0.4 cycles")


def print_criteria(summary: list, label: str) -> None:
    """The issue's criteria over the pairs of ``summary`` [(a, b, rows)]."""
    print(f"== the issue's criteria, {label}: geodesic below linear (mean over s), geodesic "
          f"within {WORSE_INPUT_BOUND}x the worse input (max over s)")
    for m in CRITERIA:
        col = np.array([rows[m] for _, _, rows in summary])
        print(f"  {m:<18} below linear {int((col[:, 0] < 1).sum())}/{len(col)} "
              f"(ratio {col[:, 0].min():.2f}..{col[:, 0].max():.2f})   within "
              f"{WORSE_INPUT_BOUND}x worse input {int((col[:, 1] <= WORSE_INPUT_BOUND).sum())}"
              f"/{len(col)} (max {col[:, 1].max():.2f})")


def _peak(motion) -> float:
    """Where in the clip (fraction of its frames) the largest low-passed jerk of all joints
    is."""
    from scipy.ndimage import gaussian_filter1d

    from mocapgeo.blending import quality as bq
    from mocapgeo.body.kinematics import world_positions

    grid = bq.common_grid(world_positions(motion, end_sites=False), motion.frame_time)
    sigma = bq.LOWPASS_S * bq.COMMON_RATE
    trim = int(np.ceil(bq.TRIM_SIGMAS * sigma))
    smooth = gaussian_filter1d(grid, sigma, axis=0, mode="nearest")[trim:-trim]
    j = np.sqrt(np.sum(np.diff(smooth, n=3, axis=0) ** 2, axis=-1).mean(axis=1))
    return (trim + 1.5 + float(np.argmax(j))) / len(grid)


def _lower_legs_from(c_geo: np.ndarray, c_lin: np.ndarray, skeleton, lay) -> np.ndarray:
    """c_geo with the angle columns of the tibias (knees) taken from c_lin."""
    out = np.array(c_geo)
    cols = [k for k, c in enumerate(lay.angle_columns)
            if "tibia" in skeleton.joints[skeleton.channels[c].joint].name]
    out[:, cols] = c_lin[:, cols]
    return out


def stage_table(a_name: str, b_name: str) -> None:
    """Print the stage measures of one pair (see the module docstring)."""
    import dataclasses

    from mocapgeo import io
    from mocapgeo.blending import blend as bl
    from mocapgeo.blending import quality as bq
    from mocapgeo.blending import rootblend
    from mocapgeo.body.kinematics import world_positions
    from mocapgeo.manifold import closed as closed_curves
    from mocapgeo.manifold import curves, sphere

    a, b = io.load(str(_path(a_name))), io.load(str(_path(b_name)))
    ca, cb, _ = bl.cut_clips(a, b, "shape")
    m = ca.n_frames
    g = bl.geometry(ca, cb, "shape", m, S_VALUES)
    gl = bl.geometry(ca, cb, "shape", m, S_VALUES, method="linear-aligned")
    ft, sk = ca.motion.frame_time, ca.motion.skeleton
    print(f"== stages {a_name} -> {b_name} (aligned distance {g.length:.3f} rad)")
    print(f"  {'':<34}" + "".join(f"{k:>18}" for k in STAGE_METRICS) + "   peak at")

    def row(name, mo):
        q = _quality(mo)
        print(f"  {name:<34}" + "".join(f"{q[k]:18.5g}" for k in STAGE_METRICS)
              + f"   {_peak(mo):.2f}")

    loops = [c.motion.with_frames(c.motion.frames[:c.n_frames]) for c in (ca, cb)]
    row("A", loops[0])
    row("B", loops[1])
    back, _ = bl.assemble(bl.resample_clip(cb, m), curves.sample_times(cb.n_frames, True),
                          [cb, ca], (1.0, 0.0), [lambda x: x, lambda x: x],
                          cb.motion.frame_time, sk, "B@M")
    row(f"B through M={m} and back", back)
    for s in S_VALUES:
        n = bl.output_frames((1 - s) * ca.duration + s * cb.duration, ft, True)
        w = (1 - s, s)

        def play(curve, weights=w, n=n):
            return bl.to_motion(curve, g, ca, cb, weights, ft, sk, n, "x")[0]

        def at_clock(curve, weights, n=n, s=s):
            u = g.blend_time_inverse(curves.sample_times(n, True), s)
            return bl.assemble(curve, u, [ca, cb], weights, [lambda v: v, g.b_time], ft, sk,
                               "x")[0]

        end_a = g.srv_a.curve() + g.detail_a
        end_b = g.srv_b.curve() + g.detail_b
        row(f"s={s:.2f} A, own pace", play(end_a, (1.0, 0.0)))
        row(f"s={s:.2f} B, own pace", play(end_b, (0.0, 1.0)))
        row(f"s={s:.2f} A at blend clock", at_clock(end_a, (1.0, 0.0)))
        row(f"s={s:.2f} B at blend clock", at_clock(end_b, (0.0, 1.0)))
        q = closed_curves.project(sphere.slerp(g.srv_a.q, g.srv_b.q, s))
        slerp = curves.SRVCurve(q, (1 - s) * g.srv_a.length + s * g.srv_b.length,
                                (1 - s) * g.srv_a.start + s * g.srv_b.start, True).curve()
        row(f"s={s:.2f} geo, slerp only", play(slerp + (1 - s) * g.detail_a + s * g.detail_b))
        if s == 0.5:
            g0 = bl.geometry(ca, cb, "shape", m, S_VALUES,
                             options=bl.BlendOptions(detail_smoothing_s=0.0))
            raw0 = bl.to_motion(bl.blend_curve(g0, s), g0, ca, cb, w, ft, sk, n, "x")[0]
            row(f"s={s:.2f} geo-raw, no detail split", raw0)
            g_nb = dataclasses.replace(g, durations=(0.0, 0.0))
            raw_nb = play(bl.blend_curve(g_nb, s))
            row(f"s={s:.2f} geo-raw, no band limit", raw_nb)
            lay = bl.layout(sk, ca.root is not None)
            row(f"s={s:.2f} geo-raw, knees from lin-reg",
                play(_lower_legs_from(bl.blend_curve(g, s),
                                      bl.blend_curve(gl, s, method="linear-aligned"), sk, lay)))
        raw = play(bl.blend_curve(g, s))
        row(f"s={s:.2f} geo-raw", raw)
        row(f"s={s:.2f} geo", rootblend.fit_to_feet(raw, bl.fit_strength(s)))
        lin_reg = bl.to_motion(bl.blend_curve(gl, s, method="linear-aligned"), gl, ca, cb, w,
                               ft, sk, n, "x")[0]
        row(f"s={s:.2f} lin-reg", lin_reg)
        row(f"s={s:.2f} linear", bl.blend_clips(ca, cb, [s], space="shape",
                                                method="linear").motions[0])
        if s == 0.5:
            bands = [bq.jerk_bands(world_positions(mo, end_sites=False), ft, BAND_EDGES)
                     for mo in (raw0, raw_nb, raw, lin_reg)]
            for name, x in (("no split", bands[0]), ("split, no band limit", bands[1]),
                            ("split + band limit", bands[2])):
                print(f"  s={s:.2f} jerk by band (Hz), geo-raw ({name}) / lin-reg: "
                      + "  ".join(f"{lo:g}-{hi:g}: {a_ / b_:.2f}" for lo, hi, a_, b_ in
                                  zip(BAND_EDGES[:-1], BAND_EDGES[1:], x, bands[3])))
            print(f"  aligned distance: {g0.length:.3f} rad raw (1/cos(theta/2) = "
                  f"{1 / np.cos(g0.length / 2):.2f}), {g.length:.3f} rad split "
                  f"({1 / np.cos(g.length / 2):.2f})")


def self_blend() -> None:
    """16_15's loop blended at s = 0.5 with the same take's loop ``SELF_SHIFT`` frames later."""
    from mocapgeo import io
    from mocapgeo.blending import blend as bl

    a = io.load(str(_path("16_15")))
    _, _, cut = bl.cut_clips(a, a, "shape", cycles=(1, 1))
    w0, w1 = cut["a"]["window"]
    ca, cb, _ = bl.cut_clips(a, a, "shape",
                             windows=((w0, w1), (w0 + SELF_SHIFT, w1 + SELF_SHIFT)))
    rows = {"A": ca.motion.with_frames(ca.motion.frames[:ca.n_frames]),
            f"A {SELF_SHIFT} frames later": cb.motion.with_frames(cb.motion.frames[:cb.n_frames]),
            "geo s=0.5": bl.blend_clips(ca, cb, [0.5], space="shape").motions[0],
            "linear s=0.5": bl.blend_clips(ca, cb, [0.5], space="shape",
                                           method="linear").motions[0]}
    print(f"== 16_15 blended with itself {SELF_SHIFT} frames later (window {w0}..{w1})")
    for name, mo in rows.items():
        q = _quality(mo)
        print(f"  {name:<22}" + "".join(f"{k} {q[k]:9.4g}  " for k in
                                         ("foot_skating", *STAGE_METRICS)))


def speed(quick: bool) -> None:
    from mocapgeo import io
    from mocapgeo.blending import blend as bl

    a = io.load(str(_path("16_16")))   # 510 frames
    b = io.load(str(_path("16_11")))   # 534 frames
    a = a.with_frames(a.frames[:500])
    b = b.with_frames(b.frames[:500])
    reps = 1 if quick else 3
    for space in ("open", "shape"):
        ca, cb, _ = bl.cut_clips(a, b, space)
        bl.blend_clips(ca, cb, [0.5], space=space, samples=200)     # compile / warm up
        t0 = time.process_time()
        for _ in range(reps):
            bl.blend_clips(ca, cb, [0.5], space=space, samples=200)
        dt = (time.process_time() - t0) / reps
        t0 = time.process_time()
        for _ in range(reps):
            bl.blend(a, b, [0.5], space=space, samples=200)
        full = (time.process_time() - t0) / reps
        print(f"  {space:<6} blend of two 500-frame takes at M = 200: {dt * 1000:7.1f} ms CPU; "
              f"with cutting the takes to loops {full * 1000:7.1f} ms   target <= 1000 ms")


def main(argv: list[str]) -> int:
    quick = "--quick" in argv
    pairs = PAIRS[:2] if quick or not SUBJECT16.is_dir() else PAIRS
    if not SUBJECT16.is_dir():
        pairs = [("16_15", "16_35")]
    summary, per_s = [], []
    for a_name, b_name in pairs:
        print(f"== {a_name} (walk) -> {b_name} (run), shape space, s = {S_VALUES}")
        t = pair_table(a_name, b_name)
        rows = {}
        for metric in METRICS:
            rows[metric] = pair_rows(t, metric)
        summary.append((a_name, b_name, rows))
        per_s.append((a_name, b_name, t))
    print("== summary per pair: geo/linear (mean over s), geo/worse input (max over s)")
    print("| pair | " + " | ".join(METRICS) + " |")
    print("|---|" + "---|" * len(METRICS))
    for a_name, b_name, rows in summary:
        print(f"| {a_name} -> {b_name} | " + " | ".join(
            f"{rows[m][0]:.2f} / {rows[m][1]:.2f}" for m in METRICS) + " |")
    print("== over all pairs (interp: max over s of blend / A^(1-s) B^s)")
    for m in METRICS:
        col = np.array([rows[m] for _, _, rows in summary])
        print(f"  {m:<18} geo/linear {col[:, 0].min():.2f}..{col[:, 0].max():.2f} (geo lower "
              f"on {int((col[:, 0] < 1).sum())}/{len(col)})  geo/worse input "
              f"{col[:, 1].min():.2f}..{col[:, 1].max():.2f} (<= 1.1 on "
              f"{int((col[:, 1] <= 1.1).sum())}/{len(col)})  interp: geo "
              f"{col[:, 2].min():.2f}..{col[:, 2].max():.2f}, linear "
              f"{col[:, 3].min():.2f}..{col[:, 3].max():.2f}")
    print_criteria(summary, f"the {len(summary)} pairs above")
    print("== dimensionless jerk per s, all joints · feet: inputs A, B; geodesic / linear")
    for a_name, b_name, t in per_s:
        dj = [f"{t['inputs'][k]['jerk_dimless']:.0f} · {t['inputs'][k]['foot_jerk_dimless']:.0f}"
              for k in ("A", "B")]
        cells = [" / ".join(f"{q[m]:.0f}" for q in t[name]) for m in
                 ("jerk_dimless", "foot_jerk_dimless") for name in ("geo", "linear")]
        print(f"| {a_name} -> {b_name} | {dj[0]} | {dj[1]} | " + " | ".join(cells) + " |")
    studies = [(a_name, b_name, offset_study(a_name, b_name, t)) for a_name, b_name, t in per_s]
    print_offsets(studies, f"the {len(studies)} pairs above", per_pair=True)
    if SUBJECT16.is_dir() and not quick:
        from mocapgeo.errors import MocapError

        unseen, unseen_studies, skipped = [], [], []
        for a_name, b_name in UNSEEN_PAIRS:
            try:
                t = pair_table(a_name, b_name)
            except MocapError as e:
                skipped.append(f"{a_name}/{b_name}: {e}")
                continue
            unseen.append((a_name, b_name, {m: pair_rows(t, m, show=False) for m in METRICS}))
            unseen_studies.append((a_name, b_name, offset_study(a_name, b_name, t)))
        label = f"{len(unseen)} held-out pairs ({', '.join(UNSEEN_WALKS)} x {', '.join(UNSEEN_RUNS)})"
        print_criteria(unseen, label)
        for line in skipped:
            print(f"  skipped {line}")
        print_offsets(unseen_studies, f"the {len(unseen)} held-out pairs", per_pair=False)
        print("== both sets")
        print_lower_cases(studies + unseen_studies)
    for a_name, b_name in (STAGE_PAIRS if SUBJECT16.is_dir() and not quick else pairs[:1]):
        stage_table(a_name, b_name)
    self_blend()
    print("== speed (one core)")
    speed(quick)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
