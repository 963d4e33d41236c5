"""Benchmark of ``mocapgeo mean``: the movement/detail split (issue 5), before and after.

Sets of CMU subject 16 (six walks, four runs, a walk and a run) are averaged in closed and
shape space by:

- before  : the earlier mean (``mocapgeo/ops/mean.py`` at ``BASELINE_COMMIT``, read from
            git history): the geometry on the raw curves, in shape space the Karcher rounds on
            raw (unsmoothed) DP warps; foot-fitted root;
- no-split: the current code with ``detail_smoothing_s=0`` (shape space: smoothed warps, raw
            curves);
- after   : the current default (movement through the Karcher mean, details averaged
            linearly at the aligned times, smoothed warps); foot-fitted root;
- after-raw: the same mean without the foot fit;
- linear  : the weighted average of the curves at the same aligned times and clock
            (``method="linear"``), root not foot-fitted (the baseline, as ``blend --linear``).

Measures (``mocapgeo.blending.quality``, world-space forward kinematics): foot skating
(units/s), raw and low-passed jerk (units/s^3), dimensionless jerk, motion speed; the inputs'
own loops give min / mean / max.  Each mean's Karcher convergence (iterations, final gradient,
cost first -> last) and its CPU time (time.process_time, one BLAS thread).  The two-motion set
is compared with the shape-space blend at s = 0.5 (the same thing in spirit).

    .venv/bin/python bench/mean.py [--quick]
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from mocapgeo.threads import single_blas_thread

single_blas_thread()

import numpy as np
from _paths import SAMPLES, SUBJECT16

#: the session-2 code (before the split reached the mean)
BASELINE_COMMIT = "7d2dadfade5b26723c592962c96e9c2c20ba07a5"
WALKS = ("16_15", "16_16", "16_21", "16_22", "16_31", "16_32")
RUNS = ("16_35", "16_36", "16_45", "16_46")
PAIR = ("16_15", "16_35")
#: (name, takes, spaces)
SETS = (("6 walks", WALKS, ("closed", "shape")), ("4 runs", RUNS, ("closed", "shape")),
        ("walk + run", PAIR, ("shape",)))
#: the set on the shipped samples when the shared data is absent (or --quick)
QUICK_SETS = (("walk + run", PAIR, ("closed", "shape")),)
METRICS = ("foot_skating", "jerk", "jerk_smooth", "jerk_dimless", "motion_speed")
METHODS = ("before", "no-split", "after", "after-raw", "linear")
#: guards the ratios against a zero measure
TINY = 1e-300


def _path(name: str) -> Path:
    p = SUBJECT16 / f"{name}.amc"
    return p if p.is_file() else SAMPLES / f"{name}.amc"


def baseline():
    """``ops/mean.py`` at ``BASELINE_COMMIT`` as module ``baseline_mean``
    (:func:`_history.module_at`)."""
    from _history import module_at

    return module_at(BASELINE_COMMIT, "mocapgeo/ops/mean.py", "baseline_mean")


def _timed(fn, *args, **kw):
    t0 = time.process_time()
    out = fn(*args, **kw)
    return out, time.process_time() - t0


def run_set(motions, space: str, old) -> dict:
    """Every method's mean of ``motions`` in ``space``: {method: (motion, report, seconds)},
    plus the inputs' loops under 'inputs'."""
    import dataclasses

    from mocapgeo.blending import mean as mn
    from mocapgeo.blending import rootblend

    out = {}
    res, dt = _timed(old.mean_motion, motions, space=space)
    out["before"] = (res.motion, res.report, dt)
    if space == "shape":
        res, dt = _timed(mn.mean_motion, motions, space=space,
                         options=dataclasses.replace(mn.MEAN_OPTIONS, detail_smoothing_s=0.0))
        out["no-split"] = (res.motion, res.report.to_dict(), dt)
    res, dt = _timed(mn.mean_motion, motions, space=space, fit_feet=False)
    out["after-raw"] = (res.motion, res.report.to_dict(), dt)
    w = np.asarray(res.report.weights)
    strength = float(np.clip((1.0 - w.max()) / mn.MEAN_OPTIONS.fit_ramp, 0.0, 1.0))
    fitted, dt_fit = _timed(rootblend.fit_to_feet, res.motion, strength)
    out["after"] = (fitted, res.report.to_dict(), dt + dt_fit)
    res, dt = _timed(mn.mean_motion, motions, space=space, method="linear", fit_feet=False)
    out["linear"] = (res.motion, res.report.to_dict(), dt)
    clips, _ = mn.clips_for(motions, space)
    out["inputs"] = [c.motion.with_frames(c.motion.frames[:c.n_frames]) for c in clips]
    return out


