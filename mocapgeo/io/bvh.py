"""BVH (Biovision hierarchy): a strict reader and a writer every BVH consumer reads the same way.

    read_bvh(text, path) -> Motion     any rotation order per joint, 0..6 channels on any joint
    write_bvh(motion) -> str           the normalised form of :func:`mocapgeo.body.convert.to_bvh`

Reading is liberal in layout (tabs, runs of spaces, blank lines, CRLF, keyword case, ``{`` at
the end of a ``JOINT`` line) and strict in structure: every problem raises
:class:`MocapError` ``path:line: what is wrong``.  Position channels *replace* the matching
component of the joint's OFFSET (as Blender's importer reads them), see
:mod:`mocapgeo.body.model`.  The motion block is parsed in bulk by ``numpy.loadtxt``
(correctly rounded: the bits of Python's ``float()``); only when that fails is it re-read line
by line to name the bad line.
"""

from __future__ import annotations

import re
import warnings

import numpy as np

from mocapgeo.body.convert import to_bvh
from mocapgeo.body.model import Channel, Joint, Motion, Skeleton
from mocapgeo.errors import MocapError
from mocapgeo.io.numbers import fmt, whole_number

#: BVH channel name (lower case) -> (kind, axis)
CHANNEL_NAMES = {f"{a}{k}": (k, a) for k in ("position", "rotation") for a in "xyz"}
_NUMBER = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
#: the Frame Time a file may give, seconds: a fps beyond a million, or a frame longer than an
#: hour, is a damaged header (and 1 / Frame Time must stay a finite fps)
FRAME_TIME_RANGE = (1e-6, 3600.0)
_COUNT = re.compile(r"[0-9]+")
_NON_FINITE = re.compile(r"[+-]?(?:nan|inf|infinity)", re.IGNORECASE)
_FRAMES = re.compile(r"frames\s*:\s*(.*)", re.IGNORECASE)
_FRAME_TIME = re.compile(r"frame\s+time\s*:\s*(.*)", re.IGNORECASE)
#: indentation of the written hierarchy, one per level ...
INDENT = "\t"
#: ... down to this depth; deeper joints are written at this indentation, so that the text
#: stays linear in the number of joints (readers go by the braces)
MAX_INDENT = 32


# ---------------------------------------------------------------------------------------------
# reading
# ---------------------------------------------------------------------------------------------
class _Lines:
    """The non-blank lines of the text as (1-based line number, tokens, stripped text)."""

    def __init__(self, lines: list[str], path: str):
        self.lines = lines
        self.path = path
        self.i = 0
        self.last = 0

    def next(self, what: str):
        while self.i < len(self.lines):
            raw = self.lines[self.i]
            self.i += 1
            toks = raw.split()
            if toks:
                self.last = self.i
                return self.i, toks, raw.strip()
        raise MocapError(f"truncated: the file ends where {what} was expected", self.path,
                         self.last or None)

    def error(self, msg: str, line: int):
        return MocapError(msg, self.path, line)


def _number(tok: str, path: str, line: int, what: str) -> float:
    if _NUMBER.fullmatch(tok):
        x = float(tok)
        if np.isfinite(x):
            return x
        raise MocapError(f"{what}: {tok!r} overflows a float", path, line)
    if _NON_FINITE.fullmatch(tok):
        raise MocapError(f"{what}: {tok!r} is not a finite number", path, line)
    raise MocapError(f"{what}: {tok!r} is not a number", path, line)


def _offset(toks, path, line) -> np.ndarray:
    if len(toks) != 4:
        raise MocapError(f"OFFSET needs 3 numbers, got {len(toks) - 1}", path, line)
    return np.array([_number(t, path, line, "OFFSET") for t in toks[1:]])


class _Node:
    __slots__ = ("chan", "end_site", "line", "name", "offset", "parent")

    def __init__(self, name, parent, line):
        self.name, self.parent, self.line = name, parent, line
        self.offset = None
        self.chan = None
        self.end_site = None


def _open_brace(src: _Lines, toks, what: str) -> None:
    """Consume the ``{`` that opens a block (at the end of ``toks`` or on the next line)."""
    if toks[-1] == "{":
        return
    line, nt, _ = src.next(f"'{{' after {what}")
    if nt != ["{"]:
        raise src.error(f"expected '{{' after {what}, found {' '.join(nt)!r}", line)


def _parse_name(text: str, keyword: str, line: int, path: str) -> str:
    name = text[len(keyword):].strip()
    if name.endswith("{"):
        name = name[:-1].strip()
    if not name:
        raise MocapError(f"{keyword.upper()} without a name", path, line)
    return name


