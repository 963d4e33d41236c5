"""Benchmark of ``mocapgeo blend``: geodesic blends against linear blending, and speed.

For walk/run pairs of CMU subject 16 (the issue's pairs and unseen ones) each take is cut to
one gait cycle and made a loop (as ``blend --space shape`` does); then, at s = 0.25, 0.5,
0.75, world-space foot skating and jerk, raw and dimensionless (``mocapgeo.ops.blendquality``),
of:

- geo      : the shape-space geodesic blend with the foot-fitted root (the default);
- geo-raw  : the same without the foot fit (root from the blended speed and turn only);
- linear   : the plain linear blend of the joint angles (``--linear``, the baseline);
- lin-reg  : linear blend after the same alignment and clock (a registration-curve blend);

and the inputs' own loops.  Measures: foot skating (units/s; also with half and double the
contact height, and with one floor for all foot points, the former rule), foot slide fraction,
raw / low-passed / dimensionless jerk of all joints and of the foot points.  Ratios are
against the worse input, against the linear blend in the same run and against the inputs
interpolated geometrically (A^(1-s) B^s).  Speed: one blend of two 500-frame takes at
M = 200 (open and shape), after compilation, single-threaded.

    .venv/bin/python bench/blend.py [--quick]
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
SHARED = Path(os.environ.get("MOCAPGEO_SHARED", ROOT.parent / "shared")) / "data"
SUBJECT16 = SHARED / "cmu" / "subject16"
SAMPLES = ROOT / "data" / "samples"
PAIRS = [("16_15", "16_35"), ("16_21", "16_45"), ("16_16", "16_36"), ("16_31", "16_55"),
         ("16_22", "16_46"), ("16_58", "16_56"), ("16_24", "16_37"), ("16_32", "16_46"),
         ("16_11", "16_38")]
#: measures printed per pair (see mocapgeo.ops.blendquality); the skating at half and double
#: the contact height, and with the former single floor, checks that the contact detection
#: does not decide the comparison
METRICS = ("foot_skating", "skating_H/2", "skating_2H", "foot_skating_take_floor", "foot_slide", "jerk", "jerk_smooth",
           "jerk_dimless", "foot_jerk_smooth", "foot_jerk_dimless")
S_VALUES = (0.25, 0.5, 0.75)
#: guards the ratios against a zero measure
TINY = 1e-300
METHODS = ("geo", "geo-raw", "linear", "lin-reg")


def _path(name: str) -> Path:
    p = SUBJECT16 / f"{name}.amc"
    return p if p.is_file() else SAMPLES / f"{name}.amc"


def _quality(motion) -> dict:
    from mocapgeo.ops import blendquality as bq

    q = bq.quality(motion)
    q["skating_H/2"] = bq.foot_skating(motion, contact_height=bq.POINT_CONTACT_HEIGHT / 2)
    q["skating_2H"] = bq.foot_skating(motion, contact_height=bq.POINT_CONTACT_HEIGHT * 2)
    return q


def pair_table(a_name: str, b_name: str) -> dict:
    from mocapgeo import io
    from mocapgeo.ops import blend as bl
    a, b = io.load(str(_path(a_name))), io.load(str(_path(b_name)))
    ca, cb, _ = bl.prepare(a, b, "shape")
    inputs = {"A": _quality(ca.motion), "B": _quality(cb.motion)}
    runs = {"geo": {"linear": False, "fit_feet": True},
            "geo-raw": {"linear": False, "fit_feet": False},
            "linear": {"linear": True, "fit_feet": False},
            "lin-reg": {"linear": "aligned", "fit_feet": False}}
    out = {"inputs": inputs}
    for name, kw in runs.items():
        res = bl.blend_clips(ca, cb, S_VALUES, space="shape", **kw)
        out[name] = [_quality(m) for m in res.motions]
    return out


def print_pair(t: dict, metric: str) -> tuple[float, float, float, float]:
    """Print one measure; return (geo / linear mean over s, max over s of geo / worse input,
    max over s of geo and of linear / the inputs interpolated geometrically, A^(1-s) B^s)."""
    a, b = t["inputs"]["A"][metric], t["inputs"]["B"][metric]
    worst = max(a, b, TINY)
    interp = [max(a, TINY) ** (1 - s) * max(b, TINY) ** s for s in S_VALUES]
    print(f"  {metric:<18} inputs A {a:10.4g}  B {b:10.4g}   A^(1-s) B^s "
          + "  ".join(f"{v:10.4g}" for v in interp))
    for name in METHODS:
        vals = [q[metric] for q in t[name]]
        print(f"    {name:<8} " + "  ".join(f"s={s:.2f} {v:10.4g}" for s, v in
                                             zip(S_VALUES, vals))
              + f"   max/worse input {max(vals) / worst:5.2f}")
    geo = [q[metric] for q in t["geo"]]
    lin = [q[metric] for q in t["linear"]]
    return (np.mean(geo) / max(np.mean(lin), TINY), max(geo) / worst,
            max(g / i for g, i in zip(geo, interp)), max(v / i for v, i in zip(lin, interp)))


def speed(quick: bool) -> None:
    from mocapgeo import io
    from mocapgeo.ops import blend as bl

    a = io.load(str(_path("16_16")))   # 510 frames
    b = io.load(str(_path("16_11")))   # 534 frames
    a = a.with_frames(a.frames[:500])
    b = b.with_frames(b.frames[:500])
    reps = 1 if quick else 3
    for space in ("open", "shape"):
        ca, cb, _ = bl.prepare(a, b, space)
        bl.blend_clips(ca, cb, [0.5], space=space, samples=200)     # compile / warm up
        t0 = time.perf_counter()
        for _ in range(reps):
            bl.blend_clips(ca, cb, [0.5], space=space, samples=200)
        dt = (time.perf_counter() - t0) / reps
        t0 = time.perf_counter()
        bl.prepare(a, b, space)
        dp = time.perf_counter() - t0
        print(f"  {space:<6} blend of two 500-frame takes at M = 200: {dt * 1000:7.1f} ms "
              f"(+ {dp * 1000:6.1f} ms to cut the takes to loops)   target <= 1000 ms")


def main(argv: list[str]) -> int:
    quick = "--quick" in argv
    pairs = PAIRS[:2] if quick or not SUBJECT16.is_dir() else PAIRS
    if not SUBJECT16.is_dir():
        pairs = [("16_15", "16_35")]
    summary = []
    for a_name, b_name in pairs:
        print(f"== {a_name} (walk) -> {b_name} (run), shape space, s = {S_VALUES}")
        t = pair_table(a_name, b_name)
        rows = {}
        for metric in METRICS:
            rows[metric] = print_pair(t, metric)
        summary.append((a_name, b_name, rows))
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
    print("== speed (one core)")
    speed(quick)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
