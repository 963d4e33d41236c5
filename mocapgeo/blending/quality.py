"""How natural a (blended) motion is, in world space: foot skating and jerk, raw and scale-free.

Everything is measured on forward-kinematics positions x_p(t) (length units of the file, time
in seconds).  Jerk is computed after resampling every take to one common rate
(``COMMON_RATE``, cubic spline), so frame rates do not bias it.

Foot skating (foot points: joints and end sites within ``FOOT_BAND`` x skeleton height of the
lowest rest-pose point; no names needed):

- contact weight w(h) = clip(2 - 2^(h/H), 0, 1) of the height h of a foot point above its
  own floor, the ``FLOOR_QUANTILE`` quantile of its height over the take (1 on the floor, 0
  from H up), H = ``POINT_CONTACT_HEIGHT`` x skeleton height; the blend's foot fit uses the
  same weights.  (The former rule, one floor for all points at the lowest foot point of the
  take with H = ``CONTACT_HEIGHT``, reported as foot_skating_take_floor, leaves the ankles and
  most of the left foot of CMU subject 16, whose toe rests higher, hardly ever in contact.)
- **foot_skating** = mean over frame steps and foot points of w |dx_horizontal| / dt
  (length units per second; scales with the skeleton and with speed);
- **foot_slide** = sum w |dx_horizontal| / sum |dx_horizontal|: the fraction of the feet's
  horizontal travel done while in contact.  Dimensionless, invariant to the skeleton's size
  and to playback speed; 0 for planted feet, 1 for feet that only slide.

Jerk (all joints, or the foot points), with x_p resampled to ``COMMON_RATE``:

- **jerk** = RMS over samples and points of |d^3 x_p / dt^3| by a third finite difference of
  one sample (units/s^3): includes capture noise, which a 1/120 s step amplifies ~1/dt^3;
- **jerk_smooth** = the same of the trajectory low-passed by a Gaussian of sigma
  ``LOWPASS_S`` (half power near 8 Hz, the usual cut-off for human movement): the movement's
  own jerk (units/s^3);
- **jerk_dimless** = T^2 rms|j_p| / mean|v_p - vbar_p| from the same low-passed trajectory
  (RMS and mean pooled over samples and points), T the take's duration (s), vbar_p the point's
  mean velocity (its travel).  T makes it depend on how much movement the take holds: compare
  takes of the same movement (one gait cycle each, say); k repeats score ~k^2 times more.  This is the square root of the
  path-length form of the dimensionless squared jerk (Hogan & Sternad 2009),
  T^5 / L^2 * integral |j|^2 dt with L = integral |v - vbar| dt the path length relative to the
  travel; the log dimensionless jerk is LDLJ = -2 ln(jerk_dimless).  Dimensionless; invariant
  to the skeleton's size, to playback speed (up to the fixed low-pass), to rigid motions and to
  adding a constant travel velocity.  A motion does not score better by moving less: halving
  the amplitude halves both numerator and denominator.  A point going round a circle k times
  in T scores (2 pi k)^2 (the low-pass damps speed and jerk of one frequency alike).
- **motion_speed** = mean|v_p - vbar_p| (units/s), the denominator above: how much the take
  moves besides its travel.  The raw jerks scale with it; a blend that cancels out-of-phase
  movement (the linear blend) moves less and so has less raw jerk.

**jerk_bands** splits the RMS jerk of a loop by frequency (FFT of the points relative to the
root's horizontal position, taken as periodic): it tells movement-band jerk from added high
frequencies.
"""

from __future__ import annotations

import itertools
from functools import lru_cache

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.ndimage import gaussian_filter1d

from mocapgeo.body.kinematics import GROUND, UP, skeleton_height, world_positions
from mocapgeo.body.model import Motion, Skeleton

#: rest-pose points this close to the lowest one (fraction of skeleton height) are feet
FOOT_BAND = 0.06
#: contact weight reaches 0 at this height above each point's own floor (fraction of
#: skeleton height): ~2.5 cm on a 1.7 m body, where a CMU walk's foot points are planted
#: 50-60 % of the time and a run's 20-45 %
POINT_CONTACT_HEIGHT = 0.015
#: the same above one floor for all foot points (the former rule, kept for comparison)
CONTACT_HEIGHT = 0.03
#: per-point floor: this quantile of the point's height over the take (robust to a glitch)
FLOOR_QUANTILE = 0.05
#: common sampling rate (Hz) of every jerk measure (the CMU capture rate)
COMMON_RATE = 120.0
#: Gaussian low-pass (sigma, seconds) before the smooth and dimensionless jerk
LOWPASS_S = 1.0 / 60.0
#: samples trimmed at each end after the low-pass, in sigmas (edge effects of the filter)
TRIM_SIGMAS = 4.0


