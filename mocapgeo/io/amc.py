"""Strict Acclaim motion (AMC) reader and writer for skeletons read from an ASF.

An AMC is a header (``#`` comments, ``:FULLY-SPECIFIED``, ``:DEGREES`` or ``:RADIANS``) and
frames: a frame number line, then one ``bone v1 v2 ...`` line per bone with dofs, values in the
order of that bone's ``dof`` line (the root's in its ``order``).  Every such bone must be in
every frame, exactly once; frame numbers must count up by one from the first.

The Motion's columns follow the bones' line order in the first frame (root first in CMU files)
and each bone's dof order; the skeleton keeps the header comments, the first frame number and
that order in ``meta`` (``amc_header``, ``amc_first_frame``, ``amc_order``) so that
:func:`write_amc` reproduces the file's values exactly.  AMC files carry no frame rate:
``frame_time`` defaults to 1/120 s (the CMU capture rate).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field, replace

import numpy as np

from mocapgeo.body.model import Channel, Motion, Skeleton
from mocapgeo.errors import MocapError
from mocapgeo.io.asf import number
from mocapgeo.io.numbers import fmt, whole_number

#: seconds per frame when the caller gives none (CMU captures at 120 frames per second)
DEFAULT_FRAME_TIME = 1.0 / 120.0
FULLY_SPECIFIED = ":FULLY-SPECIFIED"
#: header keyword -> angle unit of the values
UNIT_KEYWORDS = {":DEGREES": "deg", ":RADIANS": "rad"}
#: the only characters a block of AMC values may contain (no nan, inf, hex, underscores)
_NUMBER_CHARS = frozenset("0123456789.+-eE")
#: frame number the writer starts from when the motion was not read from an AMC
FIRST_FRAME = 1


def read_amc(text: str, skeleton: Skeleton, path: str | None = None,
             frame_time: float = DEFAULT_FRAME_TIME) -> Motion:
    """Parse AMC ``text`` (LF or CRLF) against ``skeleton`` (from :func:`read_asf`).

    Returns a Motion whose frames (F, C) hold the values as written (angles in the unit the
    header names, else the ASF's), columns in the AMC's bone order.  MocapError on any defect.
    """
    lines = text.split("\n")
    comments, unit, start = _read_header(lines, path)
    body = _read_frames(lines, start, skeleton, path)
    ndof = np.asarray([len(j.channels) for j in skeleton.joints], dtype=np.intp)
    joint = np.asarray(body.line_joint, dtype=np.intp)
    counts = ndof[joint]
    values = _values(body.tokens, counts, body.line_no, path)
    starts = np.zeros(len(ndof), dtype=np.intp)
    starts[body.order] = np.cumsum(ndof[body.order]) - ndof[body.order]
    width = int(ndof.sum())
    # destination of every value: frame row, the bone's first column, position in its line
    within = np.arange(len(values)) - np.repeat(np.cumsum(counts) - counts, counts)
    row = np.asarray(body.line_frame, dtype=np.intp)
    dest = np.repeat(row * width + starts[joint], counts) + within
    flat = np.empty(body.n_frames * width)
    flat[dest] = values
    layout = with_column_order(skeleton, body.order, unit or skeleton.angle_unit)
    meta = dict(layout.meta, amc_header=tuple(comments), amc_first_frame=body.first,
                amc_order=tuple(skeleton.joints[j].name for j in body.order))
    return Motion(replace(layout, meta=meta), flat.reshape(body.n_frames, width), frame_time,
                  source="" if path is None else str(path))


def _read_header(lines: list[str], path) -> tuple[list[str], str | None, int]:
    """Header comments, angle unit named (or None) and the index of the first frame line."""
    comments: list[str] = []
    unit = None
    fully = False
    for k, raw in enumerate(lines):
        s = raw.strip()
        if not s:
            continue
        if s.startswith("#"):
            comments.append(s)
            continue
        if not s.startswith(":"):
            return comments, unit, k
        toks = s.split()
        kw = toks[0].upper()
        if len(toks) != 1:
            raise MocapError(f"{toks[0]} takes nothing on its line", path, k + 1)
        if kw == FULLY_SPECIFIED:
            fully = True
        elif kw in UNIT_KEYWORDS:
            if unit is not None:
                raise MocapError("the angle unit is given twice", path, k + 1)
            unit = UNIT_KEYWORDS[kw]
        else:
            raise MocapError(f"unknown AMC keyword {toks[0]!r} (known: {FULLY_SPECIFIED}, "
                             f"{', '.join(UNIT_KEYWORDS)})", path, k + 1)
    if not fully and unit is None and not comments:
        raise MocapError("empty AMC file", path, 1)
    raise MocapError("no frames (truncated file?)", path, len(lines))


@dataclass
class _Body:
    """The frames of an AMC as read: value tokens in file order and, per bone line, its joint,
    frame (0-based) and line number; the joint order of the first frame; first frame number."""

    tokens: list[str] = field(default_factory=list)
    line_joint: list[int] = field(default_factory=list)
    line_frame: list[int] = field(default_factory=list)
    line_no: list[int] = field(default_factory=list)
    order: list[int] = field(default_factory=list)
    first: int = 0
    n_frames: int = 0


def _read_frames(lines: list[str], start: int, sk: Skeleton, path) -> _Body:
    """Check the frames line by line (numbering, known bones, value counts, completeness)."""
    asf = _asf_name(sk)
    index = {j.name: i for i, j in enumerate(sk.joints)}
    ndof = [len(j.channels) for j in sk.joints]
    expected = sum(1 for d in ndof if d)
    seen = [-1] * len(sk.joints)
    body = _Body()
    frame, frame_line, in_frame = -1, 0, 0
    for k in range(start, len(lines)):
        toks = lines[k].split()
        if not toks or toks[0].startswith("#"):
            continue
        name = toks[0]
        if len(toks) == 1 and name.isascii() and name.isdigit():
            frame_no = whole_number(name, path, k + 1, "frame number")
            if frame < 0:
                body.first = frame_no
            else:
                _check_complete(sk, seen, frame, in_frame, expected, body.first, frame_line,
                                False, path)
            frame += 1
            if frame_no != body.first + frame:
                raise MocapError(f"frame number {name} where {body.first + frame} was expected "
                                 "(frames must be numbered consecutively)", path, k + 1)
            frame_line, in_frame = k + 1, 0
            continue
        if name.startswith(":"):
            raise MocapError(f"header keyword {name!r} among the frames", path, k + 1)
        j = index.get(name)
        if j is None:
            if len(toks) == 1 and _NUMBER_CHARS.issuperset(name):
                raise MocapError(f"frame number {name!r} is not a non-negative integer",
                                 path, k + 1)
            raise MocapError(f"unknown bone {name!r} (not in {asf})", path, k + 1)
        if frame < 0:
            raise MocapError(f"bone line {name!r} before the first frame number", path, k + 1)
        n = len(toks) - 1
        values = f"{n} value{'' if n == 1 else 's'}"
        if not ndof[j]:
            raise MocapError(f"bone {name!r} has {values} but {asf} gives it no degrees of "
                             "freedom (no dof line)", path, k + 1)
        if n != ndof[j]:
            raise MocapError(f"bone {name!r} has {values}, its dofs in {asf} need {ndof[j]} "
                             f"({_dof_names(sk, j)})", path, k + 1)
        if seen[j] == frame:
            raise MocapError(f"bone {name!r} appears twice in frame {body.first + frame}",
                             path, k + 1)
        seen[j] = frame
        in_frame += 1
        if frame == 0:
            body.order.append(j)
        body.tokens.extend(toks[1:])
        body.line_joint.append(j)
        body.line_frame.append(frame)
        body.line_no.append(k + 1)
    _check_complete(sk, seen, frame, in_frame, expected, body.first, frame_line, True, path)
    body.n_frames = frame + 1
    return body


def _check_complete(sk, seen, frame, in_frame, expected, first, frame_line, last, path):
    """MocapError naming the bones (with dofs) that frame ``frame`` lacks, if any."""
    if in_frame == expected:
        return
    missing = [j.name for i, j in enumerate(sk.joints) if j.channels and seen[i] != frame]
    raise MocapError(f"frame {first + frame} lacks bone{'s' if len(missing) > 1 else ''} "
                     f"{', '.join(missing)}{' (truncated file?)' if last else ''}",
                     path, frame_line)


def _asf_name(skeleton: Skeleton) -> str:
    p = skeleton.meta.get("asf_path")
    return os.path.basename(p) if p else "the ASF"


def _dof_names(sk: Skeleton, j: int) -> str:
    return " ".join(("t" if sk.channels[c].kind == "position" else "r") + sk.channels[c].axis
                    for c in sk.joints[j].channels)


def _values(tokens: list[str], counts, line_no: list[int], path) -> np.ndarray:
    """float64 array of the value tokens (``counts[i]`` of them on line ``line_no[i]``);
    MocapError naming the line of the first bad one."""
    if _NUMBER_CHARS.issuperset("".join(tokens)):
        try:
            values = np.array(tokens, dtype=np.float64)
        except ValueError:
            pass
        else:
            if np.all(np.isfinite(values)):
                return values
    pos = 0  # a bad file: find the first bad token and its line
    for n, ln in zip(counts, line_no):
        for t in tokens[pos:pos + n]:
            number(t, path, ln, "bone value")
        pos += n
    raise MocapError("unreadable values", path)  # not reached: number() refuses the bad one


def with_column_order(skeleton: Skeleton, order: list[int], angle_unit: str) -> Skeleton:
    """The same skeleton with columns laid out joint by joint in ``order`` (joint indices)."""
    channels: list[Channel] = []
    new_cols: dict[int, list[int]] = {}
    for j in order:
        cols = []
        for c in skeleton.joints[j].channels:
            cols.append(len(channels))
            channels.append(skeleton.channels[c])
        new_cols[j] = cols
    joints = tuple(jt if jt.channels == tuple(new_cols.get(i, ())) else
                   replace(jt, channels=new_cols.get(i, ())) for i, jt in
                   enumerate(skeleton.joints))
    return replace(skeleton, joints=joints, channels=tuple(channels), angle_unit=angle_unit)


def write_amc(motion: Motion) -> str:
    """AMC text (LF) of a motion on an ASF skeleton: header, then numbered frames.

    Bones in column order, values with :func:`mocapgeo.io.numbers.fmt` (shortest text that
    reads back as the same float64); frames numbered from the first number read (else 1).
    """
    sk = motion.skeleton
    if sk.source_format != "asf":
        raise MocapError("AMC output needs a skeleton read from an ASF (this motion's is "
                         f"{sk.source_format!r}); write BVH instead")
    bones = sorted((min(j.channels), j) for j in sk.joints if j.channels)
    names = [j.name for _, j in bones]
    cols = [list(j.channels) for _, j in bones]
    text = [fmt(v) for v in motion.frames[:, [c for cs in cols for c in cs]].ravel()]
    header = list(sk.meta.get("amc_header", ())) + [
        FULLY_SPECIFIED, ":DEGREES" if sk.angle_unit == "deg" else ":RADIANS"]
    first = int(sk.meta.get("amc_first_frame", FIRST_FRAME))
    out = header
    pos = 0
    for f in range(motion.n_frames):
        out.append(str(first + f))
        for name, cs in zip(names, cols):
            out.append(" ".join([name, *text[pos:pos + len(cs)]]))
            pos += len(cs)
    out.append("")
    return "\n".join(out)
