"""Root motion of a loop window: linear drift (forward travel, turning) vs the periodic rest.

A window of M + 1 frames (frame M repeats frame 0 one cycle later) is split into

- ``turn``: the heading change over the cycle (radians about the up axis y), removed as a
  constant turn rate omega = turn / M: frame k's root is turned back by -omega k;
- ``displacement``: the root's horizontal travel over the cycle (x, z) in the turned-back
  (co-rotating) frame: the sum of the turned-back frame-to-frame steps (for a loop without
  turn, simply frame M minus frame 0);
- ``periodic``: the turned-back horizontal track minus its linear drift k/M * displacement
  (zero at frames 0 and M), and the turned-back root rotation as Euler angles (radians, the
  root's own sequence, unwrapped, on the branch nearest the file's values).

:func:`join_root` undoes the split for a new periodic part; with ``in_place`` the drift (travel
and turn) is left out, so the file loops as it stands.  Chaining cycles in an engine: the
next cycle is this one turned by ``turn`` about the vertical through frame 0's root, then
moved by the world travel from frame 0 to frame M (``loop.cycle_displacement``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from mocapgeo.body.kinematics import GROUND, UP, local_rotations
from mocapgeo.body.model import Motion, Skeleton
from mocapgeo.loop.window import _yaw_rotate, facing

#: heading changes per cycle below this (radians, 1 degree) are not treated as a turning loop:
#: the root rotation channels are then closed as they are, without an Euler round trip
MIN_TURN = np.deg2rad(1.0)


@dataclass(frozen=True)
class RootLayout:
    """Root columns of a skeleton: ``position[axis]`` column or -1; ``rotation`` columns."""

    position: tuple[int, int, int]
    rotation: tuple[int, ...]

    @property
    def travels(self) -> bool:
        """Both horizontal root position channels exist."""
        return all(self.position[a] >= 0 for a in GROUND)


def root_layout(skeleton: Skeleton) -> RootLayout:
    pos = [-1, -1, -1]
    for c in skeleton.joints[0].channels:
        ch = skeleton.channels[c]
        if ch.kind == "position":
            pos[{"x": 0, "y": 1, "z": 2}[ch.axis]] = c
    rot = tuple(c for c in skeleton.joints[0].channels
                if skeleton.channels[c].kind == "rotation")
    return RootLayout(tuple(pos), rot)


@dataclass(frozen=True, eq=False)
class RootSplit:
    """A window's root motion split (see the module docstring).

    turn: radians per cycle (0 if below MIN_TURN); displacement: (2,) x, z per cycle in file
    length units; origin: (2,) frame 0's horizontal position; periodic: (M + 1, 2) length units;
    angles: (M + 1, r) root rotation channels in radians (turned back if turning);
    measured_turn: the heading change actually measured (radians), even when below MIN_TURN.
    """

    layout: RootLayout
    turn: float
    measured_turn: float
    displacement: np.ndarray
    origin: np.ndarray
    periodic: np.ndarray
    angles: np.ndarray


def _root_euler(skeleton: Skeleton, rot: Rotation, reference: np.ndarray) -> np.ndarray:
    """Root rotation channels (F, r) radians giving world rotations ``rot``, near ``reference``."""
    j = skeleton.joints[0]
    c = Rotation.from_matrix(j.axis)
    e = (c.inv() * rot * c).as_euler(j.euler)
    e = np.unwrap(e, axis=0)
    return e + 2 * np.pi * np.round((reference[0] - e[0]) / (2 * np.pi))


def split_root(window: Motion) -> RootSplit:
    """Split the root motion of ``window`` (M + 1 frames, the last repeating the first)."""
    sk = window.skeleton
    lay = root_layout(sk)
    m = window.n_frames - 1
    angles = window.angles(list(lay.rotation)) if lay.rotation else np.zeros((m + 1, 0))
    world = local_rotations(window, 0)
    yaw = facing(world)
    measured = float(yaw[-1] - yaw[0])
    turn = measured if abs(measured) >= MIN_TURN else 0.0
    omega = turn / m
    back = -omega * np.arange(m + 1)
    if turn and lay.rotation:
        angles = _root_euler(sk, Rotation.from_rotvec(back[:, None] * _up()) * world, angles)
    if not lay.travels:
        zero = np.zeros(2)
        return RootSplit(lay, turn, measured, zero, zero, np.zeros((m + 1, 2)), angles)
    h = window.frames[:, [lay.position[a] for a in GROUND]]
    steps3 = np.zeros((m, 3))
    steps3[:, list(GROUND)] = np.diff(h, axis=0)
    steps = _yaw_rotate(steps3, back[:-1])[:, list(GROUND)]
    track = np.vstack([np.zeros(2), np.cumsum(steps, axis=0)])
    disp = track[-1].copy()
    periodic = track - np.arange(m + 1)[:, None] / m * disp
    return RootSplit(lay, turn, measured, disp, h[0].copy(), periodic, angles)


def join_root(split: RootSplit, skeleton: Skeleton, periodic: np.ndarray, angles: np.ndarray,
              in_place: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """New root (horizontal (F, 2) length units, rotation (F, r) radians) for a periodic part.

    periodic: (F, 2) horizontal track (drift removed); angles: (F, r) root rotation channels in
    the split's (turned-back) parametrization.  Frame k gets the drift of frame k of the
    original cycle (turn omega k, travel k/M displacement) unless ``in_place``.
    """
    f = len(periodic)
    m = len(split.periodic) - 1
    k = np.arange(f)
    omega = 0.0 if in_place else split.turn / m
    disp = np.zeros(2) if in_place else split.displacement
    out_angles = np.asarray(angles, dtype=np.float64)
    if omega and split.layout.rotation:
        j = skeleton.joints[0]
        c = Rotation.from_matrix(j.axis)
        world = c * Rotation.from_euler(j.euler, out_angles) * c.inv()
        out_angles = _root_euler(skeleton, Rotation.from_rotvec(
            (omega * k)[:, None] * _up()) * world, out_angles)
    track = np.asarray(periodic, dtype=np.float64) + k[:, None] / m * disp
    steps3 = np.zeros((max(f - 1, 0), 3))
    steps3[:, list(GROUND)] = np.diff(track, axis=0)
    steps = _yaw_rotate(steps3, omega * k[:-1])[:, list(GROUND)]
    h = np.vstack([np.zeros(2), np.cumsum(steps, axis=0)]) + split.origin + track[0]
    return h, out_angles


def _up() -> np.ndarray:
    e = np.zeros(3)
    e[UP] = 1.0
    return e
