"""loopify: a seamless cyclic animation from a captured take (paper Sec. 4.1, plus a C1 seam).

Pipeline for a window of frames i..j (frame j would repeat frame i, M = j - i segments):

1. root motion is split (``rootmotion``): the per-cycle travel and turn are taken out, the
   horizontal track's periodic rest and the (turned-back) root rotation stay;
2. the curve c (M + 1, n): every rotation channel in radians (unwrapped), plus the root height,
   the periodic horizontal track and any other position channel divided by
   ``length_per_radian`` skeleton heights (so 1 rad of a joint weighs like half a body height
   of travel);
3. its SRV q (M, n), normalized; the velocity jump across the seam (q_0 against q_{M-1}, which
   closure alone leaves, the paper's eq. 14) is spread over a raised-cosine ramp of 2L frames
   on the circle (``seam_ramp``), so the seam is C1: velocity no rougher there than inside.
   The rotation channels share one ramp; each length channel (the root's height and track,
   on another scale) has its own, so the root, which carries every joint, is as smooth at
   the seam as its own motion;
4. projection onto the closed curves (Algorithm 1, ``manifold.closed.project``), then the exact
   inverse with the window's own length; the start point is then moved, per channel, to the
   middle of the range of the differences to the original (the constant that halves the
   largest change; the paper keeps c_0, which puts the whole closing correction on the
   last frames);
5. the new angles and root are written back; the drift is put back unless ``in_place``.

Settings: :class:`LoopOptions`.

The result holds M frames: played in a loop, frame 0 follows frame M - 1.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace

import numpy as np

from mocapgeo.body.kinematics import GROUND, point_names, skeleton_height, world_positions
from mocapgeo.body.model import Motion
from mocapgeo.body.rotations import RotationChart, continuous_euler
from mocapgeo.errors import MocapError
from mocapgeo.loop import rootmotion, seam
from mocapgeo.loop.window import Window, WindowOptions, find_window, pose_features
from mocapgeo.manifold import closed as closed_curves
from mocapgeo.manifold.curves import srv, srv_inverse, unit_and_length

#: ways to choose the start point of the inverse
ANCHORS = ("midrange", "start")


@dataclass(frozen=True)
class LoopOptions:
    """Settings of loopify.

    length_per_radian: length channels join the curve at this many skeleton heights per
    radian; ramp_slope: a seam ramp may add at most this fraction of its channels' median
    frame-to-frame SRV change; min_ramp: shortest half-width of a seam ramp (frames);
    max_ramp_fraction: longest half-width of a seam ramp, as a fraction of the window;
    window: the loop-window search (:class:`~mocapgeo.loop.window.WindowOptions`).
    """

    length_per_radian: float = 0.5
    ramp_slope: float = 0.5
    min_ramp: int = 2
    max_ramp_fraction: float = 0.25
    window: WindowOptions = field(default_factory=WindowOptions)


@dataclass(frozen=True)
class LoopReport:
    """How a loop was made and how its seam compares with the window's (:func:`build_report`).

    source, frames, fps: the input take; the other fields are JSON-ready dicts: window (start,
    end, frames, seconds, chosen, cycles, period_s, seam_cost); method (projection_iterations,
    closure_residual, seam_ramp_frames, in_place); before, after (seam summary: pose gap,
    velocity gap, jerks, world gap and step ratio); change (RMS and largest angle changes);
    root (per-cycle displacement, distance, speed, turn); channels (per rotation channel);
    joints (per world point).  Angles in degrees, velocity gaps in degrees per second, world
    distances in file length units.
    """

    source: str | None
    frames: int
    fps: float | None
    window: dict
    method: dict
    before: dict
    after: dict
    change: dict
    root: dict
    channels: dict
    joints: dict

    def to_dict(self) -> dict:
        """JSON-ready dict, one key per field in field order."""
        return {f.name: getattr(self, f.name) for f in fields(self)}


@dataclass(frozen=True, eq=False)
class LoopResult:
    """A loop and how it was made.

    motion: the loop (M frames); window: the frames used; report: :class:`LoopReport`;
    before / after: (M + 1, k) / (M + 1, k) rotation channels in radians of the original
    window and of the loop (its last row = the closing end, = row 0), as Euler angles also for
    the joints the curve holds as rotation vectors (``layout.chart``);
    columns: the rotation columns of ``before``/``after``; ramp: the widest seam-ramp
    half-width (frames); curve_before / curve_after: the whole curves (M + 1, n);
    source_frames: the window's frames (M + 1, C) as read; split, layout: how the curve was built; displacement: (2,)
    root travel (x, z) per cycle in file axes (see :func:`cycle_displacement`).
    """

    motion: Motion
    window: Window
    report: LoopReport | None
    before: np.ndarray
    after: np.ndarray
    columns: np.ndarray
    ramp: int
    curve_before: np.ndarray
    curve_after: np.ndarray
    source_frames: np.ndarray
    split: rootmotion.RootSplit
    layout: _Layout
    displacement: np.ndarray


def in_place_motions(motion: Motion, result: LoopResult) -> tuple[Motion, Motion]:
    """The original window and the loop without root travel and turn, M + 1 frames each.

    Frame M is the closing end: the captured frame j before, the end of the closing segment
    (= frame 0) after.  These are what the world-space seam measures compare.
    """
    sk = motion.skeleton
    return tuple(motion.with_frames(_frames(result.source_frames, c, result.split,
                                            result.layout, sk, True))
                 for c in (result.curve_before, result.curve_after))


def seam_ramp(q: np.ndarray, groups: list[np.ndarray] | None = None, *,
              options: LoopOptions = LoopOptions()) -> tuple[np.ndarray, np.ndarray]:
    """Spread the jump J = q_0 - q_{M-1} of an SRV (M, n) on the circle over smooth ramps,
    one per group of channels.

    q'_k = q_k + J (S(u_k) - H(u_k)), u_k the signed distance (frames, +-1/2 at the seam) from
    the seam, S the raised-cosine step from 0 at u = -L to 1 at u = L, H the unit step: the
    jump becomes J sin(pi / 4L) and each frame near the seam gets at most that much more
    change (the whole jump is replaced: on noisy capture the neighbours' steps are no better
    estimate of the true acceleration than zero).  Each group g (column indices; default: all
    columns together) has its own half-width L_g, chosen so that |J_g| sin(pi / 4L_g) is
    ``options.ramp_slope`` times the group's median frame-to-frame change |q_{k+1} - q_k|_g,
    within [``min_ramp``, ``max_ramp_fraction`` x M].  S - H is odd about the seam, so the
    ramps move the curve only near the seam.
    Returns (q', L): L (len(groups),) the half-widths in frames (0 where a group has no
    jump); q is not modified.
    """
    q = np.asarray(q, dtype=np.float64)
    m = len(q)
    groups = [np.arange(q.shape[1])] if groups is None else groups
    max_ramp = max(1, int(m * options.max_ramp_fraction))
    out = q.copy()
    halves = np.zeros(len(groups), dtype=int)
    for g, cols in enumerate(groups):
        jump = q[0, cols] - q[-1, cols]
        size = float(np.linalg.norm(jump))
        if size == 0.0:
            continue
        steps = np.linalg.norm(np.diff(q[:, cols], axis=0), axis=1)
        med = float(np.median(steps)) if m > 2 else 0.0
        want = np.pi * size / (4.0 * options.ramp_slope * med) if med > 0 else float(max_ramp)
        half = min(int(min(max_ramp, max(options.min_ramp, np.ceil(want)))), m // 2)
        u = np.arange(half) + 0.5
        rest = 0.5 * (1.0 - np.sin(0.5 * np.pi * u / half))    # 1 - S(u) for u > 0
        out[:half, cols] -= jump * rest[:, None]                # after the seam: S - 1
        out[m - half:, cols] += jump * rest[::-1, None]         # before: S(-u) = 1 - S(u)
        halves[g] = half
    return out, halves


def resolve_window(motion: Motion, start: int | None, end: int | None, cycles: int | None,
                   features=None, *, options: WindowOptions | None = None) -> Window:
    """The window asked for: ``start``/``end`` frames if both given, else the best one found
    (with ``options``, default :class:`WindowOptions`)."""
    options = WindowOptions() if options is None else options
    f = motion.n_frames
    if start is None and end is None:
        return find_window(motion, cycles=cycles, features=features, options=options)
    if start is None or end is None:
        auto = find_window(motion, cycles=cycles, features=features, options=options)
        length = auto.n_frames
        start = end - length if start is None else start
        end = start + length if end is None else end
    if not (0 <= start < end <= f - 1):
        raise MocapError(f"window {start}..{end} does not fit: it needs 0 <= start < end <= "
                         f"{f - 1} (frame 'end' is the one the loop returns to)",
                         motion.source or None)
    if end - start < 3:
        raise MocapError(f"window {start}..{end} is too short: a loop needs 3 frames at least",
                         motion.source or None)
    return Window(int(start), int(end), None, None, float("nan"), "user")


def _length_columns(motion: Motion, lay: rootmotion.RootLayout) -> np.ndarray:
    """Position columns that join the curve as they are (all but the root's x and z)."""
    skip = {lay.position[a] for a in GROUND} if lay.travels else set()
    return np.array([c for c, ch in enumerate(motion.skeleton.channels)
                     if ch.kind == "position" and c not in skip], dtype=np.intp)


@dataclass(frozen=True, eq=False)
class _Layout:
    """Where each curve column comes from: rotation columns, length columns, the track."""

    rot: np.ndarray       # frame columns of the rotation channels
    root_pos: np.ndarray  # positions of the root rotation columns within ``rot``
    length: np.ndarray    # frame columns of length channels in the curve
    travels: bool         # two more curve columns: the periodic horizontal track
    scale: float          # length units per curve radian
    chart: RotationChart  # joints curved by rotation vectors (near gimbal lock)


def _curve(window: Motion, split: rootmotion.RootSplit, lay: _Layout) -> np.ndarray:
    """(M + 1, n) curve of the window (see the module docstring)."""
    ang = lay.chart.encode(window.angles(lay.rot))
    if len(lay.root_pos):
        ang[:, lay.root_pos] = split.angles
    parts = [ang, window.frames[:, lay.length] / lay.scale]
    if lay.travels:
        parts.append(split.periodic / lay.scale)
    return np.concatenate(parts, axis=1)


def _frames(template: np.ndarray, curve: np.ndarray, split: rootmotion.RootSplit,
            lay: _Layout, skeleton, in_place: bool) -> np.ndarray:
    """Frames (F, C) in file units from a curve (F, n), the other columns from ``template``."""
    out = np.array(template[:len(curve)], dtype=np.float64)
    k = len(lay.rot)
    near = out[:, lay.rot]
    if lay.chart:
        near = np.deg2rad(near) if skeleton.angle_unit == "deg" else near
        # the closing end (row M) lies beyond the template: near the first frame
        near = np.vstack([near, near[:1]])[:len(curve)] if len(near) < len(curve) else near
    ang = lay.chart.decode(np.array(curve[:, :k]), near)
    periodic = curve[:, k + len(lay.length):] * lay.scale if lay.travels else np.zeros(
        (len(curve), 2))
    h, root_ang = rootmotion.join_root(split, skeleton, periodic, ang[:, lay.root_pos],
                                       in_place)
    ang[:, lay.root_pos] = root_ang
    out[:, lay.rot] = np.rad2deg(ang) if skeleton.angle_unit == "deg" else ang
    out[:, lay.length] = curve[:, k:k + len(lay.length)] * lay.scale
    if lay.travels:
        for a, col in zip(GROUND, range(2)):
            out[:, split.layout.position[a]] = h[:, col]
    return out


def loopify(motion: Motion, *, start: int | None = None, end: int | None = None,
            cycles: int | None = None, in_place: bool = False, smooth_seam: bool = True,
            anchor: str = "midrange", options: LoopOptions = LoopOptions()) -> LoopResult:
    """Make ``motion`` loop (see the module docstring). The input is never modified.

    start, end: window frames (end = the frame the loop returns to, exclusive); cycles: ask
    the search for this many gait cycles; in_place: leave out the root's travel and turn;
    smooth_seam: the C1 seam ramp (False = the paper's closure only); anchor: 'midrange'
    or 'start' (keep frame i's pose, as the paper); options: the settings.
    """
    if anchor not in ANCHORS:
        raise ValueError(f"anchor must be one of {ANCHORS}, not {anchor!r}")
    motion = continuous_euler(motion)       # the curve depends on the rotations only
    sk = motion.skeleton
    height = skeleton_height(sk) or 1.0
    features = (pose_features(motion, height, options=options.window)
                if (start is None or end is None) else None)
    win = resolve_window(motion, start, end, cycles, features, options=options.window)
    window = motion.with_frames(motion.frames[win.start:win.end + 1])
    m = win.n_frames
    split = rootmotion.split_root(window)
    rot = sk.rotation_columns()
    lay = _Layout(rot, np.nonzero(np.isin(rot, split.layout.rotation))[0],
                  _length_columns(motion, split.layout), split.layout.travels,
                  options.length_per_radian * height, RotationChart(window, rot))
    x = _curve(window, split, lay)
    try:
        qu, length = unit_and_length(srv(x, closed=False))
    except ValueError:
        raise MocapError("the window does not move: nothing to loop",
                         motion.source or None) from None
    ramp = 0
    if smooth_seam:
        k = len(rot)
        groups = [np.arange(k)] + [np.array([c]) for c in range(k, qu.shape[1])]
        qu, halves = seam_ramp(qu, groups, options=options)
        ramp = int(halves.max(initial=0))
    qc, info = closed_curves.project(qu, info=True)
    full = srv_inverse(qc * np.sqrt(length), x[0], closed=False)
    if anchor == "midrange":
        diff = x[:m] - full[:m]
        full = full + 0.5 * (diff.max(axis=0) + diff.min(axis=0))
    frames = _frames(window.frames, full[:m], split, lay, sk, in_place)
    looped = motion.with_frames(frames)
    displacement = cycle_displacement(_frames(window.frames, full, split, lay, sk, False), split)
    k = len(rot)
    own = window.angles(rot, unwrap=False)          # the window's channels, radians
    closing = np.vstack([own[:m], own[:1]])         # the loop's end is its frame 0
    before, after = lay.chart.decode(x[:, :k], own), lay.chart.decode(full[:, :k], closing)
    if len(lay.root_pos):                           # the root's columns as the curve has them
        before[:, lay.root_pos], after[:, lay.root_pos] = x[:, lay.root_pos], full[:, lay.root_pos]
    result = LoopResult(looped, win, None, before, after, rot, ramp, x, full,
                        window.frames, split, lay, displacement)
    return replace(result, report=build_report(motion, result, info, in_place))


def cycle_displacement(frames: np.ndarray, split: rootmotion.RootSplit) -> np.ndarray:
    """(2,) root travel (x, z) from frame 0 to the next cycle's frame 0, in file axes.

    frames: (M + 1, C) the loop with its drift and its closing end as the last row.  The next
    cycle is this one turned by ``split.turn`` about the vertical through frame 0's root, then
    moved by this displacement.
    """
    if not split.layout.travels:
        return np.zeros(2)
    cols = [split.layout.position[a] for a in GROUND]
    return frames[-1, cols] - frames[0, cols]


def _channel_names(sk, cols) -> list[str]:
    return [f"{sk.joints[sk.channels[c].joint].name}.{sk.channels[c].kind[0]}"
            f"{sk.channels[c].axis}" for c in cols]


def _num(x: float, digits: int = 6):
    """JSON-safe float: rounded to ``digits`` significant digits, None for NaN/inf."""
    x = float(x)
    return float(f"{x:.{digits}g}") if np.isfinite(x) else None


def build_report(motion: Motion, result: LoopResult, info: dict, in_place: bool) -> LoopReport:
    """The :class:`LoopReport`: window, seam before/after (eqs. 10-12), angle changes, root
    displacement.

    Angles in degrees, velocity gaps in degrees per second, world distances in file length
    units and (``*_heights``) in skeleton heights; 'jerk_ratio' = velocity change at the seam /
    median inside the loop; 'step_ratio' = world step at the seam / median frame-to-frame
    movement; 'world_accel_ratio' = world acceleration at the seam / its median inside (all 1 =
    as smooth as inside); 'change' gives the pose change of the loop against the window both
    as angles and as joint positions (forward kinematics, in place, in skeleton heights).
    """
    sk = motion.skeleton
    win, split, lay, ramp = result.window, result.split, result.layout, result.ramp
    x, full = result.curve_before, result.curve_after
    m = win.n_frames
    h = motion.frame_time
    k = len(lay.rot)
    a_before = seam.angle_seam(x[:m, :k], x[m, :k], h)
    a_after = seam.angle_seam(full[:m, :k], full[m, :k], h)
    ip_before, ip_after = in_place_motions(motion, result)
    both = world_positions(ip_before.with_frames(np.vstack([ip_before.frames, ip_after.frames])))
    wb, wa = both[:m + 1], both[m + 1:]
    w_before = seam.world_seam(wb[:m], wb[m])
    w_after = seam.world_seam(wa[:m], wa[m])
    height = skeleton_height(sk) or 1.0
    moved = np.linalg.norm(wa[:m] - wb[:m], axis=-1) / height      # (m, P) skeleton heights
    change = np.rad2deg(full[:m, :k] - x[:m, :k])
    rms = np.sqrt(np.mean(change ** 2, axis=0))
    mx = np.max(np.abs(change), axis=0)
    names = _channel_names(sk, lay.rot)
    points = point_names(sk)
    disp = result.displacement
    seconds = m * h

    def summary(a, w):
        return {"pose_gap_max_deg": _num(np.rad2deg(a.pose_gap.max())),
                "velocity_gap_deg_s": _num(np.rad2deg(a.velocity_gap)),
                "seam_jerk_deg": _num(np.rad2deg(a.seam_jerk)),
                "median_jerk_deg": _num(np.rad2deg(a.median_jerk)),
                "jerk_ratio": _num(a.jerk_ratio),
                "world_gap_max": _num(w.gap.max()),
                "world_gap_max_heights": _num(w.gap.max() / height),
                "world_step_ratio": _num(w.step_ratio),
                "world_accel_ratio": _num(w.accel_ratio)}

    parts = {
        "source": motion.source,
        "frames": motion.n_frames,
        "fps": _num(motion.fps),
        "window": {"start": win.start, "end": win.end, "frames": m,
                   "seconds": _num(seconds), "chosen": win.chosen,
                   "cycles": win.cycles,
                   "period_s": None if win.period is None else _num(win.period * h),
                   "seam_cost": _num(win.cost)},
        "method": {"projection_iterations": int(info["iterations"]),
                   "closure_residual": _num(info["residual"], 3),
                   "seam_ramp_frames": int(ramp), "in_place": bool(in_place)},
        "before": summary(a_before, w_before),
        "after": summary(a_after, w_after),
        "change": {"pose_max_heights": _num(moved.max()),
                   "pose_rms_heights": _num(np.sqrt(np.mean(moved ** 2))),
                   "worst_pose_point": points[int(np.argmax(moved.max(axis=0)))],
                   "rms_deg": _num(np.sqrt(np.mean(change ** 2))),
                   "rms_max_deg": _num(rms.max()), "max_deg": _num(mx.max()),
                   "worst_rms_channel": names[int(np.argmax(rms))],
                   "worst_max_channel": names[int(np.argmax(mx))]},
        "root": {"displacement": [_num(disp[0]), _num(disp[1])],
                 "distance": _num(np.linalg.norm(disp)),
                 "speed_per_s": _num(np.linalg.norm(disp) / seconds),
                 "turn_deg": _num(np.rad2deg(split.turn)),
                 "measured_turn_deg": _num(np.rad2deg(split.measured_turn)),
                 "written_with_drift": not in_place},
        "channels": {n: {"pose_gap_deg": [_num(np.rad2deg(a_before.pose_gap[i])),
                                          _num(np.rad2deg(a_after.pose_gap[i]))],
                         "rms_change_deg": _num(rms[i]), "max_change_deg": _num(mx[i])}
                     for i, n in enumerate(names)},
        "joints": {p: {"world_gap": [_num(w_before.gap[i]), _num(w_after.gap[i])],
                       "seam_step": [_num(w_before.step[i]), _num(w_after.step[i])],
                       "median_step": _num(w_after.median_step[i])}
                   for i, p in enumerate(points)},
    }
    return LoopReport(**parts)
