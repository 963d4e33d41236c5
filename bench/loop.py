"""Benchmark: loopify against an animator's crossfade loop, and loopify's speed.

    .venv/bin/python bench/loop.py [--data ../shared/data]

Baseline: on the same window i..j (frame j repeats frame i), the last 1/3 s before the seam is
crossfaded into the frames that precede frame i in the take (smoothstep weights), so the
played loop runs from frame j-1 into frame i along captured motion (the usual game-engine
loop fix).  Takes whose window leaves no 1/3 s before frame i use the 1/3 s after frame j,
faded into the first frames instead.

Measures, on the played loop (joint rotations in loopify's chart, radians: Euler angles, and
rotation vectors for the joints near gimbal lock, whose Euler angles jump while they barely
turn; the baseline fades in the same chart; the root's rotation is left out, as it carries the
turn of turning loops, which loopify handles apart):
- seam jerk: velocity change where the loop wraps / median inside (1 = as smooth as inside);
- added jerk: the largest difference, anywhere in the loop, between the loop's frame-to-frame
  velocity change and the capture's own at the same frame, over the median (a crossfade moves
  its roughness into the fade, a seam fix can put it anywhere; the capture's own spikes cancel);
- change: RMS and maximum change of the angles against the original window (degrees).
Speed: loopify of a 500-frame, 62-channel take (median of repeated runs, after a warm-up),
against a 0.5 s budget.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

from mocapgeo.threads import single_blas_thread

single_blas_thread()              # one BLAS thread, as the command line runs (before numpy)

import numpy as np
from _paths import ROOT, SAMPLES, SHARED

sys.path.insert(0, str(ROOT))

from mocapgeo.body.rotations import continuous_euler
from mocapgeo.io import load
from mocapgeo.loop.loopify import loopify
from mocapgeo.loop.seam import angle_seam

#: the baseline's fade length (seconds)
FADE_S = 1.0 / 3.0
#: the time budget for a 500-frame, 62-channel take (seconds)
BUDGET_S = 0.5
#: timing repetitions
REPEAT = 5
TAKES = ["16_15", "16_16", "16_21", "16_31", "16_35", "16_36", "16_45", "16_55", "16_58"]
OTHERS = ["bvh/cmu-imusim-motionbuilder/16_15.bvh", "bvh/pymo/AV_8Walk_Meredith_HVHA_Rep1.bvh",
          "bvh/mixamo/Joe_Walk-In-Circle.bvh"]


def crossfade(angles: np.ndarray, i: int, j: int, fade: int) -> np.ndarray | None:
    """The crossfaded loop (M, n) of angles (F, n) on window i..j, or None if no room."""
    m = j - i
    u = (np.arange(fade) + 1.0) / (fade + 1.0)
    w = u * u * (3 - 2 * u)  # smoothstep 0 -> 1
    loop = angles[i:j].copy()
    if i >= fade:  # the tail fades into the frames before i
        loop[m - fade:] = (1 - w)[:, None] * angles[j - fade:j] + w[:, None] * angles[i - fade:i]
        return loop
    if j + fade <= len(angles):  # the frames after j fade into the head
        loop[:fade] = (1 - w)[:, None] * angles[j:j + fade] + w[:, None] * angles[i:i + fade]
        return loop
    return None


def _second_differences(played: np.ndarray) -> np.ndarray:
    """(M, n) c_{k+1} - 2 c_k + c_{k-1} of a loop (M, n) played over and over."""
    ring = np.concatenate([played[-1:], played, played[:1]])
    return ring[2:] - 2 * ring[1:-1] + ring[:-2]


def measures(loop: np.ndarray, take: np.ndarray, i: int, j: int, frame_time: float) -> dict:
    """Measures of a loop (M, n) made from frames i..j of the take's angles (F, n)."""
    s = angle_seam(loop, loop[0], frame_time)
    natural = take[i + 1:j + 1] - 2 * take[i:j] + take[i - 1:j - 1]
    added = np.linalg.norm(_second_differences(loop) - natural, axis=1)
    change = np.rad2deg(loop - take[i:j])
    return {"seam": s.jerk_ratio, "added": float(added.max() / s.median_jerk),
            "rms": float(np.sqrt(np.mean(change ** 2))), "max": float(np.abs(change).max())}


def compare(path: Path) -> tuple[dict, dict] | None:
    m = load(str(path))
    res = loopify(m)
    i, j = res.window.start, res.window.end
    lay = res.layout
    k = len(lay.rot)
    joints = np.isin(lay.rot, m.skeleton.columns("joint_rotation"))
    take = lay.chart.encode(continuous_euler(m).angles(lay.rot))[:, joints]
    base = crossfade(take, i, j, max(2, round(FADE_S * m.fps)))
    if base is None or i < 1:
        return None
    # loopify's curve unwraps the window on its own: shift it onto the take's unwrapping
    ours = res.curve_after[:-1, :k][:, joints] + (take[i] - res.curve_before[0, :k][joints])
    return measures(ours, take, i, j, m.frame_time), measures(base, take, i, j, m.frame_time)


def speed(path: Path) -> float:
    m = load(str(path))
    m = m.with_frames(m.frames[:500])
    loopify(m)
    times = []
    for _ in range(REPEAT):
        t = time.perf_counter()
        loopify(m)
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", default=str(SHARED))
    args = ap.parse_args()
    data = Path(args.data)
    paths = [data / "cmu" / "subject16" / f"{t}.amc" for t in TAKES] + [data / o for o in OTHERS]
    paths = [p for p in paths if p.is_file()] or [SAMPLES / f"{t}.amc"
                                                  for t in ("16_15", "16_35")]
    print(f"{'take':34s} {'seam jerk':>17s} {'added jerk':>17s} {'RMS change':>17s} "
          f"{'max change':>17s}")
    print(f"{'':34s} {'loop / xfade':>17s} {'loop / xfade':>17s} {'loop / xfade':>17s} "
          f"{'loop / xfade':>17s}")
    wins = {"seam": 0, "added": 0, "rms": 0, "max": 0}
    n = 0
    for p in paths:
        out = compare(p)
        if out is None:
            print(f"{p.name:34s} (skipped: no room for the fade)")
            continue
        ours, theirs = out
        n += 1
        cells = []
        for k in ("seam", "added", "rms", "max"):
            wins[k] += ours[k] < theirs[k]
            cells.append(f"{ours[k]:7.2f} / {theirs[k]:7.2f}")
        print(f"{p.name:34s} " + " ".join(f"{c:>17s}" for c in cells))
    print(f"loopify wins on {n} takes: " + ", ".join(f"{k} {v}/{n}" for k, v in wins.items()))
    timing = next((p for p in paths if p.name == "16_16.amc"), paths[0])
    t = speed(timing)
    print(f"loopify, 500 frames of {timing.name}: {t:.3f} s (budget {BUDGET_S} s, "
          f"ratio {t / BUDGET_S:.2f})")


if __name__ == "__main__":
    main()