def _parse_channels(toks, path, line) -> list[tuple[str, str]]:
    if len(toks) < 2 or not _COUNT.fullmatch(toks[1]):
        raise MocapError("CHANNELS needs a count and the channel names", path, line)
    n = whole_number(toks[1], path, line, "CHANNELS count")
    names = toks[2:]
    if len(names) != n:
        raise MocapError(f"CHANNELS says {n} but names {len(names)}", path, line)
    out = []
    for nm in names:
        spec = CHANNEL_NAMES.get(nm.lower())
        if spec is None:
            raise MocapError(f"unknown channel {nm!r} (known: Xposition .. Zrotation)", path,
                             line)
        if spec in out:
            raise MocapError(f"channel {nm!r} given twice", path, line)
        out.append(spec)
    return out


def _parse_end_site(src: _Lines, toks, line) -> np.ndarray:
    _open_brace(src, toks, "End Site")
    ln, t, _ = src.next("the End Site's OFFSET")
    if t[0].upper() != "OFFSET":
        raise src.error(f"End Site holds {t[0]!r}; only an OFFSET is allowed", ln)
    off = _offset(t, src.path, ln)
    ln, t, _ = src.next("'}' closing the End Site")
    if t != ["}"]:
        raise src.error(f"expected '}}' closing the End Site, found {' '.join(t)!r}", ln)
    return off


def _open_joint(src: _Lines, nodes: list[_Node], names: dict, name: str, parent: int,
                line: int, toks) -> int:
    """Start joint ``name`` (its ``{`` consumed); returns its index."""
    if name in names:
        raise src.error(f"duplicate joint name {name!r} (first at line {names[name]})", line)
    names[name] = line
    nodes.append(_Node(name, parent, line))
    _open_brace(src, toks, f"joint {name!r}")
    return len(nodes) - 1


def _parse_joints(src: _Lines, root: str, line: int, toks) -> list[_Node]:
    """The ROOT block and everything nested in it, iteratively (any depth)."""
    nodes: list[_Node] = []
    names: dict[str, int] = {}
    open_ = [_open_joint(src, nodes, names, root, -1, line, toks)]
    while open_:
        node = nodes[open_[-1]]
        name = node.name
        ln, t, text = src.next(f"'}}' closing joint {name!r}")
        key = t[0].upper()
        if t == ["}"]:
            _check_head(src, node, ln)
            open_.pop()
        elif key == "OFFSET":
            if node.offset is not None:
                raise src.error(f"second OFFSET in joint {name!r}", ln)
            node.offset = _offset(t, src.path, ln)
        elif key == "CHANNELS":
            if node.chan is not None:
                raise src.error(f"second CHANNELS in joint {name!r}", ln)
            node.chan = _parse_channels(t, src.path, ln)
        elif key == "JOINT":
            _check_head(src, node, ln)
            child = _parse_name(text, t[0], ln, src.path)
            open_.append(_open_joint(src, nodes, names, child, open_[-1], ln, t))
        elif key == "END" and len(t) >= 2 and t[1].upper() == "SITE":
            _check_head(src, node, ln)
            if node.end_site is not None:
                raise src.error(f"second End Site in joint {name!r}", ln)
            node.end_site = _parse_end_site(src, t, ln)
        elif key in ("ROOT", "MOTION", "HIERARCHY"):
            raise src.error(f"{t[0]} inside joint {name!r}: a '}}' is missing", ln)
        else:
            raise src.error(f"unknown keyword {t[0]!r} in joint {name!r}", ln)
    return nodes


def _check_head(src: _Lines, node: _Node, line: int) -> None:
    if node.offset is None:
        raise src.error(f"joint {node.name!r} has no OFFSET before this", line)
    if node.chan is None:
        raise src.error(f"joint {node.name!r} has no CHANNELS before this", line)


def _parse_hierarchy(src: _Lines) -> list[_Node]:
    if not any(s.strip() for s in src.lines):
        raise MocapError("empty file", src.path)
    line, t, _ = src.next("HIERARCHY")
    if [x.upper() for x in t] != ["HIERARCHY"]:
        raise src.error(f"not a BVH file: expected HIERARCHY, found {' '.join(t)[:40]!r}", line)
    line, t, text = src.next("ROOT")
    if t[0].upper() != "ROOT":
        raise src.error(f"expected ROOT, found {t[0]!r}", line)
    nodes = _parse_joints(src, _parse_name(text, t[0], line, src.path), line, t)
    line, t, _ = src.next("MOTION")
    if t[0].upper() == "ROOT":
        raise src.error("a second ROOT: only one skeleton per file is supported", line)
    if [x.upper() for x in t] != ["MOTION"]:
        raise src.error(f"expected MOTION after the hierarchy, found {' '.join(t)[:40]!r}", line)
    return nodes