@lru_cache(maxsize=64)
def body_height(skeleton: Skeleton) -> float:
    """:func:`skeleton_height`, once per (immutable) skeleton."""
    return skeleton_height(skeleton)


@lru_cache(maxsize=64)
def _foot_points(skeleton: Skeleton) -> tuple[int, ...]:
    rest = Motion(skeleton, np.zeros((1, skeleton.n_channels)), 1.0)
    y = world_positions(rest)[0, :, UP]
    band = FOOT_BAND * body_height(skeleton)
    return tuple(int(i) for i in np.nonzero(y <= y.min() + band)[0])


def foot_points(skeleton: Skeleton) -> np.ndarray:
    """Indices into :func:`world_positions` points of the foot points (rest pose, lowest)."""
    return np.array(_foot_points(skeleton), dtype=np.intp)


# -- foot skating --------------------------------------------------------------------------------

def foot_steps(motion: Motion, positions: np.ndarray | None = None,
               contact_height: float | None = None, floor: str = "point"
               ) -> tuple[np.ndarray, np.ndarray]:
    """Per frame step and foot point: (contact weights (F-1, k), horizontal steps (F-1, k, 2)).

    positions: world positions (F, P, 3) if already computed; contact_height: H as a fraction
    of the skeleton's height (default ``CONTACT_HEIGHT`` for 'take', ``POINT_CONTACT_HEIGHT``
    for 'point'); floor: 'point' = each point above its own ``FLOOR_QUANTILE`` height (a heel
    or a toe that never gets as low as the other foot's toe tip still lands; what the blend's
    foot fit uses), 'take' = all above the lowest foot point of the take (the former rule).
    """
    pos = world_positions(motion) if positions is None else positions
    feet = pos[:, foot_points(motion.skeleton)]
    if floor == "take":
        ground = feet[..., UP].min()
    elif floor == "point":
        ground = np.quantile(feet[..., UP], FLOOR_QUANTILE, axis=0)
    else:
        raise ValueError(f"floor must be 'take' or 'point', got {floor!r}")
    if contact_height is None:
        contact_height = CONTACT_HEIGHT if floor == "take" else POINT_CONTACT_HEIGHT
    height = feet[..., UP] - ground
    scale = contact_height * body_height(motion.skeleton)
    mid_h = 0.5 * (height[1:] + height[:-1])
    weight = np.clip(2.0 - np.exp2(mid_h / scale), 0.0, 1.0)
    return weight, np.diff(feet[..., list(GROUND)], axis=0)


def foot_skating(motion: Motion, positions: np.ndarray | None = None,
                 contact_height: float | None = None, floor: str = "point") -> float:
    """Mean contact-weighted horizontal foot speed (length units per second); 0 for < 2 frames.

    positions: world positions (F, P, 3) if already computed; contact_height, floor: as
    :func:`foot_steps`.
    """
    if motion.n_frames < 2:
        return 0.0
    weight, step = foot_steps(motion, positions, contact_height, floor)
    speed = np.linalg.norm(step, axis=-1) / motion.frame_time
    return float(np.mean(weight * speed))


def foot_slide(motion: Motion, positions: np.ndarray | None = None,
               contact_height: float | None = None, floor: str = "point") -> float:
    """Fraction (0..1) of the feet's horizontal travel made in contact; 0 if they never move."""
    if motion.n_frames < 2:
        return 0.0
    weight, step = foot_steps(motion, positions, contact_height, floor)
    dist = np.linalg.norm(step, axis=-1)
    total = dist.sum()
    return float((weight * dist).sum() / total) if total > 0 else 0.0


# -- jerk ----------------------------------------------------------------------------------------

def common_grid(positions: np.ndarray, frame_time: float) -> np.ndarray:
    """(F, P, 3) positions at ``frame_time`` s -> (G, P, 3) at ``COMMON_RATE`` (cubic spline).

    Unchanged (no copy) when the take is already at the common rate.
    """
    step = 1.0 / COMMON_RATE
    if abs(frame_time - step) <= 1e-9 * step or len(positions) < 2:
        return positions

    t = np.arange(len(positions)) * frame_time
    n = int(np.floor(t[-1] / step + 1e-9)) + 1
    return CubicSpline(t, positions, axis=0)(np.arange(n) * step)


def _raw_jerk(grid: np.ndarray) -> float:
    """RMS of the one-sample third difference of (G, P, 3) samples at ``COMMON_RATE``."""
    if len(grid) < 4:
        return 0.0
    d3 = np.diff(grid, n=3, axis=0) * COMMON_RATE ** 3
    return float(np.sqrt(np.mean(np.sum(d3 ** 2, axis=-1))))