def print_set(name: str, space: str, runs: dict) -> dict:
    """Print one set's table; return {method: {metric: value}} and the inputs' stats."""
    from mocapgeo.blending import quality as bq

    inputs = [bq.quality(mo) for mo in runs["inputs"]]
    rep = runs["after"][1]
    cycles = [c.get("cycles", "-") for c in rep["cuts"]] if rep["cuts"] else ["whole"]
    print(f"== {name}, {space} space ({len(inputs)} inputs, gait cycles per clip {cycles})")
    print(f"  {'':<12}" + "".join(f"{k:>14}" for k in METRICS)
          + f"{'/ worse in':>11}{'/ linear':>9}  (smooth jerk)")
    for label, fn in (("inputs min", np.min), ("inputs mean", np.mean), ("inputs max", np.max)):
        print(f"  {label:<12}" + "".join(f"{fn([q[k] for q in inputs]):14.5g}"
                                         for k in METRICS))
    table = {method: bq.quality(runs[method][0]) for method in METHODS if method in runs}
    worst = {k: max(max(q[k] for q in inputs), TINY) for k in METRICS}
    for method, q in table.items():
        lin = max(table["linear"]["jerk_smooth"], TINY)
        print(f"  {method:<12}" + "".join(f"{q[k]:14.5g}" for k in METRICS)
              + f"{q['jerk_smooth'] / worst['jerk_smooth']:11.2f}"
              + f"{q['jerk_smooth'] / lin:9.2f}")
    for method in ("before", "no-split", "after"):
        if method not in runs:
            continue
        r, dt = runs[method][1], runs[method][2]
        print(f"  {method:<9} Karcher: {r['iterations']} iterations, "
              f"{'converged' if r['converged'] else 'NOT converged'}, gradient "
              f"{r['gradient']:.2e}, cost {r['costs'][0]:.5f} -> {r['costs'][-1]:.5f}, "
              f"distances {min(r['distances']):.3f}..{max(r['distances']):.3f}; "
              f"{dt:.1f} s CPU")
    return {"table": table, "worst": worst,
            "input_mean": {k: float(np.mean([q[k] for q in inputs])) for k in METRICS}}


def pair_blend(names) -> None:
    """The shape-space blend at s = 0.5 of the two-motion set, geodesic and linear."""
    from mocapgeo import io
    from mocapgeo.blending import blend as bl
    from mocapgeo.blending import quality as bq

    a, b = (io.load(str(_path(n))) for n in names)
    print(f"== blend {names[0]} -> {names[1]} at s = 0.5, shape space (compare the mean above)")
    for label, kw in (("geodesic", {}), ("linear", {"method": "linear"})):
        res, dt = _timed(bl.blend, a, b, [0.5], space="shape", **kw)
        q = bq.quality(res.motions[0])
        print(f"  {label:<12}" + "".join(f"{q[k]:14.5g}" for k in METRICS) + f"   {dt:.1f} s CPU")


def main(argv: list[str]) -> int:
    from mocapgeo import io

    quick = "--quick" in argv or not SUBJECT16.is_dir()
    sets = QUICK_SETS if quick else SETS
    old = baseline()
    summary = []
    for name, takes, spaces in sets:
        motions = [io.load(str(_path(t))) for t in takes]
        for space in spaces:
            res = print_set(name, space, run_set(motions, space, old))
            summary.append((name, space, res))
        if len(takes) == 2:
            pair_blend(takes)
    print("== summary: after / before, after / linear, after / worse input "
          "(foot skating, raw, smooth and dimensionless jerk)")
    keys = METRICS[:4]
    print("| set | space | " + " | ".join(keys) + " |")
    print("|---|---|" + "---|" * len(keys))
    for name, space, res in summary:
        t, worst = res["table"], res["worst"]
        cells = [f"{t['after'][k] / max(t['before'][k], TINY):.2f} · "
                 f"{t['after'][k] / max(t['linear'][k], TINY):.2f} · "
                 f"{t['after'][k] / worst[k]:.2f}" for k in keys]
        print(f"| {name} | {space} | " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
