"""Seam metrics of a loop: how a clip of M frames joins itself when played over and over.

A loop is given as its M frames plus ``end``, the value the clip would reach at time T (for
an original window: the captured frame M; for a closed curve: the end of its closing segment,
which equals frame 0 once closed).  With h the frame time:

- pose gap (paper eq. 10): |end - c_0| per channel;
- velocity gap (eq. 11): |c'(T) - c'(0)| = |(end - c_{M-1}) - (c_1 - c_0)| / h (norm);
- seam jerk: the frame-to-frame velocity change where the played loop wraps,
  |c_1 - 2 c_0 + c_{M-1}|, against the median of |c_{k+1} - 2 c_k + c_{k-1}| inside the clip;
- world gap (eq. 12): |W(end) - W(c_0)| per joint, and the world step where the loop wraps,
  |W(c_0) - W(c_{M-1})|, against the median frame-to-frame movement of each joint;
- world acceleration at the seam: the joints' mean |W_1 - 2 W_0 + W_(M-1)| and
  |W_0 - 2 W_(M-1) + W_(M-2)| (the larger), against the median of the same inside the clip:
  1 = the seam is C1 in world space, as smooth as any frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, eq=False)
class AngleSeam:
    """Angle-space seam of a loop (radians; rad/s for the velocity gap).

    pose_gap: (n,) |end - c_0| per channel; velocity_gap: |c'(T) - c'(0)|;
    seam_jerk, median_jerk: velocity change (rad per frame) at the wrap and its interior
    median; jerk_ratio = seam_jerk / median_jerk.
    """

    pose_gap: np.ndarray
    velocity_gap: float
    seam_jerk: float
    median_jerk: float

    @property
    def jerk_ratio(self) -> float:
        return self.seam_jerk / self.median_jerk if self.median_jerk > 0 else float("inf")


@dataclass(frozen=True, eq=False)
class WorldSeam:
    """World-space seam of a loop (file length units).

    gap: (P,) |W(end) - W(c_0)| per point (eq. 12); step: (P,) |W(c_0) - W(c_{M-1})| where the
    loop wraps; median_step: (P,) each point's median frame-to-frame movement inside the clip.
    """

    gap: np.ndarray
    step: np.ndarray
    median_step: np.ndarray
    seam_accel: float = 0.0
    median_accel: float = 0.0

    @property
    def accel_ratio(self) -> float:
        """World acceleration at the seam over its median inside (1 = C1 like any frame)."""
        if self.median_accel > 0:
            return self.seam_accel / self.median_accel
        return 1.0 if self.seam_accel == 0 else float("inf")

    @property
    def step_ratio(self) -> float:
        """Mean seam step over the mean of the points' median steps (1 = a typical frame)."""
        med = float(np.mean(self.median_step))
        return float(np.mean(self.step)) / med if med > 0 else float("inf")


def angle_seam(curve: np.ndarray, end: np.ndarray, frame_time: float) -> AngleSeam:
    """Seam of the loop ``curve`` (M, n) whose closing segment ends at ``end`` (n,)."""
    c = np.asarray(curve, dtype=np.float64)
    e = np.asarray(end, dtype=np.float64)
    if len(c) < 3:
        raise ValueError(f"a loop needs at least 3 frames, got {len(c)}")
    pose_gap = np.abs(e - c[0])
    vgap = float(np.linalg.norm((e - c[-1]) - (c[1] - c[0]))) / frame_time
    seam = float(np.linalg.norm(c[1] - 2 * c[0] + c[-1]))
    inner = np.linalg.norm(c[2:] - 2 * c[1:-1] + c[:-2], axis=1)
    return AngleSeam(pose_gap, vgap, seam, float(np.median(inner)))


def world_seam(points: np.ndarray, end: np.ndarray) -> WorldSeam:
    """Seam of the loop's world positions ``points`` (M, P, 3); ``end`` (P, 3) at time T."""
    w = np.asarray(points, dtype=np.float64)
    e = np.asarray(end, dtype=np.float64)
    gap = np.linalg.norm(e - w[0], axis=-1)
    step = np.linalg.norm(w[0] - w[-1], axis=-1)
    med = np.median(np.linalg.norm(np.diff(w, axis=0), axis=-1), axis=0)
    acc = np.mean(played_accel(w), axis=1)
    seam_acc = float(max(acc[0], acc[1]))
    inner = acc[2:-1] if len(acc) > 4 else acc
    return WorldSeam(gap, step, med, seam_acc, float(np.median(inner)))


def played_accel(points: np.ndarray) -> np.ndarray:
    """|W_(k+1) - 2 W_k + W_(k-1)| (M + 1, P) of the loop's points (M, P, 3) played over and
    over: row k is at frame k - 1 of the clip (row 0: frame M-1 before the wrap, row 1: frame 0,
    row M: frame M-1 again)."""
    w = np.asarray(points, dtype=np.float64)
    played = np.concatenate([w[-2:], w, w[:1]])          # ..., M-2, M-1 | 0..M-1 | 0
    return np.linalg.norm(played[2:] - 2 * played[1:-1] + played[:-2], axis=-1)


def capture_accel_ratio(loop: np.ndarray, window: np.ndarray) -> float:
    """One point's acceleration where the loop wraps, over the larger of its median inside the
    loop and the capture's own at the window's last frame: 1 = no rougher at the seam than
    inside the loop or than the capture is there (1 also for a point that does not move).

    loop: (M, 3) the point in the loop; window: (M + 1, 3) in the captured window, its last
    row the captured frame M (so frame M-1's acceleration is the capture's own).
    """
    acc = played_accel(np.asarray(loop, dtype=np.float64)[:, None])[:, 0]
    c = np.asarray(window, dtype=np.float64)[-3:]
    seam = max(acc[0], acc[1])
    scale = max(float(np.median(acc[2:-1])), float(np.linalg.norm(c[2] - 2 * c[1] + c[0])))
    if scale > 0:
        return float(seam / scale)
    return 1.0 if seam == 0 else float("inf")