def _smooth_derivatives(grid: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """(velocity (G', P, 3), jerk (G'', P, 3)) of the low-passed samples, ends trimmed.

    Low-pass first (Gaussian, ``LOWPASS_S``), then central first and third differences: these
    annihilate straight-line travel exactly (a sampled Gaussian-derivative kernel of a
    2-sample sigma does not).  None if the take is too short.
    """
    sigma = LOWPASS_S * COMMON_RATE
    trim = int(np.ceil(TRIM_SIGMAS * sigma))
    if len(grid) <= 2 * trim + 4:
        return None
    smooth = gaussian_filter1d(grid, sigma, axis=0, mode="nearest")[trim:-trim]
    vel = 0.5 * (smooth[2:] - smooth[:-2]) * COMMON_RATE
    jrk = np.diff(smooth, n=3, axis=0) * COMMON_RATE ** 3
    return vel, jrk


def jerk_measures(positions: np.ndarray, frame_time: float) -> dict:
    """{'jerk', 'jerk_smooth' (units/s^3), 'jerk_dimless' (1), 'motion_speed' (units/s)} of
    (F, P, 3) world positions.

    See the module docstring for the formulas; all 0 when the take is too short.
    """
    grid = common_grid(np.asarray(positions, dtype=np.float64), frame_time)
    out = {"jerk": _raw_jerk(grid), "jerk_smooth": 0.0, "jerk_dimless": 0.0,
           "motion_speed": 0.0}
    deriv = _smooth_derivatives(grid)
    if deriv is None:
        return out
    vel, jrk = deriv
    rms_j = float(np.sqrt(np.mean(np.sum(jrk ** 2, axis=-1))))
    moving = float(np.mean(np.linalg.norm(vel - vel.mean(axis=0), axis=-1)))
    duration = (len(positions) - 1) * frame_time
    out["jerk_smooth"] = rms_j
    out["jerk_dimless"] = duration ** 2 * rms_j / moving if moving > 0 else 0.0
    out["motion_speed"] = moving
    return out


def jerk_bands(positions: np.ndarray, frame_time: float, edges) -> np.ndarray:
    """RMS jerk (units/s^3) of (F, P, 3) world positions of a loop in frequency bands.

    edges: (B+1,) increasing band edges in Hz; returns (B,).  The positions are taken
    relative to the first point's horizontal position (the root: no travel) and as one period
    of a periodic signal; by Parseval the squares of all bands (edges 0 .. Nyquist) add up to
    the mean squared spectral jerk.
    """
    p = np.asarray(positions, dtype=np.float64)
    ground = np.zeros(3)
    ground[list(GROUND)] = 1.0
    rel = p - p[:, :1] * ground
    n = len(rel)
    spec = np.fft.rfft(rel - rel.mean(axis=0), axis=0)
    freq = np.fft.rfftfreq(n, frame_time)
    # one-sided spectrum: interior bins count twice (Parseval)
    weight = np.full(len(freq), 2.0)
    weight[0] = 1.0
    if n % 2 == 0:
        weight[-1] = 1.0
    power = weight * np.sum(np.abs(spec) ** 2, axis=(1, 2)) * (2 * np.pi * freq) ** 6 / n ** 2
    power /= p.shape[1]
    e = np.asarray(edges, dtype=np.float64)
    return np.array([np.sqrt(power[(freq >= lo) & (freq < hi)].sum())
                     for lo, hi in itertools.pairwise(e)])


def jerk(motion: Motion, positions: np.ndarray | None = None) -> float:
    """Raw RMS jerk of all joint world positions (units/s^3) at ``COMMON_RATE``."""
    pos = world_positions(motion, end_sites=False) if positions is None else positions
    return jerk_measures(pos, motion.frame_time)["jerk"]


def dimensionless_jerk(motion: Motion, positions: np.ndarray | None = None) -> float:
    """``jerk_dimless`` of all joint world positions (see the module docstring)."""
    pos = world_positions(motion, end_sites=False) if positions is None else positions
    return jerk_measures(pos, motion.frame_time)["jerk_dimless"]


def quality(motion: Motion) -> dict:
    """All measures, one FK pass: foot_skating, foot_slide, foot_skating_take_floor (one floor
    for all foot points, the former rule), jerk, jerk_smooth, jerk_dimless, motion_speed and
    the same with prefix foot_ (the jerk measures of the foot points)."""
    pos = world_positions(motion)
    out = {"foot_skating": foot_skating(motion, pos), "foot_slide": foot_slide(motion, pos),
           "foot_skating_take_floor": foot_skating(motion, pos, floor="take")}
    out.update(jerk_measures(pos[:, :len(motion.skeleton.joints)], motion.frame_time))
    feet = jerk_measures(pos[:, foot_points(motion.skeleton)], motion.frame_time)
    out.update({f"foot_{k}": v for k, v in feet.items()})
    return out
