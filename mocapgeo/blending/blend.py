"""Blending two motions along a geodesic of animation curves (paper Sec. 4.2,
docs/geometry.md §7).

Pipeline (:func:`blend`):

1. **Clips.**  Each input becomes a :class:`Clip`: the frames used (the whole take for
   ``open``; for ``closed`` and ``shape`` a C1 loop of whole gait cycles made by loopify, the
   cycle counts of A and B matched by :func:`matched_cycles`), its animation curve and its
   root track (:mod:`mocapgeo.blending.rootblend`).
   Curve = joint rotations (radians, unwrapped) + the root's tilt (its rotation without
   heading) + root height / (skeleton height x ``height_per_radian``): root height is blended
   like an angle (settings: :class:`BlendOptions`).  B's angle columns are moved by whole
   turns to lie within half a turn of A's.
2. **Curves.**  Time is rescaled to [0, 1] (docs/geometry.md §2): both curves are resampled
   to the same M segments (default: A's own, so s = 0 gives A back exactly) and split into their movement
   (Gaussian low-pass, ``detail_smoothing_s``) and the detail above it (capture noise); the
   movement is SRV-mapped and normalized (:func:`split_detail` says why).
3. **Geodesic.**  ``open``: slerp on C^o.  ``closed``: both SRVs projected onto C^c, then the
   path-straightening geodesic.  ``shape``: B aligned to A over start point and warp
   (``reparam.align`` on the raw curves, the warp smoothed: ``warp_smoothing``), then
   the closed geodesic.  The details are mixed linearly, (1 - s) d_A + s d_B (B's at its
   aligned times), and so is the band above the split of the geodesic's movement itself
   (:func:`blend_curve`).  Method ``linear``
   (the baseline): the curves themselves are mixed, (1 - s) c_A + s c_B, at equal normalized
   time.
4. **Back to a motion.**  The blend point is inverted with the interpolated length and start
   point (B's start taken at its aligned start point), plus the mixed detail, resampled to
   the blend's duration
   (A's and B's interpolated) at the output frame time; the root path is rebuilt from the
   blended local path and heading (B's read at its aligned times) and fitted to the feet
   (:func:`rootblend.fit_to_feet`); position channels of other joints are mixed linearly at
   the aligned times.

A closed or shape blend is a loop: its frames are one cycle and frame F would repeat frame 0.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.ndimage import gaussian_filter1d

from mocapgeo.blending import rootblend
from mocapgeo.blending.quality import body_height
from mocapgeo.body.kinematics import GROUND
from mocapgeo.body.model import Motion, Skeleton
from mocapgeo.body.retarget import retarget
from mocapgeo.body.roles import JointMap
from mocapgeo.body.rotations import continuous_euler
from mocapgeo.errors import MocapError
from mocapgeo.loop import loopify as loop
from mocapgeo.loop.window import find_window
from mocapgeo.manifold import closed as closed_curves
from mocapgeo.manifold import curves, geodesic, reparam, sphere

SPACES = ("open", "closed", "shape")
#: how the two curves are joined: along the geometry of ``space``, mixed linearly at equal
#: normalized time (the baseline), or mixed linearly at the shape-space aligned times with
#: the geodesic blend's clock (a registration-curve blend, for comparison; 'linear' outside
#: shape space)
METHODS = ("geodesic", "linear", "linear-aligned")
#: resampling of curves between grids ('cubic' spline; periodic for loops)
RESAMPLE_KIND = "cubic"
#: gait cycles per loop clip for closed and shape blends, unless matched
CYCLES = 1
#: a narrower low-pass (samples) is the identity (and too narrow for scipy's kernel)
MIN_DETAIL_SIGMA = 1e-3
#: fewest frames of a clip
MIN_FRAMES = 4


@dataclass(frozen=True)
class BlendOptions:
    """Settings of a blend (and of a mean, :mod:`mocapgeo.blending.mean`).

    warp_smoothing: standard deviation (periods) of the periodic Gaussian that smooths the
    shape-space alignment warp of B to A (of each input to the mean in a mean;
    :func:`smooth_warp`; 0: the raw DP warp).  The warp also sets the clock: A plays at speed
    1 / c' and B at phi' / c', so every wiggle of phi' is jerk in both (measured:
    docs/results/blend.md);
    detail_smoothing_s: standard deviation (seconds) of the Gaussian low-pass that splits
    each curve into the movement the geometry sees and its detail (capture noise), which is
    mixed linearly (0: no split; 1/60 s has half power at 8 Hz, the usual cut-off for human
    movement);
    height_per_radian: the root height enters the curve as height / (skeleton height x this)
    radians;
    path_segments: segments K of the closed geodesic's path when the asked s values need no
    finer grid; max_path_segments: the finest path grid tried so that every asked s falls on
    a path point;
    cycle_pairs: (cycles of A, cycles of B) tried when matching cycle counts;
    match_samples: curve samples of the shape-space distance that decides the cycle counts;
    fit_ramp: the foot fit fades out over this much of s next to s = 0 and s = 1;
    align: the elastic alignment's search (:class:`mocapgeo.manifold.reparam.AlignOptions`),
    for the warp of B to A and the distances that match cycle counts.
    """

    warp_smoothing: float = 0.08
    detail_smoothing_s: float = 1.0 / 60.0
    height_per_radian: float = 1.0
    path_segments: int = 16
    max_path_segments: int = 64
    cycle_pairs: tuple[tuple[int, int], ...] = ((1, 1), (1, 2), (2, 1))
    match_samples: int = 100
    fit_ramp: float = 0.1
    align: reparam.AlignOptions = field(default_factory=reparam.AlignOptions)


@dataclass(frozen=True, eq=False)
class Clip:
    """One input, ready to blend.

    motion: the source take; start, stop: frames [start, stop) used; closed: a loop window;
    curve: (F, n) curve points (radians; see module docstring); root: the root track
    (F + 1 samples when closed) or None when the root has no 3 + 3 channels to split;
    extra: (F, k) values of the ``extra_columns``, mixed linearly (file units);
    height_scale: length units of root height per curve radian (its last column, when
    rooted).
    """

    motion: Motion
    start: int
    stop: int
    closed: bool
    curve: np.ndarray
    root: rootblend.RootTrack | None
    extra: np.ndarray
    height_scale: float = 1.0

    @property
    def n_frames(self) -> int:
        return self.stop - self.start

    @property
    def duration(self) -> float:
        """Seconds the clip spans: F frame steps for a loop, F - 1 for an open clip."""
        steps = self.n_frames if self.closed else self.n_frames - 1
        return steps * self.motion.frame_time


@dataclass(frozen=True, eq=False)
class Layout:
    """Which frame columns go where: ``angle_columns`` (rotations in the curve, radians),
    ``extra_columns`` (mixed linearly), ``rooted`` (root split into heading/tilt/path)."""

    angle_columns: np.ndarray
    extra_columns: np.ndarray
    rooted: bool


# -- clips -----------------------------------------------------------------------------------

def layout(skeleton: Skeleton, rooted: bool) -> Layout:
    """Column roles for a skeleton; ``rooted``: the root has 3 rotation + 3 position channels."""
    if rooted:
        angles = skeleton.columns("joint_rotation")
        extra = skeleton.columns("joint_translation")
    else:
        angles = skeleton.rotation_columns()
        extra = skeleton.columns("root_translation", "joint_translation")
    return Layout(angles, extra, rooted)


def make_clip(motion: Motion, start: int = 0, stop: int | None = None, *, closed: bool = False,
              options: BlendOptions = BlendOptions()) -> Clip:
    """The :class:`Clip` of frames [start, stop) of ``motion`` (a loop window if ``closed``),
    made from its :func:`continuous_euler` channels (a function of the rotations only)."""
    motion = continuous_euler(motion)
    stop = motion.n_frames if stop is None else int(stop)
    start = int(start)
    if not (0 <= start < stop <= motion.n_frames) or stop - start < MIN_FRAMES:
        raise MocapError(f"frames {start}..{stop} are not a usable part of a take of "
                         f"{motion.n_frames} frames", motion.source or None)
    rooted = rootblend.has_root_motion(motion)
    lay = layout(motion.skeleton, rooted)
    frames = np.arange(start, stop)
    angles = motion.angles(lay.angle_columns)[frames] if len(lay.angle_columns) else \
        np.zeros((len(frames), 0))
    parts = [angles]
    track = None
    scale = body_height(motion.skeleton) * options.height_per_radian if rooted else 1.0
    if rooted:
        if closed and stop < motion.n_frames:
            track = rootblend.root_track(motion, np.arange(start, stop + 1), closed=True)
        else:
            track = rootblend.root_track(motion, frames, closed=False)
            if closed:
                track = _extend_cycle(track)
        parts += [track.tilt[:len(frames)], track.height[:len(frames), None] / scale]
    curve = np.hstack(parts)
    extra = motion.frames[np.ix_(frames, lay.extra_columns)]
    return Clip(motion, start, stop, closed, curve, track, extra, scale)


@dataclass(frozen=True, eq=False)
class Cycle:
    """A take cut to whole gait cycles and made a C1 loop: ``loop`` (its ``n_frames`` and,
    when the root travels, the next cycle's first pose, turned and moved by the per-cycle
    drift), the ``window`` of the take it came from, loopify's ``report``, the gait
    ``cycles`` asked for (None for a window given by hand), the per-cycle ``turn`` (radians)
    and world ``displacement`` ((2,) x, z) of the root, and ``repeats``: how many times the window's
    cycle is played (more than 1 for a take too short to hold the cycles asked for)."""

    loop: Motion
    window: object
    report: dict
    cycles: int | None = None
    turn: float = 0.0
    displacement: np.ndarray = field(default_factory=lambda: np.zeros(2))
    repeats: int = 1

    @property
    def n_frames(self) -> int:
        """Frames of one period of the loop."""
        return self.window.n_frames * self.repeats


def find_cycle(motion: Motion, start: int | None = None, end: int | None = None, *,
               cycles: int | None = CYCLES) -> Cycle | None:
    """The take as a loop of ``cycles`` gait cycles (loop helper's window search and loopify).

    Returns None when no gait cycle is found (the take is not cyclic) and no window is given.
    When the take is too short for ``cycles`` (> 1) cycles but holds one, that cycle is
    repeated (:func:`repeat_cycle`).
    """
    try:
        res = loop.loopify(motion, start=start, end=end,
                           cycles=None if (start is not None and end is not None) else cycles)
    except MocapError:
        if start is not None and end is not None:
            raise
        if cycles is not None and cycles > 1:
            one = find_cycle(motion, start, end, cycles=1)
            return None if one is None else repeat_cycle(one, cycles)
        return None
    frames = res.motion.frames
    turn, disp = 0.0, np.zeros(2)
    if rootblend.has_root_motion(res.motion):
        turn = float(res.split.turn)
        disp = np.asarray(res.displacement, dtype=np.float64)
        nxt = rootblend.next_cycle(res.motion.with_frames(frames[:1]), turn, disp)
        frames = np.vstack([frames, nxt])
    loop_motion = res.motion.with_frames(frames, source=motion.source)
    return Cycle(loop_motion, res.window, res.report,
                 cycles if (start is None or end is None) else None, turn, disp)


def repeat_cycle(cyc: Cycle, k: int) -> Cycle:
    """``cyc``'s loop played k times in a row: cycle j turned and moved by j per-cycle drifts
    (about the loop's first root position), then the pose after the last one."""
    m = cyc.n_frames
    period = cyc.loop.frames[:m]
    if not rootblend.has_root_motion(cyc.loop):
        frames = np.tile(period, (k, 1))
    else:
        _, pos_cols = rootblend.root_columns(cyc.loop)
        origin = period[0, pos_cols]
        parts = [period]
        for _ in range(k):
            parts.append(rootblend.next_cycle(cyc.loop.with_frames(parts[-1]), cyc.turn,
                                              cyc.displacement, origin))
        frames = np.vstack(parts[:k] + [parts[k][:1]])
    return Cycle(cyc.loop.with_frames(frames), cyc.window, cyc.report,
                 None if cyc.cycles is None else cyc.cycles * k, cyc.turn * k,
                 _drift(cyc.turn, cyc.displacement, k), cyc.repeats * k)


def _drift(turn: float, displacement: np.ndarray, k: int) -> np.ndarray:
    """(2,) world root travel (x, z) of k cycles: the first moves ``displacement``, each
    next one the same turned by ``turn`` radians more."""
    total = np.zeros(2)
    for j in range(k):
        total = total + rootblend.yaw2(j * turn) @ displacement
    return total


def is_cyclic(motion: Motion) -> bool:
    """True if the window search finds a gait period in the take (the default-space rule)."""
    try:
        return find_window(motion).period is not None
    except MocapError:
        return False


def auto_space(motions) -> str:
    """The space of ``space='auto'``: 'shape' if every motion is cyclic (:func:`is_cyclic`),
    else 'open'."""
    return "shape" if all(is_cyclic(m) for m in motions) else "open"


def _extend_cycle(track: rootblend.RootTrack) -> rootblend.RootTrack:
    """A loop window at the end of a take: add the sample after its last frame (the root
    keeps its last step; height and tilt wrap to the first sample)."""
    def ext(a, wrap):
        nxt = a[:1] if wrap else 2 * a[-1:] - a[-2:-1]
        return np.concatenate([a, nxt])
    return rootblend.RootTrack(psi=ext(track.psi, False), path=ext(track.path, False),
                               start=track.start, height=ext(track.height, True),
                               tilt=ext(track.tilt, True), closed=True,
                               frame=ext(track.frame, False))


def conform(a: Motion, b: Motion, joint_map: JointMap | None = None) -> Motion:
    """``b`` on ``a``'s skeleton layout: itself if it has it, else retargeted by body roles
    (:func:`mocapgeo.body.retarget.retarget`; MocapError naming the roles either lacks);
    joint_map names joints of either rig that the role finder does not know."""
    if a.skeleton.same_layout(b.skeleton):
        return b
    return retarget(b, a.skeleton, joint_map, joint_map)


# -- geometry --------------------------------------------------------------------------------

def path_segments(s_values, options: BlendOptions = BlendOptions()) -> int:
    """Path segments K of the closed geodesic: s * K whole for every s if K <= the options'
    ``max_path_segments`` allows, else ``path_segments``."""
    k = options.path_segments
    while k <= options.max_path_segments:
        if all(abs(s * k - round(s * k)) < 1e-9 for s in s_values):
            return k
        k += options.path_segments // 2
    return options.path_segments


def point_on_path(path: np.ndarray, s: float, closed: bool) -> np.ndarray:
    """Geodesic point at s from path points alpha(j/K): exact on the grid, else the slerp of
    the neighbours (projected onto C^c when closed); outside [0, 1] it extrapolates the end
    segment."""
    k = len(path) - 1
    x = s * k
    j = round(x)
    if abs(x - j) < 1e-9 and 0 <= j <= k:
        return path[j].copy()
    j = min(max(math.floor(x), 0), k - 1)
    q = sphere.slerp(path[j], path[j + 1], x - j)
    return closed_curves.project(q) if closed else q


def match_turns(c: np.ndarray, ref: np.ndarray, n_angles: int) -> np.ndarray:
    """c with its first ``n_angles`` columns moved by whole turns toward ref's means."""
    out = np.array(c)
    turns = np.round((ref[:, :n_angles].mean(0) - c[:, :n_angles].mean(0)) / (2 * np.pi))
    out[:, :n_angles] += 2 * np.pi * turns
    return out


def resample_clip(clip: Clip, m: int) -> np.ndarray:
    """The clip's curve on m segments ((m+1, n) open, (m, n) closed); exact if already so."""
    native = clip.n_frames if clip.closed else clip.n_frames - 1
    if native == m:
        return np.array(clip.curve)
    return curves.resample(clip.curve, m, clip.closed, RESAMPLE_KIND)


@dataclass(frozen=True, eq=False)
class Geometry:
    """The two curves on a common grid and the path between them.

    ca, cb: curves (N, n) on m segments (cb as used: turned, and aligned in shape space);
    srv_a, srv_b: SRVCurve of each one's smooth part (unit q, length, start); detail_a,
    detail_b: (N, n) what the smooth parts leave out (B's at its aligned times), so that
    srv_a.curve() + detail_a is A (B likewise); closed: loop blends;
    shift, phi: B's aligned clip time gamma(t) = shift + phi(t) (phi (m+1,)); path: (K+1, m, n)
    geodesic points or None (open slerp / linear); length: geodesic length (radians);
    info: convergence details; durations: (A's, B's) clip seconds, which set the movement
    band of :func:`blend_curve` ((0, 0): no band limit).
    """

    ca: np.ndarray
    cb: np.ndarray
    srv_a: curves.SRVCurve
    srv_b: curves.SRVCurve
    detail_a: np.ndarray
    detail_b: np.ndarray
    closed: bool
    shift: float
    phi: np.ndarray
    path: np.ndarray | None
    length: float
    info: dict
    durations: tuple[float, float] = (0.0, 0.0)

    def blend_time_inverse(self, tau: np.ndarray, s: float) -> np.ndarray:
        """A's clip times u at which the blend at s plays its normalized times tau.

        The blend keeps A's parametrization; its clock runs at (1 - s) t + s phi(t), the mix
        of A's timing and B's (a registration curve), so s = 1 plays B at its own pace.
        """
        if s == 0.0 or self.identity_warp:
            return np.asarray(tau, dtype=np.float64)
        grid = np.linspace(0.0, 1.0, len(self.phi))
        clock = (1.0 - s) * grid + s * self.phi
        return np.interp(tau, clock, grid)

    @property
    def identity_warp(self) -> bool:
        return bool(np.array_equal(self.phi, np.linspace(0.0, 1.0, len(self.phi))))

    def b_time(self, u: np.ndarray) -> np.ndarray:
        """B's clip time at A's clip times u (lifted to R for loops)."""
        grid = np.linspace(0.0, 1.0, len(self.phi))
        return self.shift + np.interp(u, grid, self.phi)


def geometry(a: Clip, b: Clip, space: str, m: int, s_values, *, method: str = "geodesic",
             options: BlendOptions = BlendOptions()) -> Geometry:
    """Curves of clips a and b on m segments, aligned and joined as ``space`` asks.

    method: one of :data:`METHODS`: 'geodesic', 'linear' (plain linear mix, no alignment) or
    'linear-aligned' (linear mix of A and B read at its shape-space aligned times, with the
    same clock as a geodesic blend: a registration-curve blend, for comparison)."""
    _check_choice("space", space, SPACES)
    _check_choice("method", method, METHODS)
    linear = method != "geodesic"
    closed = space != "open"
    ca = resample_clip(a, m)
    n_angles = ca.shape[1] - (1 if a.root is not None else 0)   # all but the height column
    cb = match_turns(resample_clip(b, m), ca, n_angles)
    phi = reparam.identity(m)
    shift = 0.0
    info: dict = {"space": space, "samples": m}
    zero = np.zeros_like(ca)
    if linear and not (method == "linear-aligned" and space == "shape"):
        info["method"] = "linear"
        sa, sb = clip_srv(ca, closed, a), clip_srv(cb, closed, b)
        return Geometry(ca, cb, sa, sb, zero, zero, closed, shift, phi, None, _rms(ca, cb),
                        info)
    smoothing = options.detail_smoothing_s
    smooth_a, detail_a = split_detail(ca, closed, smoothing * m / a.duration)
    smooth_b, detail_b = split_detail(cb, closed, smoothing * m / b.duration)
    sa = clip_srv(smooth_a, closed, a)
    sb = clip_srv(smooth_b, closed, b)
    qa, qb = sa.q, sb.q
    if closed:
        qa, pa = closed_curves.project(qa, info=True)
        qb, pb = closed_curves.project(qb, info=True)
        info["projection_residual"] = max(pa["residual"], pb["residual"])
    if space == "shape":
        # the warp is found on the raw curves: their sharp events (a foot striking the
        # ground) fix the gait phase (docs/results/blend.md, "Alignment on the raw curves")
        phi, shift, d_dp = smooth_alignment(closed_curves.project(clip_srv(ca, True, a).q),
                                            closed_curves.project(clip_srv(cb, True, b).q),
                                            options=options)
        q_al = closed_curves.project(reparam.warp(qb, phi, closed=True, shift=shift))
        info["alignment"] = {"shift": shift, "distance_before": float(sphere.distance(qa, qb)),
                             "distance_dp": d_dp,
                             "distance_after": float(sphere.distance(qa, q_al))}
        qb = q_al
        if linear:
            info["method"] = "linear-aligned"
            cb = curves.evaluate(cb, shift + phi[:-1], True, RESAMPLE_KIND)
            return Geometry(ca, cb, sa, sb, zero, zero, closed, shift, phi, None, _rms(ca, cb),
                            info)
        # B's detail at its aligned times; its smooth curve's start at its aligned start
        detail_b = curves.evaluate(detail_b, shift + phi[:-1], True, RESAMPLE_KIND)
        smooth_b = curves.evaluate(smooth_b, shift + curves.sample_times(m, True), True,
                                   RESAMPLE_KIND)
        cb = curves.evaluate(cb, shift + curves.sample_times(m, True), True, RESAMPLE_KIND)
    sb = curves.SRVCurve(qb, sb.length, smooth_b[0], closed)
    sa = sa.with_q(qa)
    if not closed:
        info["method"] = "slerp"
        return Geometry(ca, cb, sa, sb, detail_a, detail_b, closed, shift, phi, None,
                        float(sphere.distance(qa, qb)), info, (a.duration, b.duration))
    k = path_segments(s_values, options)
    geo = geodesic.path_straighten(qa, qb, closed=True, k=k)
    info["method"] = "path-straightening"
    info["path"] = {"segments": k, "iterations": geo.iterations, "converged": geo.converged,
                    "energy_first": float(geo.energies[0]), "energy_last": float(geo.energies[-1]),
                    "gradient": geo.gradient}
    return Geometry(ca, cb, sa, sb, detail_a, detail_b, closed, shift, phi, geo.path,
                    float(geo.length), info, (a.duration, b.duration))


def split_detail(c: np.ndarray, closed: bool, sigma: float) -> tuple[np.ndarray, np.ndarray]:
    """(smooth, detail) of a curve c (N, n): a Gaussian low-pass of ``sigma`` samples
    (periodic for loops) and the rest, smooth + detail = c.

    The SRV map sees capture noise as shape: q = v / sqrt|v| weighs small fast wiggles
    strongly, so on raw takes noise that the two takes do not share makes them look far apart.
    A point of the sphere geodesic at angle theta from its ends keeps what they share at
    1/cos(theta/2) of the chord, so the blend moves more than its inputs would at its pace,
    and it keeps the unshared noise at full energy where averaging halves it.  The geometry
    works on the smooth part; the detail is mixed linearly, as averaging suits noise
    (docs/results/blend.md, "Movement and detail").
    """
    if sigma < MIN_DETAIL_SIGMA:
        return np.array(c), np.zeros_like(c)

    smooth = gaussian_filter1d(c, sigma, axis=0, mode="wrap" if closed else "nearest")
    return smooth, c - smooth


def _rms(ca: np.ndarray, cb: np.ndarray) -> float:
    """RMS pose distance of two curves on one grid (radians): the linear blend's 'length'."""
    return float(np.sqrt(np.mean(np.sum((ca - cb) ** 2, axis=1))))


def smooth_alignment(qa: np.ndarray, qb: np.ndarray, *,
                     options: BlendOptions = BlendOptions()
                     ) -> tuple[np.ndarray, float, float]:
    """Closed unit SRV qb (M, n) aligned to qa (M, n) as a blend aligns B to A: the start
    shift and warp of ``reparam.align`` (searching as ``options.align`` says), the warp
    smoothed (:func:`smooth_warp`, ``options.warp_smoothing`` periods).
    Returns (phi (M+1,), shift, distance of the unsmoothed alignment (radians)); the shift
    is lifted to (-0.5, 0.5] periods (the nearer lift keeps B's root times small), so that
    qb's time at qa's t is shift + phi(t)."""
    al = reparam.align(qa, qb, closed=True, options=options.align)
    phi, shift = smooth_warp(np.asarray(al.phi), float(al.shift), options.warp_smoothing)
    return phi, shift - 1.0 if shift > 0.5 else shift, float(al.distance)


def smooth_warp(phi: np.ndarray, shift: float, width: float) -> tuple[np.ndarray, float]:
    """A circle warp t -> shift + phi(t) low-passed: (phi (K+1,), shift).

    The DP warp is piecewise linear with many kinks; each kink is a jump in playback speed,
    which shows as jerk.  phi(t) - t is periodic: it is convolved with a periodic Gaussian of
    standard deviation ``width`` periods (a monotone map stays monotone under a positive
    kernel), and its new value at 0 moves into the shift so that phi(0) = 0, phi(1) = 1.
    """
    k = len(phi) - 1
    if width <= 0 or k < 4:
        return phi, shift
    delta = phi[:-1] - np.arange(k) / k
    smooth = gaussian_filter1d(delta, width * k, mode="wrap")
    d0 = smooth[0]
    out = np.append(np.arange(k) / k + smooth - d0, 1.0)
    out[0] = 0.0
    out = np.maximum.accumulate(np.clip(out, 0.0, 1.0))
    return out, (shift + d0) % 1.0


def clip_srv(c: np.ndarray, closed: bool, clip: Clip) -> curves.SRVCurve:
    """SRVCurve of a clip's curve c; a curve that does not move is a MocapError of the clip."""
    try:
        return curves.to_srv(c, closed)
    except ValueError as e:
        raise MocapError(f"cannot blend: {e}", clip.motion.source or None) from None


# -- back to a motion -------------------------------------------------------------------------

def blend_curve(g: Geometry, s: float, *, method: str = "geodesic",
                options: BlendOptions = BlendOptions()) -> np.ndarray:
    """The blended curve at s on the common grid ((m+1, n) open, (m, n) closed).

    Geodesic blends: the linear mix of the two ends (movement + detail), plus the geodesic
    point's departure from the mix of the movements, low-passed like the split
    (``options.detail_smoothing_s`` at the blend's duration).  The SRV map is nonlinear, so the
    geodesic between two band-limited movements is not band-limited: where a walk's and a
    run's knee speeds differ it sharpens the knee's swing (docs/results/blend.md, "Band
    limit").  What the geometry adds above the movement band is of this kind, so the band
    above is mixed linearly, like the detail; s = 0 and 1 stay exact (the departure is 0
    there).
    """
    if method != "geodesic":
        return (1.0 - s) * g.ca + s * g.cb
    if g.path is None:
        q = sphere.slerp(g.srv_a.q, g.srv_b.q, s)
    else:
        q = point_on_path(g.path, s, g.closed)
    length = (1.0 - s) * g.srv_a.length + s * g.srv_b.length
    start = (1.0 - s) * g.srv_a.start + s * g.srv_b.start
    smooth = curves.SRVCurve(q, max(length, 0.0), start, g.closed).curve()
    ends = (1.0 - s) * g.srv_a.curve() + s * g.srv_b.curve()
    duration = (1.0 - s) * g.durations[0] + s * g.durations[1]
    m = len(q)
    sigma = options.detail_smoothing_s * m / duration if duration > 0 else 0.0
    departure, _ = split_detail(smooth - ends, g.closed, sigma)
    return ends + departure + (1.0 - s) * g.detail_a + s * g.detail_b


def output_frames(duration: float, frame_time: float, closed: bool) -> int:
    """Frames of a blend lasting ``duration`` seconds: steps + 1 open, steps for a loop."""
    steps = max(round(duration / frame_time), 1 if not closed else 2)
    return steps if closed else steps + 1


def to_motion(curve_m: np.ndarray, g: Geometry, a: Clip, b: Clip, weights, frame_time: float,
              skeleton: Skeleton, n_frames: int, source: str) -> tuple[Motion, dict]:
    """Motion of a blended curve at the blend's clock (see :meth:`Geometry.blend_time_inverse`).
    Returns (motion, root report)."""
    tau = curves.sample_times(n_frames, g.closed) if n_frames > 1 else np.zeros(1)
    u = g.blend_time_inverse(tau, weights[1])
    return assemble(curve_m, u, [a, b], weights, [lambda x: x, g.b_time], frame_time,
                    skeleton, source)


def assemble(curve_m: np.ndarray, u: np.ndarray, clips: list[Clip], weights,
             clip_times, frame_time: float, skeleton: Skeleton, source: str
             ) -> tuple[Motion, dict]:
    """A motion from a mixed curve and its inputs' root and extra channels.

    curve_m: the curve on the common grid ((m+1, n) open, (m, n) closed); u: (F,) its
    parameter at each output frame; clips: the inputs (same layout, first = reference);
    weights: (N,) summing to 1; clip_times: per input, a function of u giving that input's
    clip time (its alignment).  Returns (motion, root report: per-cycle drift for loops).
    """
    ref = clips[0]
    closed = ref.closed
    n_frames = len(u)
    m = len(curve_m) if closed else len(curve_m) - 1
    grid = curves.sample_times(m if closed else m + 1, closed)
    if n_frames == len(grid) and np.array_equal(u, grid):
        values = np.array(curve_m)
    else:
        values = curves.evaluate(curve_m, u, closed, RESAMPLE_KIND)
    lay = layout(ref.motion.skeleton, ref.root is not None)
    frames = np.zeros((n_frames, skeleton.n_channels))
    n_ang = len(lay.angle_columns)
    ang = values[:, :n_ang]
    frames[:, lay.angle_columns] = np.rad2deg(ang) if skeleton.angle_unit == "deg" else ang
    w = np.asarray(weights, dtype=np.float64)
    if len(lay.extra_columns):
        frames[:, lay.extra_columns] = sum(
            wi * curves.evaluate(c.extra, t(u), closed, "linear")
            for wi, c, t in zip(w, clips, clip_times))
    report: dict = {}
    if lay.rooted:
        tilt = values[:, n_ang:n_ang + 3]
        height = values[:, n_ang + 3] * ref.height_scale
        ue = np.append(u, 1.0) if closed else u   # one period on, for the cycle's drift
        psi, planar = rootblend.blend_root([c.root for c in clips], w,
                                           [t(ue) for t in clip_times])
        rot_cols, pos_cols = rootblend.root_columns(ref.motion)
        mo = Motion(skeleton, frames, frame_time)
        angles, pos = rootblend.root_values(mo, psi[:n_frames], tilt, planar[:n_frames], height)
        frames[:, rot_cols] = angles
        frames[:, pos_cols] = pos
        if closed:
            report = cycle_report(planar[-1] - planar[0], psi[0], psi[-1] - psi[0])
    return Motion(skeleton, frames, frame_time, source=source), report


def cycle_report(d: np.ndarray, psi0: float, turn: float) -> dict:
    """JSON-ready per-cycle root drift of a loop: world travel d (x, z), the same in the
    frame of the start heading psi0 (radians), and the turn (radians)."""
    local = rootblend.yaw2(-psi0) @ d
    return {"cycle_displacement": float(np.hypot(*d)),
            "cycle_displacement_xz": [float(d[0]), float(d[1])],
            "cycle_displacement_local_xz": [float(local[0]), float(local[1])],
            "start_heading_deg": float(np.rad2deg(psi0)),
            "cycle_heading_change_deg": float(np.rad2deg(turn))}


# -- the operation ----------------------------------------------------------------------------

def cut_clips(a: Motion, b: Motion, space: str, *, windows=None, cycles=None,
              joint_map: JointMap | None = None, options: BlendOptions = BlendOptions()
              ) -> tuple[Clip, Clip, dict]:
    """The two clips a blend works on, and a report of how they were cut.

    open: the whole takes, or frames [start, stop) of ``windows`` ((start, stop) or None per
    input).  closed / shape: each take cut to whole gait cycles and made a C1 loop by loopify
    (its window search, or the window given: stop = the frame the loop returns to).
    cycles: (k_a, k_b) cycles per loop, or None to choose among ``options.cycle_pairs`` the
    pair whose loops are nearest in motion space (:func:`matched_cycles`).  A ``b`` of
    another rig is retargeted onto ``a``'s skeleton first (:func:`conform`, ``joint_map``).
    """
    _check_choice("space", space, SPACES)
    b = conform(a, b, joint_map)
    wins = windows or (None, None)
    if space == "open":
        clips = [make_clip(mo, *(win or (0, mo.n_frames)), options=options)
                 for mo, win in zip((a, b), wins)]
        _check_roots(clips, b)
        return clips[0], clips[1], {}
    if cycles is None and not any(wins):
        cyc_a, cyc_b, tried = matched_cycles(a, b, options=options)
    else:
        ka, kb = cycles or (CYCLES, CYCLES)
        cyc_a = find_cycle(a, *(wins[0] or (None, None)), cycles=ka)
        cyc_b = find_cycle(b, *(wins[1] or (None, None)), cycles=kb)
        tried = {}
    clips, cut = [], {}
    for key, mo, cyc in (("a", a, cyc_a), ("b", b, cyc_b)):
        if cyc is None:
            raise MocapError(f"no gait cycle found, so no loop to blend in {space!r} space "
                             "(blend in space 'open', or give the loop window)",
                             mo.source or None)
        clips.append(make_clip(cyc.loop, 0, cyc.n_frames, closed=True, options=options))
        w = cyc.window
        cut[key] = {"window": [int(w.start), int(w.end)], "cycles": cyc.cycles,
                    "repeats": cyc.repeats, "loop_seam": cyc.report.after,
                    "loop_change": cyc.report.change}
    if tried:
        cut["cycle_pairs_tried"] = tried
    _check_roots(clips, b)
    return clips[0], clips[1], cut


def _check_roots(clips: list[Clip], b: Motion) -> None:
    if len({c.root is None for c in clips}) > 1:
        raise MocapError("cannot blend: only one of the roots has 3 rotation and 3 position"
                         " channels", b.source or None)


def matched_cycles(a: Motion, b: Motion, *, cache: dict | None = None,
                   options: BlendOptions = BlendOptions()
                   ) -> tuple[Cycle | None, Cycle | None, dict]:
    """Loops of a and b with matching cycle counts: of the pairs (k_a, k_b) in
    ``options.cycle_pairs`` that both takes hold, the one with the smallest shape-space
    distance between the loops (on a coarse grid of ``options.match_samples``).  cache: a
    dict kept between calls (keys (motion id, cycles)) so that a take shared by several calls
    is looped once.

    A detected period is sometimes two gait cycles (a veering walk) and sometimes one: one
    cycle against two would have to be warped stride onto strides; the distance tells.
    Returns (cycle of a, cycle of b, {"ka:kb": distance}); a cycle is None if not found.
    """
    cache = {} if cache is None else cache

    def cyc(mo, k):
        if (id(mo), k) not in cache:
            cache[id(mo), k] = find_cycle(mo, cycles=k)
        return cache[id(mo), k]

    best, tried = None, {}
    for ka, kb in options.cycle_pairs:
        ca, cb = cyc(a, ka), cyc(b, kb)
        if ca is None or cb is None:
            continue
        clip_a = make_clip(ca.loop, 0, ca.n_frames, closed=True, options=options)
        clip_b = make_clip(cb.loop, 0, cb.n_frames, closed=True, options=options)
        m = min(options.match_samples, clip_a.n_frames)
        qa = closed_curves.project(clip_srv(resample_clip(clip_a, m), True, clip_a).q)
        cbm = resample_clip(clip_b, m)
        n_angles = cbm.shape[1] - (1 if clip_b.root is not None else 0)
        qb = clip_srv(match_turns(cbm, resample_clip(clip_a, m), n_angles), True, clip_b).q
        d = float(reparam.align(qa, closed_curves.project(qb), closed=True,
                                options=options.align).distance)
        tried[f"{ka}:{kb}"] = d
        if best is None or d < best[0]:
            best = (d, ca, cb)
    if best is None:
        return cyc(a, CYCLES), cyc(b, CYCLES), tried
    return best[1], best[2], tried


def blend(a: Motion, b: Motion, s_values, *, space: str = "open", method: str = "geodesic",
          samples: int | None = None, frame_time: float | None = None,
          skeleton: Skeleton | None = None, windows=None, fit_feet: bool | None = None,
          cycles=None, joint_map: JointMap | None = None,
          options: BlendOptions = BlendOptions()) -> BlendResult:
    """Blends of motions a and b at each s of ``s_values`` (s = 0: a, s = 1: b).

    space: 'open', 'closed' or 'shape' (see the module docstring; clips by :func:`cut_clips`);
    method: 'geodesic', or a baseline of :data:`METHODS` on the same clips ('linear': the
    plain linear mix of the curves at equal normalized time); samples: segments M of the
    common grid (default: A's clip's own); frame_time: seconds per output frame (default
    A's); skeleton: the skeleton written (default A's; same layout); windows: (start, stop)
    frames or None per input; fit_feet: correct the root path of blends strictly between
    the inputs so that feet on the ground do not slide (:func:`rootblend.fit_to_feet`);
    default: yes for geodesic blends, no for the baselines (kept plain); cycles: (k_a, k_b)
    gait cycles per loop (default: matched, see :func:`cut_clips`); joint_map: joints of
    either rig named by role, for retargeting a ``b`` of another rig; options: the settings.
    """
    clip_a, clip_b, cut = cut_clips(a, b, space, windows=windows, cycles=cycles,
                                    joint_map=joint_map, options=options)
    res = blend_clips(clip_a, clip_b, s_values, space=space, method=method, samples=samples,
                      frame_time=frame_time, skeleton=skeleton, fit_feet=fit_feet,
                      options=options)
    return BlendResult(res.motions, replace(res.report, cut=cut))


def fit_strength(s: float, options: BlendOptions = BlendOptions()) -> float:
    """How much of the foot fit a blend at s gets: 1 inside, fading linearly to 0 over
    ``options.fit_ramp`` at both ends, so that s = 0 and 1 stay the inputs and s -> 0 is
    continuous."""
    return float(np.clip(min(s, 1.0 - s) / options.fit_ramp, 0.0, 1.0))


def blend_clips(clip_a: Clip, clip_b: Clip, s_values, *, space: str = "open",
                method: str = "geodesic", samples: int | None = None,
                frame_time: float | None = None, skeleton: Skeleton | None = None,
                fit_feet: bool | None = None, options: BlendOptions = BlendOptions()
                ) -> BlendResult:
    """:func:`blend` on clips cut by :func:`cut_clips` (see there)."""
    _check_choice("method", method, METHODS)
    if fit_feet is None:
        fit_feet = method == "geodesic"
    a = clip_a.motion
    out_skel = a.skeleton if skeleton is None else skeleton
    if not a.skeleton.same_layout(out_skel):
        raise MocapError("the skeleton to write has other joints or channels than the motions",
                         getattr(out_skel, "meta", {}).get("path"))
    closed = clip_a.closed
    m = samples or (clip_a.n_frames if closed else clip_a.n_frames - 1)
    if m < MIN_FRAMES:
        raise MocapError(f"too few samples ({m}) for a blend; at least {MIN_FRAMES}")
    s_list = [float(s) for s in s_values]
    g = geometry(clip_a, clip_b, space, m, s_list, method=method, options=options)
    ft = a.frame_time if frame_time is None else float(frame_time)
    motions, blends = [], []
    for s in s_list:
        c = blend_curve(g, s, method=method, options=options)
        duration = (1.0 - s) * clip_a.duration + s * clip_b.duration
        n = output_frames(duration, ft, closed)
        name = f"{_stem(a)}_{_stem(clip_b.motion)}_s{s:.2f}"
        mo, root = to_motion(c, g, clip_a, clip_b, (1.0 - s, s), ft, out_skel, n, name)
        strength = fit_strength(s, options) if fit_feet and clip_a.root is not None else 0.0
        if strength > 0.0:
            fitted = rootblend.fit_to_feet(mo, strength)
            _, pos_cols = rootblend.root_columns(mo)
            shift = (fitted.frames[-1, pos_cols] - mo.frames[-1, pos_cols])[list(GROUND)]
            if root:
                # the fit's travel over the loop's frames, spread over its closing step too
                d = np.asarray(root["cycle_displacement_xz"]) + shift * n / max(n - 1, 1)
                root = cycle_report(d, np.deg2rad(root["start_heading_deg"]),
                                    np.deg2rad(root["cycle_heading_change_deg"]))
            root["root_fit_shift"] = float(np.hypot(*shift))
            mo = fitted
        motions.append(mo)
        blends.append(BlendEntry(s, n, n * ft if closed else (n - 1) * ft, s * g.length, root))
    report = BlendReport(_clip_report(clip_a), _clip_report(clip_b), method, g.info, g.length,
                         ft, blends)
    return BlendResult(motions, report)


@dataclass(frozen=True)
class BlendEntry:
    """One blend of a :class:`BlendReport`: its ``s``, output ``frames`` and ``duration``
    (seconds), ``distance_from_a`` (s x the geometry's length, radians) and ``root``: for a
    loop, the per-cycle drift of :func:`cycle_report` (and ``root_fit_shift``, the foot
    fit's travel over the loop, length units), else empty or the fit shift only."""

    s: float
    frames: int
    duration: float
    distance_from_a: float
    root: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        """JSON-ready dict: the fields, ``root``'s items at the top level."""
        out = {"s": self.s, "frames": self.frames, "duration": self.duration,
               "distance_from_a": self.distance_from_a}
        out.update(self.root)
        return out


@dataclass(frozen=True)
class BlendReport:
    """How a blend was made.

    a, b: the clips used (source, start, stop, frames, closed, duration in seconds); method:
    one of :data:`METHODS`; geometry: the alignment and geodesic details of :func:`geometry`
    (space, samples, method, convergence); length: the geometry's length (radians; the RMS
    pose distance for the linear methods); frame_time: seconds per output frame; blends: one
    :class:`BlendEntry` per s; cut: how :func:`cut_clips` cut the takes into loops (empty for
    open clips and for :func:`blend_clips`).
    """

    a: dict
    b: dict
    method: str
    geometry: dict
    length: float
    frame_time: float
    blends: list[BlendEntry]
    cut: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        """JSON-ready dict; the method as the key ``linear``: false (geodesic), true (linear)
        or "aligned" (linear-aligned)."""
        linear = {"geodesic": False, "linear": True, "linear-aligned": "aligned"}[self.method]
        return {"a": self.a, "b": self.b, "linear": linear, "geometry": self.geometry,
                "length": self.length, "frame_time": self.frame_time,
                "blends": [e.to_dict() for e in self.blends], "cut": self.cut}


@dataclass(frozen=True, eq=False)
class BlendResult:
    """Blended motions (one per s) and how they were made."""

    motions: list[Motion]
    report: BlendReport


def _check_choice(name: str, value: str, choices: tuple[str, ...]) -> None:
    if value not in choices:
        raise ValueError(f"{name} must be one of {choices}, not {value!r}")


def _stem(m: Motion) -> str:
    base = os.path.basename(m.source or "motion")
    return base.rsplit(".", 1)[0] if "." in base else base


def _clip_report(c: Clip) -> dict:
    return {"source": c.motion.source, "start": c.start, "stop": c.stop, "frames": c.n_frames,
            "closed": c.closed, "duration": c.duration}
