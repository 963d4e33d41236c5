"""Root motion for blends and means: split the root into heading, tilt, height and a planar
path in the body's own frame, blend those on a common (aligned) time axis, integrate back.

World up is +y (ASF and BVH).  The root's local rotation R (F frames) is split as
R = Yaw(psi) * Tilt, where ``psi`` is the twist of R about the world y axis (unwrapped) and
``Tilt`` holds no rotation about y; the tilt is written in the root's own Euler sequence, so it
can join the joint angles in the animation curve.  The horizontal root path is kept as its
cumulative *local* displacement P(u) = sum of Yaw(-frame_mid)^-1-rotated steps, which is
invariant to where and in which direction a take was captured.  Blending P, psi and the frame
heading of several inputs at aligned times and integrating again gives a root path that moves
at the blended speed and turns at the blended rate ("root motion that fits the legs").

The local frame is not the pelvis itself but its *travel heading* ``frame``: psi low-passed
over ``HEADING_SMOOTHING_S`` (periodic after removing the per-cycle turn for a cycle).  The
pelvis yaws back and forth every gait cycle, differently in a walk and a run; measured in the
pelvis frame a straight path wiggles with that yaw, and two such wiggles mixed at aligned
times and integrated with the mixed yaw do not cancel: the forward speed ripples by
1 - cos(yaw).  In the travel frame the local path of a straight walk is a straight line, so
mixing it is mixing the travel (docs/results/blend.md, "Travel heading").

For a cycle (closed clip) the track holds one extra sample: frame F, the pose that follows the
last one; the local steps are periodic, so P and psi extend beyond one period by adding the
per-cycle displacement and heading change (:meth:`RootTrack.at`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import gaussian_filter1d
from scipy.spatial.transform import Rotation

from mocapgeo.blending.quality import foot_steps
from mocapgeo.body.kinematics import GROUND, UP, local_rotations
from mocapgeo.body.model import Motion

#: the foot fit weighs each foot point by its contact weight to this power
CONTACT_FOCUS = 8
#: standard deviation (seconds) of the Gaussian that smooths the foot-fit correction
FIT_SMOOTHING_S = 0.05
#: standard deviation (seconds) of the Gaussian that turns the pelvis heading into the travel
#: heading of the local path's frame: damps a 1 Hz gait oscillation to 0.7 %, follows turns
#: that take a few seconds
HEADING_SMOOTHING_S = 0.5


@dataclass(frozen=True)
class RootTrack:
    """The root of one clip as blendable signals, sampled at u_k = k / (len - 1) on [0, 1].

    psi: (S,) heading, radians, unwrapped; path: (S, 2) cumulative local displacement (x, z)
    in length units in the frame of ``frame``, path[0] = 0; start: (2,) world (x, z) of
    sample 0; height: (S,) root y; tilt: (S, 3) root rotation without heading, radians, in the
    root's Euler sequence; frame: (S,) travel heading of the path's frame (radians, see the
    module docstring).  closed: the samples span one cycle (sample S-1 is the pose after the
    clip's last frame).
    """

    psi: np.ndarray
    path: np.ndarray
    start: np.ndarray
    height: np.ndarray
    tilt: np.ndarray
    closed: bool
    frame: np.ndarray

    @property
    def n_samples(self) -> int:
        return len(self.psi)

    def at(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(psi (k,), frame (k,), path (k, 2)) at clip times ``u`` (k,).

        Closed clips extend periodically (plus the per-cycle drift) to any real u; open clips
        clamp u to [0, 1].
        """
        cycles, frac = self._split(np.asarray(u, dtype=np.float64))
        grid = np.linspace(0.0, 1.0, self.n_samples)
        psi = np.interp(frac, grid, self.psi) + cycles * (self.psi[-1] - self.psi[0])
        frame = np.interp(frac, grid, self.frame) + cycles * (self.frame[-1] - self.frame[0])
        path = np.stack([np.interp(frac, grid, self.path[:, i]) for i in range(2)], axis=1)
        return psi, frame, path + cycles[:, None] * (self.path[-1] - self.path[0])

    def position(self, u: float) -> np.ndarray:
        """(2,) world (x, z) of the root at clip time ``u`` (continued cycle by cycle)."""
        cycles, frac = self._split(np.array([u], dtype=np.float64))
        k = int(cycles[0])
        world = integrate_path(self.start, self.frame, self.path)
        grid = np.linspace(0.0, 1.0, self.n_samples)
        rel = np.array([np.interp(frac[0], grid, world[:, i]) for i in range(2)]) - world[0]
        dpsi = self.frame[-1] - self.frame[0]
        step = world[-1] - world[0]
        origin = world[0].copy()
        for c in range(min(k, 0), max(k, 0)):
            # cycle c is cycle 0 turned by c * dpsi; whole cycles between 0 and k
            origin += np.sign(k) * (yaw2(c * dpsi) @ step)
        return origin + yaw2(k * dpsi) @ rel

    def _split(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if self.closed:
            cycles = np.floor(u)
            return cycles, u - cycles
        return np.zeros_like(u), np.clip(u, 0.0, 1.0)


def yaw2(psi) -> np.ndarray:
    """(..., 2, 2) action of the world rotation about +y by ``psi`` on (x, z) vectors."""
    c, s = np.cos(psi), np.sin(psi)
    return np.stack([np.stack([c, s], -1), np.stack([-s, c], -1)], -2)


def has_root_motion(motion: Motion) -> bool:
    """True if the root has 3 rotation and 3 position channels (then it can be split)."""
    sk = motion.skeleton
    root = sk.joints[0]
    kinds = [sk.channels[c].kind for c in root.channels]
    return kinds.count("rotation") == 3 and kinds.count("position") == 3


def root_columns(motion: Motion) -> tuple[np.ndarray, np.ndarray]:
    """(rotation columns in Euler order (3,), position columns ordered x, y, z (3,))."""
    sk = motion.skeleton
    root = sk.joints[0]
    rot = np.array([c for c in root.channels if sk.channels[c].kind == "rotation"], np.intp)
    pos = {sk.channels[c].axis: c for c in root.channels if sk.channels[c].kind == "position"}
    return rot, np.array([pos["x"], pos["y"], pos["z"]], np.intp)


def root_track(motion: Motion, frames: np.ndarray | None = None, closed: bool = False
               ) -> RootTrack:
    """The root track of ``motion`` at frame indices ``frames`` (default: all).

    For ``closed`` the frames are the cycle's frames plus the one that follows it.
    Requires :func:`has_root_motion`.
    """
    sk = motion.skeleton
    root = sk.joints[0]
    idx = np.arange(motion.n_frames) if frames is None else np.asarray(frames, np.intp)
    sub = motion.with_frames(motion.frames[idx])
    rot = local_rotations(sub, 0)
    quat = rot.as_quat()  # (x, y, z, w)
    psi = np.unwrap(2.0 * np.arctan2(quat[:, UP], quat[:, 3]))
    tilt_rot = Rotation.from_rotvec(np.outer(-psi, _unit(UP))) * rot
    tilt = _to_euler(tilt_rot, root)
    _, pos_cols = root_columns(motion)
    pos = sub.frames[:, pos_cols]
    planar = pos[:, GROUND]
    frame = travel_heading(psi, HEADING_SMOOTHING_S / motion.frame_time, closed)
    return RootTrack(psi=psi, path=local_path(planar, frame), start=planar[0].copy(),
                     height=pos[:, UP].copy(), tilt=tilt, closed=closed, frame=frame)


def travel_heading(psi: np.ndarray, sigma: float, closed: bool) -> np.ndarray:
    """(S,) the heading psi (S,) (radians) low-passed by a Gaussian of ``sigma`` samples.

    The straight line through the first and last sample is taken out first and put back
    after, so a steady turn passes unchanged; the rest (0 at both ends) is filtered as
    periodic over the S - 1 steps of a cycle (``closed``: sample S-1 is sample 0 one cycle
    on) or, for an open track, continued oddly beyond its ends (a plain mirror would turn a
    gait yaw that starts rising into a bias near the ends).
    """
    n = len(psi)
    if n < 3 or sigma <= 0:
        return np.array(psi, dtype=np.float64)

    trend = psi[0] + (psi[-1] - psi[0]) * np.linspace(0.0, 1.0, n)
    rest = psi - trend
    if closed:
        smooth = gaussian_filter1d(rest[:-1], sigma, mode="wrap")
        return trend + np.append(smooth, smooth[0])
    pad = min(n - 1, int(np.ceil(4.0 * sigma)))
    ext = np.concatenate([-rest[pad:0:-1], rest, -rest[-2:-pad - 2:-1]])
    return trend + gaussian_filter1d(ext, sigma, mode="nearest")[pad:pad + n]


def local_path(planar: np.ndarray, frame: np.ndarray) -> np.ndarray:
    """(S, 2) cumulative displacement of world (x, z) points (S, 2), each step measured in
    the frame turned by ``frame`` (S,) (radians, at the step's middle); path[0] = 0."""
    mid = 0.5 * (frame[1:] + frame[:-1])
    local = np.einsum("kij,kj->ki", yaw2(-mid), np.diff(planar, axis=0))
    return np.vstack([np.zeros((1, 2)), np.cumsum(local, axis=0)])


def integrate_path(start: np.ndarray, frame: np.ndarray, path: np.ndarray) -> np.ndarray:
    """(S, 2) world (x, z) from a start point, the path's frame headings (S,) and local path
    (S, 2): the inverse of :func:`local_path`."""
    steps = np.diff(path, axis=0)
    mid = 0.5 * (frame[1:] + frame[:-1])
    world = np.einsum("kij,kj->ki", yaw2(mid), steps)
    return np.vstack([start[None, :], start[None, :] + np.cumsum(world, axis=0)])


def root_values(motion: Motion, psi: np.ndarray, tilt: np.ndarray, planar: np.ndarray,
                height: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Root channel values in file units for heading (F,), tilt (F, 3) radians, (x, z) (F, 2)
    and height (F,): returns (rotation values (F, 3) in Euler order, positions (F, 3) x y z)."""
    sk = motion.skeleton
    root = sk.joints[0]
    c = Rotation.from_matrix(root.axis)
    tilt_rot = c * Rotation.from_euler(root.euler, tilt) * c.inv()
    full = Rotation.from_rotvec(np.outer(psi, _unit(UP))) * tilt_rot
    angles = _to_euler(full, root)
    if sk.angle_unit == "deg":
        angles = np.rad2deg(angles)
    pos = np.empty((len(psi), 3))
    pos[:, GROUND[0]] = planar[:, 0]
    pos[:, GROUND[1]] = planar[:, 1]
    pos[:, UP] = height
    return angles, pos


def next_cycle(motion: Motion, turn: float, displacement: np.ndarray,
               origin: np.ndarray | None = None) -> np.ndarray:
    """(F, C) frame values of ``motion``'s frames one gait cycle later: each pose turned by
    ``turn`` (radians) about the vertical through ``origin`` (the root's (x, y, z) position
    channels; default frame 0's), then moved by ``displacement`` (x, z).

    Frame 0 of the result is the pose after a loop's last frame.  Applied j times with the
    same origin it gives cycle j of a loop (the displacement turning with the heading).
    """
    sk = motion.skeleton
    root = sk.joints[0]
    rot_cols, pos_cols = root_columns(motion)
    spin = Rotation.from_rotvec(turn * _unit(UP))
    turned = spin * local_rotations(motion, 0)
    angles = _to_euler(turned, root)
    if sk.angle_unit == "deg":
        angles = np.rad2deg(angles)
    out = np.array(motion.frames)
    # the Euler branch nearest each frame's own values keeps the unwrapped track continuous
    turns = 360.0 if sk.angle_unit == "deg" else 2 * np.pi
    out[:, rot_cols] = angles + turns * np.round((out[:, rot_cols] - angles) / turns)
    pos = motion.frames[:, pos_cols]
    o = pos[0] if origin is None else np.asarray(origin, dtype=np.float64)
    moved = spin.apply(pos - o) + o
    moved[:, GROUND[0]] += displacement[0]
    moved[:, GROUND[1]] += displacement[1]
    out[:, pos_cols] = moved
    return out


def _to_euler(rot: Rotation, root) -> np.ndarray:
    """(F, 3) unwrapped Euler angles (radians) of C^-1 rot C in the root's sequence."""
    c = Rotation.from_matrix(root.axis)
    e = (c.inv() * rot * c).as_euler(root.euler)
    return np.unwrap(e, axis=0)


def _unit(axis: int) -> np.ndarray:
    e = np.zeros(3)
    e[axis] = 1.0
    return e


def blend_root(tracks: list[RootTrack], weights: np.ndarray, times: list[np.ndarray]
               ) -> tuple[np.ndarray, np.ndarray]:
    """Weighted blend of root paths: (psi (F,), world (x, z) (F, 2)) at the output frames.

    tracks: one per input; weights (N,) summing to 1; times[i] (F,) the clip time of input i
    at each output frame (the alignment warp, lifted to R for cycles).  The start heading is
    the weighted mean of the inputs' start headings (each taken within half a turn of the
    first's), the start point the weighted mean of the inputs' points at their aligned start;
    the local path and the changes of heading and of travel heading are blended linearly, and
    the path is integrated in the blended travel frame.
    """
    w = np.asarray(weights, dtype=np.float64)
    psi, frame, path, start = 0.0, 0.0, 0.0, 0.0
    ref = None
    for wi, tr, t in zip(w, tracks, times):
        p_i, f_i, path_i = tr.at(t)
        if ref is None:
            ref = (p_i[0], f_i[0])
        psi = psi + wi * (p_i - p_i[0] + _wrap(p_i[0] - ref[0]))
        frame = frame + wi * (f_i - f_i[0] + _wrap(f_i[0] - ref[1]))
        path = path + wi * (path_i - path_i[0])
        start = start + wi * tr.position(float(t[0]))
    psi = psi + ref[0]
    return psi, integrate_path(np.asarray(start), frame + ref[1], path)


def _wrap(a: float) -> float:
    """a wrapped into [-pi, pi)."""
    return (a + np.pi) % (2.0 * np.pi) - np.pi


def fit_to_feet(motion: Motion, strength: float = 1.0) -> Motion:
    """``motion`` with its root's horizontal path corrected so that feet on the ground stay.

    Moving the root horizontally moves every point alike and leaves heights (hence the
    contact weights of :mod:`blendquality`) unchanged, so one pass is exact: each frame step
    the root takes minus the mean slide of the feet weighted by contact^``CONTACT_FOCUS`` (the
    most firmly planted point leads: a rolling foot's heel and toe and the other foot's
    lift-off do not pull), times min(1, total contact weight) (no correction in flight), low-passed over ``FIT_SMOOTHING_S`` so the
    correction adds no jerk of its own.  strength in [0, 1] scales the correction (0: the
    motion unchanged).  Requires :func:`has_root_motion`.
    """
    if motion.n_frames < 2:
        return motion
    weight, step = foot_steps(motion)
    focus = weight ** CONTACT_FOCUS
    slide = np.einsum("fk,fkd->fd", focus, step) / np.maximum(focus.sum(axis=1), 1e-300)[:, None]
    slide *= np.minimum(weight.sum(axis=1), 1.0)[:, None]
    sigma = FIT_SMOOTHING_S / motion.frame_time
    if sigma > 0:
        slide = gaussian_filter1d(slide, sigma, axis=0, mode="nearest")
    _, pos_cols = root_columns(motion)
    frames = np.array(motion.frames)
    correction = np.vstack([np.zeros((1, 2)), -strength * np.cumsum(slide, axis=0)])
    frames[:, pos_cols[GROUND[0]]] += correction[:, 0]
    frames[:, pos_cols[GROUND[1]]] += correction[:, 1]
    return motion.with_frames(frames)
