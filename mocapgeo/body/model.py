"""The data model: a ``Skeleton`` (joints, rest offsets, channels) and a ``Motion`` (frames of it).

One model serves ASF/AMC and BVH.  A joint's local transform relative to its parent is

    T(t_j) * C_j * E_j(channel values) * C_j^-1

where ``t_j`` is the rest ``offset`` (position channels, where present, *replace* the matching
component of the offset, as Blender reads BVH), ``C_j`` is the fixed ``axis`` rotation (ASF's
``axis`` line; identity for BVH) and ``E_j`` is the Euler rotation of the joint's rotation
channels, in file order, with the scipy sequence ``euler`` (upper case = intrinsic, as BVH means
``Zrotation Xrotation Yrotation``; lower case = extrinsic, as ASF/AMC's ``dof rx ry rz``).

Units: offsets and position channels in the file's length unit; rotation channels in
``Skeleton.angle_unit`` ('deg' or 'rad'), exactly as read, so that files round-trip bit for bit.
Use :meth:`Motion.angles` for radians.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field, replace
from types import MappingProxyType

import numpy as np

#: channel groups understood by :meth:`Skeleton.columns`
GROUPS = ("root_translation", "root_rotation", "joint_rotation", "joint_translation")


@dataclass(frozen=True)
class Channel:
    """One column of ``Motion.frames``: joint index, ``kind`` ('position'|'rotation'), ``axis``."""

    joint: int
    kind: str
    axis: str

    def __post_init__(self):
        if self.kind not in ("position", "rotation"):
            raise ValueError(f"channel kind must be 'position' or 'rotation', not {self.kind!r}")
        if self.axis not in ("x", "y", "z"):
            raise ValueError(f"channel axis must be 'x', 'y' or 'z', not {self.axis!r}")


@dataclass(frozen=True, eq=False)
class Joint:
    """A joint of the hierarchy.

    name: unique name; parent: index of the parent joint, -1 for the root;
    offset: (3,) rest offset from the parent joint in the parent's rest frame (length units);
    channels: indices of this joint's columns in ``Motion.frames``, in file order;
    euler: scipy Euler sequence of the rotation channels in file order ('' if none);
    axis: (3, 3) fixed rotation C (ASF ``axis``), identity for BVH;
    end_site: (3,) offset of the bone's end for a leaf (BVH End Site, ASF leaf bone), or None.
    """

    name: str
    parent: int
    offset: np.ndarray
    channels: tuple[int, ...] = ()
    euler: str = ""
    axis: np.ndarray = field(default_factory=lambda: _IDENTITY)
    end_site: np.ndarray | None = None

    def __post_init__(self):
        object.__setattr__(self, "offset", _frozen(self.offset, (3,)))
        if self.axis is not _IDENTITY:                 # the default, shared: already frozen
            object.__setattr__(self, "axis", _frozen(self.axis, (3, 3)))
        if self.end_site is not None:
            object.__setattr__(self, "end_site", _frozen(self.end_site, (3,)))
        object.__setattr__(self, "channels", tuple(int(c) for c in self.channels))


@dataclass(frozen=True, eq=False)
class Skeleton:
    """A joint hierarchy and the layout of the frame columns.

    joints: parents come before children (index 0 is the root);
    channels: one ``Channel`` per frame column;
    angle_unit: 'deg' or 'rad', the unit of the rotation columns;
    source_format: 'asf' or 'bvh';
    meta: format-specific data a writer needs to reproduce its file (read-only mapping).
    """

    joints: tuple[Joint, ...]
    channels: tuple[Channel, ...]
    angle_unit: str = "deg"
    source_format: str = "bvh"
    meta: Mapping = field(default_factory=dict)

    def __post_init__(self):
        object.__setattr__(self, "joints", tuple(self.joints))
        object.__setattr__(self, "channels", tuple(self.channels))
        object.__setattr__(self, "meta", MappingProxyType(dict(self.meta)))
        if self.angle_unit not in ("deg", "rad"):
            raise ValueError(f"angle_unit must be 'deg' or 'rad', not {self.angle_unit!r}")
        for i, j in enumerate(self.joints):
            if not (-1 <= j.parent < i) or (j.parent == -1) != (i == 0):
                raise ValueError(f"joint {j.name!r}: parent must precede it, only joint 0 is root")

    # -- lookup -------------------------------------------------------------------------------
    @property
    def names(self) -> list[str]:
        return [j.name for j in self.joints]

    @property
    def n_channels(self) -> int:
        return len(self.channels)

    def index(self, name: str) -> int:
        """Index of the joint called ``name`` (KeyError if none)."""
        for i, j in enumerate(self.joints):
            if j.name == name:
                return i
        raise KeyError(name)

    def children(self, i: int) -> list[int]:
        return [k for k, j in enumerate(self.joints) if j.parent == i]

    def columns(self, *groups: str) -> np.ndarray:
        """Frame columns (int array, ascending) of the channel groups asked for.

        Groups: 'root_translation', 'root_rotation', 'joint_rotation' (rotations of every
        joint but the root), 'joint_translation' (position channels of non-root joints).
        """
        unknown = set(groups) - set(GROUPS)
        if unknown:
            raise ValueError(f"unknown channel group(s) {sorted(unknown)}; known: {GROUPS}")
        cols = []
        for c, ch in enumerate(self.channels):
            root = ch.joint == 0
            group = ("root_" if root else "joint_") + (
                "translation" if ch.kind == "position" else "rotation")
            if group in groups:
                cols.append(c)
        return np.asarray(cols, dtype=np.intp)

    def rotation_columns(self) -> np.ndarray:
        """All rotation columns, root included."""
        return self.columns("root_rotation", "joint_rotation")

    def same_layout(self, other: Skeleton) -> bool:
        """True if both have the same joints (names, parents) and channels (kind, axis, order)."""
        return (self.names == other.names
                and [j.parent for j in self.joints] == [j.parent for j in other.joints]
                and [j.euler for j in self.joints] == [j.euler for j in other.joints]
                and self.channels == other.channels)


@dataclass(frozen=True, eq=False)
class Motion:
    """Frames of a skeleton: ``frames`` (F, C) float64, ``frame_time`` seconds, ``source`` name.

    Immutable: the frame array is read-only; derive new motions with :meth:`with_frames`.
    """

    skeleton: Skeleton
    frames: np.ndarray
    frame_time: float
    source: str = ""

    def __post_init__(self):
        f = np.array(self.frames, dtype=np.float64, copy=True)
        if f.ndim != 2 or f.shape[1] != self.skeleton.n_channels:
            raise ValueError(f"frames must be (F, {self.skeleton.n_channels}), got {f.shape}")
        if not np.all(np.isfinite(f)):
            raise ValueError("frames hold NaN or inf")
        if not (np.isfinite(self.frame_time) and self.frame_time > 0):
            raise ValueError(f"frame_time must be positive, got {self.frame_time}")
        f.setflags(write=False)
        object.__setattr__(self, "frames", f)
        object.__setattr__(self, "frame_time", float(self.frame_time))

    @property
    def n_frames(self) -> int:
        return self.frames.shape[0]

    @property
    def fps(self) -> float:
        return 1.0 / self.frame_time

    @property
    def duration(self) -> float:
        """Seconds from the first frame to the last."""
        return (self.n_frames - 1) * self.frame_time

    def with_frames(self, frames: np.ndarray, frame_time: float | None = None,
                    source: str | None = None) -> Motion:
        """A new Motion of the same skeleton with other frames (and optionally frame time)."""
        return replace(self, frames=frames,
                       frame_time=self.frame_time if frame_time is None else frame_time,
                       source=self.source if source is None else source)

    def angles(self, columns: Iterable[int] | None = None, unwrap: bool = True) -> np.ndarray:
        """(F, k) rotation columns in radians, unwrapped along time by default
        (docs/geometry.md §1)."""
        cols = self.skeleton.rotation_columns() if columns is None else np.asarray(
            list(columns), dtype=np.intp)
        a = self.frames[:, cols]
        if self.skeleton.angle_unit == "deg":
            a = np.deg2rad(a)
        else:
            a = a.copy()
        return np.unwrap(a, axis=0) if unwrap and len(a) else a

    def with_angles(self, columns: Iterable[int], radians: np.ndarray) -> Motion:
        """A new Motion whose rotation ``columns`` hold ``radians`` (F, k), in the file's unit."""
        cols = np.asarray(list(columns), dtype=np.intp)
        values = np.asarray(radians, dtype=np.float64)
        if self.skeleton.angle_unit == "deg":
            values = np.rad2deg(values)
        if values.shape != (self.n_frames, len(cols)):
            raise ValueError(f"radians must be ({self.n_frames}, {len(cols)}), got {values.shape}")
        frames = np.array(self.frames)
        frames[:, cols] = values
        return self.with_frames(frames)


def _frozen(a, shape) -> np.ndarray:
    out = np.array(a, dtype=np.float64, copy=True)
    if out.shape != shape:
        raise ValueError(f"expected shape {shape}, got {out.shape}")
    out.setflags(write=False)
    return out


#: the default ``Joint.axis``: one read-only identity shared by every joint without an axis
_IDENTITY = _frozen(np.eye(3), (3, 3))
