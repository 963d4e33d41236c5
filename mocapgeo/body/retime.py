"""Copies of a take that show the same motion: replayed at another pace, at another frame
rate, or lightly blurred.  A distance between motions should see each as the take itself
(docs/metric.md; tests/test_metric.py and bench/metric.py use them on real takes).

    pace_warp(amplitude) -> gamma             t + a sin(2 pi t) / (2 pi): pace within 1 +- a
    replay(motion, gamma) -> Motion           frame j shows the take at time gamma(t_j)
    decimate(motion, step) -> Motion          every step-th frame, at step times the frame time
    blur(motion, sigma) -> Motion             every channel low-passed (Gaussian, frames)

Rotation channels are unwrapped along time before they are interpolated or filtered (an
angle that crosses +-180 degrees moves by a little, not by a turn).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from mocapgeo.body.model import Motion


def pace_warp(amplitude: float) -> Callable[[np.ndarray], np.ndarray]:
    """gamma(t) = t + a sin(2 pi t) / (2 pi) on [0, 1]: gamma(0) = 0, gamma(1) = 1, pace
    gamma'(t) = 1 + a cos(2 pi t) within 1 +- a (|a| < 1: a smooth, increasing warp)."""
    a = float(amplitude)
    if not abs(a) < 1:
        raise ValueError(f"the pace amplitude must be within (-1, 1), not {amplitude}")
    return lambda t: np.asarray(t, dtype=np.float64) + a * np.sin(2 * np.pi * t) / (2 * np.pi)


def _unwrapped(motion: Motion) -> np.ndarray:
    """(F, C) the frames, rotation channels unwrapped along time (in the file's unit)."""
    frames = np.array(motion.frames)
    rot = motion.skeleton.rotation_columns()
    period = 360.0 if motion.skeleton.angle_unit == "deg" else 2 * np.pi
    if len(rot) and len(frames):
        frames[:, rot] = np.unwrap(frames[:, rot], axis=0, period=period)
    return frames


def replay(motion: Motion, gamma: Callable[[np.ndarray], np.ndarray]) -> Motion:
    """The take replayed by the time warp ``gamma`` of [0, 1]: as many frames, frame j shows
    it at normalized time gamma(j / (F - 1)) (channels interpolated by a cubic spline through
    the frames, which, unlike a linear one, does not blur the take between frames)."""
    from mocapgeo.manifold.curves import evaluate

    t = np.linspace(0.0, 1.0, motion.n_frames)
    return motion.with_frames(evaluate(_unwrapped(motion), gamma(t), kind="cubic"))


def decimate(motion: Motion, step: int) -> Motion:
    """Every ``step``-th frame (from the first), at ``step`` times the frame time: the take
    as a camera at 1 / step of the frame rate would have seen it."""
    step = int(step)
    if step < 1:
        raise ValueError(f"step must be at least 1, not {step}")
    return motion.with_frames(motion.frames[::step], frame_time=motion.frame_time * step)


def blur(motion: Motion, sigma: float) -> Motion:
    """Every channel low-passed by a zero-phase Gaussian of ``sigma`` frames; the ends keep
    their pose and pace (:func:`mocapgeo.manifold.curves.lowpass`: holding the end frames
    instead would stop the motion for a few frames at each end, a visible change)."""
    from mocapgeo.manifold.curves import lowpass

    return motion.with_frames(lowpass(_unwrapped(motion), float(sigma)))
