"""The loop window: which frames i..j-1 of a take loop best (frame j would repeat frame i).

Each frame gets a feature vector: world joint positions relative to the root's horizontal
position and heading (so a walk forward or round a bend looks the same at every cycle), in
skeleton heights, plus joint-angle velocities (central differences over ``velocity_span_s``),
each group scaled to unit RMS spread.  The seam cost of a window is the squared feature
distance between frames i and j (poses and velocities agree).

Gait cycles are found from the periodicity of the features: the average squared difference
d(p) = mean_k |x_{k+p} - x_k|^2 over lags p (an FFT autocorrelation, YIN-like); the cycle
period is the first clear dip.  A gait cycle is two steps: with left and right told apart
by the world positions, the half-cycle (the other foot forward) does not dip.  Windows are
then sought at lags near whole multiples of the period, with both seam frames inside the
steady part of the take (each matched one period away), so the standing start and stop of a
take do not pair up.  Takes without a clear period (a jump) use any lag of at least
``min_loop_s``.  Only windows whose two seam frames put every joint near its place (in
world space) take part; among the near-best of them, small joint-angle gaps are required and
the seam goes where the body moves least and most evenly (see :func:`_best_pair`).  Settings:
:class:`WindowOptions`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mocapgeo.body.kinematics import GROUND, UP, skeleton_height, world_transforms
from mocapgeo.body.model import Motion
from mocapgeo.body.rotations import RotationChart
from mocapgeo.errors import MocapError


@dataclass(frozen=True)
class WindowOptions:
    """Settings of the loop-window search.

    min_loop_s: shortest loop window accepted by the automatic search (seconds);
    max_cycle_s: longest gait cycle considered when looking for the period (seconds);
    min_overlap_s: the difference function needs at least this much overlap at the longest
    lag (seconds);
    velocity_span_s: angle velocities are central differences over +- this span (seconds),
    not one noisy frame;
    velocity_weight: weight of the velocity group against the pose group in the seam cost;
    angle_weight: weight of the joint angles themselves (the gaps the closure must absorb),
    root excluded;
    periodic_dip: a period is clear when its dip is below this fraction of the highest
    difference before it;
    first_dip_factor: the first dip counts as the period if within this factor of the
    deepest dip;
    lag_tolerance: windows of K cycles may be this fraction of a period longer or shorter
    than K periods;
    steady_weight: weight of the steadiness of the seam frames (matched one period away) in
    the window score;
    score_slack: windows whose score is within this fraction of the best compete on the calm
    of the seam;
    accel_weight: weight of the angular acceleration against the speed when choosing the
    seam;
    world_accel_weight: weight of the joints' world acceleration at the seam's two frames
    (the capture's own jolt there stays in the loop) against the speed;
    max_angle_gap: largest joint-angle gap (radians) a near-best window may have before gaps
    decide instead;
    rms_angle_gap: largest RMS over the joint angles of their gaps (radians) for that choice
    (the closure's RMS change is about a third of it);
    max_world_gap: largest distance (skeleton heights) between a joint's place in the seam's
    two frames, root travel and heading removed: the closure moves a joint by about half of
    it, so windows above it are taken only when no window of the take is below it;
    world_gap_slack: a take without such a window takes those within this fraction of its
    smallest world gap;
    max_grid: the full pairwise cost matrix is computed on at most this many frames (then
    refined).
    """

    min_loop_s: float = 0.5
    max_cycle_s: float = 2.5
    min_overlap_s: float = 0.2
    velocity_span_s: float = 1.0 / 30.0
    velocity_weight: float = 1.0
    angle_weight: float = 0.5
    periodic_dip: float = 0.5
    first_dip_factor: float = 1.5
    lag_tolerance: float = 0.2
    steady_weight: float = 1.0
    score_slack: float = 1.0
    accel_weight: float = 0.3
    world_accel_weight: float = 1.0
    max_angle_gap: float = float(np.deg2rad(16.0))
    rms_angle_gap: float = float(np.deg2rad(5.0))
    max_world_gap: float = 0.05
    world_gap_slack: float = 0.25
    max_grid: int = 1200


#: scores and seam speeds are compared to this many decimals (they are of order 1), so that
#: rounding noise (two files writing one pose differently) cannot break a tie between windows
TIE_DECIMALS = 9
#: angular accelerations (radians per frame) are kept to this many decimals before their
#: median scales them: a take moving at constant speed has a median of rounding noise
ACCEL_DECIMALS = 12


@dataclass(frozen=True)
class Window:
    """A loop window: frames ``start``..``end``-1 loop, frame ``end`` would repeat ``start``.

    period: detected gait-cycle period in frames (None for a take without a clear period);
    cycles: whole cycles in the window (None without a period); cost: seam feature distance
    (squared, in units of the features' RMS spread); chosen: 'auto' or 'user'.
    """

    start: int
    end: int
    period: float | None
    cycles: int | None
    cost: float
    chosen: str = "auto"

    @property
    def n_frames(self) -> int:
        return self.end - self.start


def facing(rotations) -> np.ndarray:
    """(F,) unwrapped facing direction (radians about the up axis) of a stack of F rotations.

    The facing direction is the direction of the body axis (x or z of the rotation, whichever stays
    more horizontal) projected on the ground, measured as a rotation about y.
    """
    m = rotations.as_matrix()  # (F, 3, 3), columns are the rotated body axes
    axis = 2 if np.mean(np.abs(m[:, UP, 2])) <= np.mean(np.abs(m[:, UP, 0])) else 0
    f = m[:, :, axis]
    yaw = np.arctan2(f[:, 0], f[:, 2])
    if axis == 0:
        yaw = yaw - np.pi / 2  # body x is 90 degrees to the right of body z
    return np.unwrap(yaw)


def _yaw_rotate(v: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """Rotate vectors v (F, ..., 3) about the vertical (y) by angles yaw (F,) radians."""
    c, s = np.cos(yaw), np.sin(yaw)
    shape = (-1,) + (1,) * (v.ndim - 2)
    c, s = c.reshape(shape), s.reshape(shape)
    a, b = GROUND
    out = np.array(v, dtype=np.float64)
    out[..., a] = c * v[..., a] + s * v[..., b]
    out[..., b] = -s * v[..., a] + c * v[..., b]
    return out


@dataclass(frozen=True, eq=False)
class Features:
    """Per-frame features of a take.

    x: (F, d) root-relative, heading-free world joint positions (skeleton heights), angle
    velocities (rad/s) and joint angles (rad, root excluded), each group divided by its RMS
    spread about its mean, so that squared distances of frames are unit-free;
    speed: (F,) mean over the joints of their root-relative step into each frame, over the
    mean of their median steps (1 = a typical frame; the measure of the seam's world step);
    angles: (F, k) joint angles (radians, unwrapped, root excluded): the gaps the closure
    will absorb;
    accel: (F,) |frame-to-frame change of the joint-angle velocity| (radians per frame, over
    three frames): a seam at a sudden change (a foot strike) would be smoothed away;
    places: (F, P, 3) the joints' and end sites' root-relative, heading-free world positions
    (skeleton heights), whose seam gaps the closure will absorb;
    world_accel: (F,) mean over those points of |W_(k+1) - 2 W_k + W_(k-1)| (skeleton heights
    per frame squared): the capture's own jolt at a frame stays in the loop if the seam is there.
    """

    x: np.ndarray
    speed: np.ndarray
    angles: np.ndarray
    accel: np.ndarray
    places: np.ndarray
    world_accel: np.ndarray


def pose_features(motion: Motion, height: float | None = None, *,
                  options: WindowOptions = WindowOptions()) -> Features:
    """:class:`Features` of every frame of ``motion``; height: its skeleton height, if known."""
    rots, pos = world_transforms(motion)
    joints = motion.skeleton.joints
    ends = [pos[:, i] + rots[i].apply(np.array(j.end_site)) for i, j in enumerate(joints)
            if j.end_site is not None]
    points = np.concatenate([pos, np.stack(ends, axis=1)], axis=1) if ends else pos
    root = pos[:, 0].copy()
    ground = np.stack([root[:, 0], np.zeros(len(root)), root[:, 2]], axis=1)[:, None, :]
    height = height or skeleton_height(motion.skeleton) or 1.0
    placed = _yaw_rotate(points - ground, -facing(rots[0]))  # (F, P, 3), joints first
    places = placed / height
    rel = placed[:, :len(joints)]
    x = places[:, :len(joints)].reshape(len(rel), -1)

    # joints near gimbal lock by their rotation vectors, as loopify curves them
    ang = RotationChart(motion, motion.skeleton.rotation_columns()).encode(motion.angles())
    span = max(1, round(options.velocity_span_s / motion.frame_time))
    vel = np.zeros_like(ang)
    if len(ang) > 1:
        padded = np.concatenate([np.repeat(ang[:1], span, 0), ang, np.repeat(ang[-1:], span, 0)])
        vel = (padded[2 * span:] - padded[:-2 * span]) / (2 * span * motion.frame_time)
    speed = np.zeros(len(x))
    if len(x) > 2:
        moved = np.linalg.norm(np.diff(rel, axis=0), axis=-1)  # (F-1, J) step into frame k+1
        typical = np.mean(np.median(moved, axis=0)) or 1.0
        speed[1:] = np.mean(moved, axis=1) / typical
        speed[0] = speed[1]
    joint = np.isin(motion.skeleton.rotation_columns(), motion.skeleton.columns("joint_rotation"))
    x = np.concatenate([_unit_spread(x), np.sqrt(options.velocity_weight) * _unit_spread(vel),
                        np.sqrt(options.angle_weight) * _unit_spread(ang[:, joint])], axis=1)
    accel = np.zeros(len(x))
    if len(x) > 2:
        jerk = np.linalg.norm(ang[2:, joint] - 2 * ang[1:-1, joint] + ang[:-2, joint], axis=1)
        accel[1:-1] = np.convolve(np.pad(jerk, 1, mode="edge"), np.ones(3) / 3, mode="valid")
        accel[0], accel[-1] = accel[1], accel[-2]
    world_accel = np.zeros(len(x))
    if len(x) > 2:
        second = places[2:] - 2 * places[1:-1] + places[:-2]
        world_accel[1:-1] = np.mean(np.linalg.norm(second, axis=-1), axis=1)
        world_accel[0], world_accel[-1] = world_accel[1], world_accel[-2]
    return Features(x, speed, ang[:, joint], accel, places, world_accel)


def _unit_spread(x: np.ndarray) -> np.ndarray:
    """x (F, d) divided by its RMS distance from the mean frame (unchanged if it is constant)."""
    spread = np.sqrt(np.mean(np.sum((x - x.mean(axis=0)) ** 2, axis=1))) if x.size else 0.0
    return x / spread if spread > 0 else x


def lag_differences(x: np.ndarray, max_lag: int) -> np.ndarray:
    """d(p) = mean_k |x_{k+p} - x_k|^2 for p = 0..max_lag, x (F, d): FFT autocorrelation."""
    f = len(x)
    max_lag = min(max_lag, f - 1)
    size = 1 << int(np.ceil(np.log2(2 * f)))
    spec = np.fft.rfft(x, n=size, axis=0)
    cross = np.fft.irfft(np.sum(spec * np.conj(spec), axis=1), n=size)[:max_lag + 1]
    sq = np.sum(x * x, axis=1)
    csum = np.concatenate([[0.0], np.cumsum(sq)])
    lags = np.arange(max_lag + 1)
    head = csum[f - lags]          # sum_{k < F-p} |x_k|^2
    tail = csum[f] - csum[lags]    # sum_{k >= p} |x_k|^2
    return np.maximum(head + tail - 2.0 * cross, 0.0) / (f - lags)


def cycle_period(x: np.ndarray, fps: float, *, options: WindowOptions = WindowOptions()
                 ) -> float | None:
    """Gait-cycle period in frames (sub-frame, parabolic) of features x (F, d), or None."""
    f = len(x)
    lo = max(2, int(np.floor(options.min_loop_s * fps)))
    hi = min(int(np.ceil(options.max_cycle_s * fps)),
             f - max(2, int(np.ceil(options.min_overlap_s * fps))))
    if hi <= lo + 2:
        return None
    d = lag_differences(x, hi + 1)
    inner = d[lo:hi + 1]
    is_min = np.zeros(len(inner), dtype=bool)
    is_min[1:-1] = (inner[1:-1] <= inner[:-2]) & (inner[1:-1] <= inner[2:])
    peak_before = np.maximum.accumulate(d[1:hi + 1])[lo - 1:]
    is_min &= inner <= options.periodic_dip * peak_before
    if not np.any(is_min):
        return None
    deepest = inner[is_min].min()
    k = int(np.nonzero(is_min & (inner <= options.first_dip_factor * deepest))[0][0]) + lo
    a, b, c = d[k - 1], d[k], d[k + 1]
    denom = a - 2 * b + c
    return float(k + (0.5 * (a - c) / denom if denom > 0 else 0.0))


def _pair_costs(x: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """Squared feature distances between the frames ``idx`` (G,): (G, G)."""
    g = x[idx]
    sq = np.sum(g * g, axis=1)
    return np.maximum(sq[:, None] + sq[None, :] - 2.0 * g @ g.T, 0.0)


def _steadiness(x: np.ndarray, period: float) -> np.ndarray:
    """(F,) squared distance of each frame to the frame one period before or after (the less)."""
    p = round(period)
    f = len(x)
    out = np.full(f, np.inf)
    if p < f:
        d = np.sum((x[p:] - x[:-p]) ** 2, axis=1)
        out[:-p] = d
        out[p:] = np.minimum(out[p:], d)
    return out


def _allowed(lags: np.ndarray, period: float | None, cycles: int | None, min_lag: int,
             lag_tolerance: float) -> np.ndarray:
    """Boolean mask of the lags (any shape) a window may have."""
    ok = lags >= min_lag
    if period is None:
        return ok
    k = np.maximum(np.rint(lags / period), 1)
    near = np.abs(lags - k * period) <= lag_tolerance * period
    if cycles is not None:
        near &= k == cycles
    return ok & near


def find_window(motion: Motion, *, cycles: int | None = None,
                features: Features | None = None,
                options: WindowOptions = WindowOptions()) -> Window:
    """The best loop window of ``motion`` (see the module docstring).

    cycles: ask for windows of exactly this many gait cycles (needs a detectable period).
    features: precomputed :func:`pose_features` (with the same options), to save the
    forward kinematics.
    Raises MocapError if the take is too short for any window.
    """
    fps = motion.fps
    o = options
    feats = pose_features(motion, options=o) if features is None else features
    x = feats.x
    f = len(x)
    min_lag = max(2, int(np.ceil(o.min_loop_s * fps)))
    if f - 1 < min_lag:
        raise MocapError(f"too short to loop: {f} frames, a loop needs at least "
                         f"{min_lag + 1} ({o.min_loop_s:g} s)", motion.source or None)
    period = cycle_period(x, fps, options=o)
    if cycles is not None and period is None:
        raise MocapError("no gait cycle found (the take is not periodic); give the window's "
                         "start and end instead of a cycle count", motion.source or None)
    if cycles is not None and cycles * period * (1 - o.lag_tolerance) > f - 1:
        raise MocapError(f"too short for {cycles} cycles of {period / fps:.2f} s "
                         f"({f} frames)", motion.source or None)
    steady = (np.zeros(f) if period is None
              else o.steady_weight * _steadiness(x, period))
    stride = int(np.ceil(f / o.max_grid))
    grid = np.arange(0, f, stride)
    accel = np.round(feats.accel, ACCEL_DECIMALS)
    world_accel = np.round(feats.world_accel, ACCEL_DECIMALS)
    feats = Features(x, feats.speed / (np.median(feats.speed) or 1.0), feats.angles,
                     accel / (np.median(accel) or 1.0), feats.places,
                     world_accel / (np.median(world_accel) or 1.0))
    best = _best_pair(feats, grid, steady, period, cycles, min_lag, o)
    if best is None:
        raise MocapError("no loop window fits (take too short for a whole cycle)",
                         motion.source or None)
    if stride > 1:
        i0, j0 = best
        near = np.unique(np.clip(np.concatenate([np.arange(i0 - stride, i0 + stride + 1),
                                                 np.arange(j0 - stride, j0 + stride + 1)]),
                                 0, f - 1))
        best = _best_pair(feats, near, steady, period, cycles, min_lag, o) or best
    i, j = best
    cost = float(np.sum((x[i] - x[j]) ** 2))
    k = None if period is None else int(max(1, round((j - i) / period)))
    return Window(int(i), int(j), period, k, cost)


def world_gaps(places: np.ndarray, idx: np.ndarray, ok: np.ndarray) -> np.ndarray:
    """(G, G) largest joint distance between frames idx[a] and idx[b] of places (F, P, 3),
    where ok (G, G) holds, else inf: one row of pairs at a time, in bounded memory."""
    g = places[idx]
    out = np.full(ok.shape, np.inf)
    for a in np.nonzero(ok.any(axis=1))[0]:
        cols = np.nonzero(ok[a])[0]
        out[a, cols] = np.sqrt(np.max(np.sum((g[cols] - g[a]) ** 2, axis=-1), axis=-1))
    return out


def _best_pair(feats: Features, idx, steady, period, cycles, min_lag, options: WindowOptions):
    """(i, j) among the frames idx: the calmest seam among the near-best seam scores, or None.

    Only windows whose joints' world gaps are at most ``max_world_gap`` are considered (or, if
    the take has none, those within ``world_gap_slack`` of its smallest world gap).
    score = seam cost + steadiness; windows within ``score_slack`` of the best score compete
    on the body's speed and its angular and world accelerations at the seam, each over its
    median (a cut where the body moves least and most evenly hides it best), among those
    whose joint-angle gaps are at most ``max_angle_gap`` and ``rms_angle_gap`` in RMS (else
    the smallest gaps win): the closure spreads each gap over the window, half of it at worst
    at either end.
    """
    cost = _pair_costs(feats.x, idx)
    lags = idx[None, :] - idx[:, None]
    ok = _allowed(lags, period, cycles, min_lag, options.lag_tolerance)
    if not np.any(ok):
        return None
    world = np.round(world_gaps(feats.places, idx, ok), TIE_DECIMALS)
    limit = max(options.max_world_gap, (1.0 + options.world_gap_slack) * world.min())
    ok &= world <= limit
    score = np.where(ok, cost + 0.5 * (steady[idx][:, None] + steady[idx][None, :]), np.inf)
    if not np.isfinite(score).any():
        score = np.where(ok, cost, np.inf)
    score = np.round(score, TIE_DECIMALS)
    rows, cols = np.nonzero(score <= (1.0 + options.score_slack) * score.min())
    i, j = idx[rows], idx[cols]
    diff = np.abs(feats.angles[j] - feats.angles[i])
    if diff.shape[1] == 0:
        diff = np.zeros((len(i), 1))
    gap = np.maximum(diff.max(axis=1) / options.max_angle_gap,
                     np.sqrt(np.mean(diff ** 2, axis=1)) / options.rms_angle_gap)
    seam_speed = 0.5 * (feats.speed[i] + feats.speed[j]
                        + options.accel_weight * (feats.accel[i] + feats.accel[j])
                        + options.world_accel_weight * (feats.world_accel[i]
                                                        + feats.world_accel[j - 1]))
    ok = gap <= 1.0
    seam_speed, gap = np.round(seam_speed, TIE_DECIMALS), np.round(gap, TIE_DECIMALS)
    pick = int(np.argmin(np.where(ok, seam_speed, np.inf))) if ok.any() else int(np.argmin(gap))
    return int(i[pick]), int(j[pick])