def _parse_header(src: _Lines) -> tuple[int, float, int]:
    """Frames and Frame Time lines -> (frames, frame_time, line of Frames:)."""
    line, _, text = src.next("Frames:")
    m = _FRAMES.fullmatch(text)
    if not m:
        raise src.error(f"expected 'Frames: N', found {text[:40]!r}", line)
    if not _COUNT.fullmatch(m.group(1)):
        raise src.error(f"Frames: {m.group(1)!r} is not a whole number", line)
    n = whole_number(m.group(1), src.path, line, "Frames:")
    if n < 1:
        raise src.error("Frames: 0, the file holds no motion", line)
    ln, _, text = src.next("Frame Time:")
    m = _FRAME_TIME.fullmatch(text)
    if not m:
        raise src.error(f"expected 'Frame Time: seconds', found {text[:40]!r}", ln)
    tok = m.group(1).strip()
    dt = _number(tok, src.path, ln, "Frame Time")
    if not dt > 0:
        raise src.error(f"Frame Time must be positive, got {tok}", ln)
    lo, hi = FRAME_TIME_RANGE
    if not lo <= dt <= hi:
        raise src.error(f"Frame Time {tok} s is outside {lo:g} .. {hi:g} s (a million frames a"
                        " second to one frame an hour)", ln)
    return n, dt, line


def _build_skeleton(nodes: list[_Node]) -> Skeleton:
    channels: list[Channel] = []
    joints = []
    for i, nd in enumerate(nodes):
        idx = []
        euler = ""
        for kind, axis in nd.chan:
            idx.append(len(channels))
            channels.append(Channel(i, kind, axis))
            if kind == "rotation":
                euler += axis.upper()
        joints.append(Joint(nd.name, nd.parent, nd.offset, tuple(idx), euler,
                            end_site=nd.end_site))
    return Skeleton(tuple(joints), tuple(channels), angle_unit="deg", source_format="bvh")


def _read_rows(lines: list[str], first: int, n_cols: int, n_frames: int, frames_line: int,
               path: str) -> np.ndarray:
    """(F, n_cols) values of the motion rows ``lines[first:]`` (blank lines skipped)."""
    body = lines[first:]
    data = None
    if n_cols > 0:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                data = np.loadtxt(body, comments=None, ndmin=2, dtype=np.float64)
        except ValueError:
            data = None
        if data is not None and (data.shape[1] != n_cols or not np.isfinite(data).all()):
            data = None
    if data is None:
        data = _diagnose_rows(body, first, n_cols, path)
    rows = data.shape[0]
    if rows != n_frames:
        if rows < n_frames:
            raise MocapError(f"truncated: Frames: says {n_frames} but only {rows} rows follow",
                             path, frames_line)
        raise MocapError(f"Frames: says {n_frames} but {rows} rows follow", path, frames_line)
    return data


def _diagnose_rows(body: list[str], first: int, n_cols: int, path: str) -> np.ndarray:
    """Line-by-line reading of the rows: names the first bad line (or returns the rows)."""
    out = []
    for k, raw in enumerate(body):
        toks = raw.split()
        if not toks:
            continue
        line = first + k + 1
        if len(toks) != n_cols:
            short = "short" if len(toks) < n_cols else "long"
            raise MocapError(f"row too {short}: {len(toks)} values, the hierarchy declares "
                             f"{n_cols} channels", path, line)
        out.append([_number(t, path, line, "motion value") for t in toks])
    return np.array(out, dtype=np.float64).reshape(len(out), n_cols)


def read_bvh(text: str, path: str = "<bvh>") -> Motion:
    """Parse BVH ``text`` (from ``path``, for messages) into a Motion (degrees, file units)."""
    path = str(path)
    if "\r" in text:
        text = text.replace("\r\n", "\n").replace("\r", "\n")
    lines = text.split("\n")
    src = _Lines(lines, path)
    nodes = _parse_hierarchy(src)
    n_frames, dt, frames_line = _parse_header(src)
    skeleton = _build_skeleton(nodes)
    frames = _read_rows(lines, src.i, skeleton.n_channels, n_frames, frames_line, path)
    return Motion(skeleton, frames, dt, source=path)


