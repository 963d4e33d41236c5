"""Clips: what the viewer draws of a motion, its world positions by the tool's forward kinematics.

The page does no skeleton maths: every frame's point positions are computed here by
:func:`mocapgeo.body.kinematics.world_positions` and stored as float32, in body heights,
relative to an origin (frame 0's root over the lowest point of the take), so that float32
keeps 1e-5 body heights anywhere near the capture area.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mocapgeo.body.kinematics import GROUND, UP, point_names, skeleton_height, world_positions
from mocapgeo.body.model import Motion, Skeleton

#: name parts that mark a foot point (ASF lfoot/ltoes, BVH LeftFoot/LeftToeBase)
FOOT_WORDS = ("foot", "toe")


@dataclass(frozen=True, eq=False)
class Clip:
    """One motion as the page plays it.

    label: shown above it; points: (F, P, 3) float32 positions in body heights relative to
    ``origin``; origin: (3,) file units; height: body height (file units per drawn unit);
    parents: (P,) the point each point's bone starts from (-1: none); feet: points whose
    ground trail is drawn; fps: frames per second; seams: frames flashed as loop seams.
    """

    label: str
    points: np.ndarray
    origin: np.ndarray
    height: float
    parents: tuple[int, ...]
    feet: tuple[int, ...]
    fps: float
    seams: tuple[int, ...] = ()

    @property
    def n_frames(self) -> int:
        return self.points.shape[0]

    def file_units(self) -> np.ndarray:
        """(F, P, 3) float64 positions in the file's length unit, as the page holds them."""
        return self.origin + self.height * self.points.astype(np.float64)


def point_parents(skeleton: Skeleton) -> tuple[int, ...]:
    """(P,) parent point of each point of :func:`point_names`: joints, then end sites."""
    parents = [j.parent for j in skeleton.joints]
    parents += [i for i, j in enumerate(skeleton.joints) if j.end_site is not None]
    return tuple(parents)


def foot_points(skeleton: Skeleton, world: np.ndarray) -> tuple[int, ...]:
    """Points named foot/toe that start no other such point's bone (the tips of the feet);
    without such names, the two leaf points that are lowest on average."""
    names = [n.lower() for n in point_names(skeleton)]
    parents = point_parents(skeleton)
    marked = {i for i, n in enumerate(names) if any(w in n for w in FOOT_WORDS)}
    tips = sorted(i for i in marked if not any(parents[k] == i for k in marked))
    if tips:
        return tuple(tips)
    leaves = [i for i in range(len(names)) if i not in set(parents)]
    mean_height = world[:, leaves, UP].mean(axis=0)
    return tuple(sorted(leaves[i] for i in np.argsort(mean_height, kind="stable")[:2]))


def origin_of(world: np.ndarray) -> np.ndarray:
    """(3,) frame 0's root on the horizontal, at the take's lowest point's height."""
    o = np.zeros(3)
    o[list(GROUND)] = world[0, 0, list(GROUND)]
    o[UP] = world[..., UP].min()
    return o


def clip_of(motion: Motion, label: str, world: np.ndarray | None = None,
            seams: tuple[int, ...] = (), origin: np.ndarray | None = None) -> Clip:
    """The clip of ``motion``; ``world`` (F, P, 3) file units replaces its FK (e.g. a loop
    chained over several cycles); ``origin`` shares one origin among clips of one scene."""
    sk = motion.skeleton
    w = world_positions(motion) if world is None else np.asarray(world, dtype=np.float64)
    o = origin_of(w) if origin is None else np.asarray(origin, dtype=np.float64)
    height = skeleton_height(sk) or 1.0
    pts = ((w - o) / height).astype("<f4")
    return Clip(label, pts, o, float(height), point_parents(sk), foot_points(sk, w),
                float(motion.fps), tuple(int(s) for s in seams))


def _yaw_fit(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rotation about the up axis and translation (R (3, 3), t (3,)) taking points ``a`` (P, 3)
    nearest to ``b`` (P, 3) in least squares (horizontal Kabsch, vertical kept)."""
    g = list(GROUND)
    ca, cb = a.mean(axis=0), b.mean(axis=0)
    pa, pb = (a - ca)[:, g], (b - cb)[:, g]
    # angle maximizing sum of b . R a in the ground plane (x, z order of GROUND)
    cross = np.sum(pa[:, 0] * pb[:, 1] - pa[:, 1] * pb[:, 0])
    dot = np.sum(pa[:, 0] * pb[:, 0] + pa[:, 1] * pb[:, 1])
    ang = np.arctan2(cross, dot)
    c, s = np.cos(ang), np.sin(ang)
    R = np.eye(3)
    R[g[0], g[0]], R[g[0], g[1]], R[g[1], g[0]], R[g[1], g[1]] = c, -s, s, c
    return R, cb - R @ ca


def chained(cycle: np.ndarray, closing: np.ndarray, repeats: int) -> np.ndarray:
    """(repeats * M, P, 3) a loop of M frames played ``repeats`` times in the world: each cycle
    is the previous one moved by the turn and travel that take frame 0 to ``closing`` (P, 3),
    the pose one cycle later."""
    R, t = _yaw_fit(cycle[0], closing)
    out, cur = [], np.asarray(cycle, dtype=np.float64)
    for _ in range(repeats):
        out.append(cur)
        cur = cur @ R.T + t
    return np.concatenate(out, axis=0)