# ---------------------------------------------------------------------------------------------
# writing
# ---------------------------------------------------------------------------------------------
#: ``repr`` writes |x| below this (and not 0) with an exponent
_REPR_SMALL = 1e-4
#: ``repr`` writes |x| from this on with an exponent
_REPR_LARGE = 1e16


def _positional(text: str) -> str:
    """``repr`` text in exponent form ('-1.5e-05') -> the same digits, positional."""
    sign = "-" if text[0] == "-" else ""
    mantissa, exp = text.lstrip("-").split("e")
    digits = mantissa.replace(".", "")
    point = int(exp) + 1  # digits before the decimal point
    if point <= 0:
        return f"{sign}0.{'0' * -point}{digits}"
    if point >= len(digits):
        return sign + digits + "0" * (point - len(digits))
    return f"{sign}{digits[:point]}.{digits[point:]}"


def format_rows(frames: np.ndarray) -> str:
    """The rows of ``frames`` (F, C), values as :func:`mocapgeo.io.numbers.fmt` writes them.

    Bulk version of ``fmt``: Python's ``repr`` gives the same shortest round-trip digits, so
    rows are joined from ``repr`` and the trailing ``.0`` of whole numbers dropped; adding 0.0
    turns -0.0 into 0; the values ``repr`` writes with an exponent are rewritten positionally
    (same digits).  Each row ends in LF.
    """
    values = np.asarray(frames, dtype=np.float64)
    if not np.isfinite(values).all():
        raise ValueError("refusing to write a non-finite number")
    values = values + 0.0
    mag = np.abs(values)
    fix: dict[int, list[int]] = {}
    rows_odd, cols_odd = np.nonzero(((mag < _REPR_SMALL) & (mag > 0)) | (mag >= _REPR_LARGE))
    for r, c in zip(rows_odd.tolist(), cols_odd.tolist()):
        fix.setdefault(r, []).append(c)
    out = []
    for k, row in enumerate(values.tolist()):
        strs = list(map(repr, row))
        for c in fix.get(k, ()):
            strs[c] = _positional(strs[c])
        out.append(" ".join(strs))
    return ("\n".join(out) + "\n").replace(".0 ", " ").replace(".0\n", "\n")


_CHANNEL_TEXT = {(k, a): f"{a.upper()}{k}" for k in ("position", "rotation") for a in "xyz"}


def write_bvh(motion: Motion) -> str:
    """BVH text of ``motion`` in the normalised form of :func:`to_bvh` (LF line ends).

    Root OFFSET 0 0 0 with Xposition Yposition Zposition and 3 rotations; 3 rotation channels
    on every other joint (plus all 3 positions, OFFSET 0, where a joint's position varies);
    an End Site on every leaf; numbers in shortest round-trip form; one tab of indentation a
    level, joints deeper than ``MAX_INDENT`` levels written at that depth.
    """
    m = to_bvh(motion)
    sk = m.skeleton
    kids: dict[int, list[int]] = {i: [] for i in range(len(sk.joints))}
    for i, j in enumerate(sk.joints):
        if j.parent >= 0:
            kids[j.parent].append(i)
    out = ["HIERARCHY"]
    # depth-first, iteratively: ("open", joint, depth) emits a joint's head and schedules its
    # children, then ("close", joint, depth) its End Site and closing brace
    todo = [("open", 0, 0)]
    while todo:
        what, i, depth = todo.pop()
        j = sk.joints[i]
        pad = INDENT * min(depth, MAX_INDENT)
        inner = pad + INDENT
        if what == "close":
            if j.end_site is not None:
                out += [f"{inner}End Site", inner + "{",
                        f"{inner}{INDENT}OFFSET {' '.join(fmt(v) for v in j.end_site)}",
                        inner + "}"]
            out.append(pad + "}")
            continue
        names = [_CHANNEL_TEXT[(sk.channels[c].kind, sk.channels[c].axis)] for c in j.channels]
        out += [f"{pad}{'ROOT' if j.parent < 0 else 'JOINT'} {j.name}", pad + "{",
                f"{inner}OFFSET {' '.join(fmt(v) for v in j.offset)}",
                f"{inner}CHANNELS {len(names)}" + "".join(" " + n for n in names)]
        todo.append(("close", i, depth))
        todo.extend(("open", k, depth + 1) for k in reversed(kids[i]))
    out.append("MOTION")
    out.append(f"Frames: {m.n_frames}")
    out.append(f"Frame Time: {fmt(m.frame_time)}")
    return "\n".join(out) + "\n" + format_rows(m.frames)
