"""Strict Acclaim skeleton (ASF) reader and writer, mapped onto the shared :class:`Skeleton`.

Mapping (see ``mocapgeo/body/model.py``):

* joint 0 is ``root``: offset = ``:root position``, channels in ``order`` (TX TY TZ RX RY RZ),
  euler = the RX/RY/RZ order in lower case (extrinsic), axis C = ``orientation`` rotated in the
  root's ``axis`` order (identity for CMU files);
* one joint per bone, parents before children (depth-first over ``:hierarchy`` in the order the
  children are listed); ``offset`` = the parent bone's ``direction * length`` (ASF bone vectors
  live in the global rest frame; children of the root get offset 0); ``end_site`` = the bone's
  own ``direction * length`` for bones without children; ``axis`` C = the bone's ``axis``
  angles with their order (``XYZ`` = scipy extrinsic ``'xyz'`` = Rz Ry Rx); ``euler`` = the
  ``dof`` rotations in the order given (``dof rx rz`` -> ``'xz'``).
* Bones with translation (``tx ty tz``) or length (``l``) dofs are refused.

Columns: root first, then the bones in joint order; :func:`mocapgeo.io.amc.read_amc` lays them
out again in the AMC's line order.  ``Skeleton.meta`` keeps the whole file in plain Python types
(units, root, bones with ids, directions, lengths, axes, dofs, limits, the hierarchy lines), so
:func:`write_asf` reproduces it and converters can read it.
"""

from __future__ import annotations

import math
import re
import warnings
from itertools import pairwise

import numpy as np
from scipy.spatial.transform import Rotation

from mocapgeo.body.model import Channel, Joint, Skeleton
from mocapgeo.errors import MocapError, MocapWarning
from mocapgeo.io.numbers import fmt, whole_number

#: sections an ASF may hold, each at most once
SECTIONS = (":version", ":name", ":units", ":documentation", ":root", ":bonedata",
            ":hierarchy")
#: sections without which a skeleton cannot be built
REQUIRED_SECTIONS = (":root", ":bonedata", ":hierarchy")
#: unit defaults when ``:units`` leaves one out
DEFAULT_UNITS = {"mass": 1.0, "length": 1.0, "angle": "deg"}
ANGLE_UNITS = ("deg", "rad")
#: channel names of the root's ``order`` line
ROOT_CHANNELS = ("TX", "TY", "TZ", "RX", "RY", "RZ")
#: rotation dofs a bone may have
BONE_DOFS = ("rx", "ry", "rz")
#: dofs of the Acclaim format that the shared model does not represent
UNSUPPORTED_DOFS = {"tx": "translation", "ty": "translation", "tz": "translation",
                    "l": "length"}
#: the keys of a bone block and how many values each takes
BONE_KEYS = ("id", "name", "direction", "length", "axis", "dof", "limits", "bodymass",
             "cofmass")
_BONE_KEY_SET = frozenset(BONE_KEYS)
REQUIRED_BONE_KEYS = ("id", "name", "direction", "length", "axis")
ROOT_NAME = "root"
#: an ``angle rad`` value beyond a full turn (plus rounding) looks like degrees
FULL_TURN_RAD = 2 * np.pi + 1e-6

_DECIMAL = r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?"
_NUMBER = re.compile(_DECIMAL + r"\Z")
#: tokens joined by single spaces, each a number: a line checked with one match
_NUMBER_RUN = re.compile(rf"{_DECIMAL}(?: {_DECIMAL})*\Z")
_INFINITY = re.compile(r"[+-]?inf\Z", re.IGNORECASE)


# -- small parsing helpers ----------------------------------------------------------------------
def number(token: str, path, line: int, what: str, allow_inf: bool = False) -> float:
    """The float ``token`` is, or MocapError; NaN never, infinity only if ``allow_inf``."""
    if allow_inf and _INFINITY.match(token):
        return float(token)
    if not _NUMBER.match(token):
        raise MocapError(f"{what}: {token!r} is not a number", path, line)
    value = float(token)
    if not np.isfinite(value):
        raise MocapError(f"{what}: {token!r} is out of range", path, line)
    return value


def _numbers(tokens, n: int, path, line: int, what: str) -> list[float]:
    if len(tokens) != n:
        raise MocapError(f"{what} needs {n} number{'s' if n > 1 else ''}, found {len(tokens)}",
                         path, line)
    if _NUMBER_RUN.match(" ".join(tokens)):
        values = [float(t) for t in tokens]
        if all(map(math.isfinite, values)):
            return values
    return [number(t, path, line, what) for t in tokens]      # names the bad one


def _order(token: str, path, line: int, what: str) -> str:
    """An axis order like ``XYZ``: a permutation of X, Y, Z (returned upper case)."""
    order = token.upper()
    if sorted(order) != ["X", "Y", "Z"]:
        raise MocapError(f"{what}: axis order {token!r} is not a permutation of XYZ", path, line)
    return order


def rotation(order: str, angles, angle_unit: str) -> np.ndarray:
    """(3, 3) matrix of ASF ``angles`` (3,) in ``order`` ('XYZ' = extrinsic xyz = Rz Ry Rx)."""
    return rotations([order], [angles], angle_unit)[0]


def rotations(orders, angles, angle_unit: str) -> np.ndarray:
    """(n, 3, 3) matrices of n ASF axis lines: ``orders`` (n,) like 'XYZ', ``angles`` (n, 3).

    One scipy call per distinct order (the same bits as one call per line).
    """
    angles = np.asarray(angles, dtype=np.float64).reshape(-1, 3)
    orders = np.asarray(orders, dtype=str)
    out = np.empty((len(angles), 3, 3))
    for order in np.unique(orders):
        rows = orders == order
        out[rows] = Rotation.from_euler(str(order).lower(), angles[rows],
                                        degrees=angle_unit == "deg").as_matrix()
    return out


# -- reading ------------------------------------------------------------------------------------
def read_asf(text: str, path: str | None = None) -> Skeleton:
    """Parse ASF ``text`` (LF or CRLF) into a :class:`Skeleton`; MocapError on any defect.

    A file in ``angle rad`` whose bone axes or limits go beyond a full turn (values that look
    like degrees) is read as it says, with a :class:`mocapgeo.errors.MocapWarning`.
    """
    meta = parse_asf(text, path)
    _warn_degree_like_radians(meta, path)
    return skeleton_from_meta(meta, path)


def _warn_degree_like_radians(meta: dict, path) -> None:
    if meta["asf_units"]["angle"] != "rad":
        return
    values = [abs(v) for b in meta["bones"] for v in b["axis"]]
    values += [abs(v) for b in meta["bones"] for pair in b.get("limits", ()) for v in pair
               if np.isfinite(v)]
    values += [abs(v) for v in meta["root"]["orientation"]]
    top = max(values, default=0.0)
    if top > FULL_TURN_RAD:
        where = f"{path}: " if path else ""
        warnings.warn(MocapWarning(f"{where}the units say 'angle rad' but axes or limits reach "
                                   f"{top:g}, beyond a full turn: are they degrees?"),
                      stacklevel=3)


def parse_asf(text: str, path: str | None = None) -> dict:
    """The ASF's content as plain Python data (the ``meta`` of :func:`read_asf`)."""
    stripped = [raw.strip() for raw in text.split("\n")]
    lines = [(n, s) for n, s in enumerate(stripped, 1) if s and s[0] != "#"]
    if not lines:
        raise MocapError("empty ASF file (no sections)", path, 1 if not text else None)
    header = tuple(s for s in stripped[:lines[0][0] - 1] if s)
    meta = {"asf_header": header, "asf_units": dict(DEFAULT_UNITS)}
    seen: dict[str, int] = {}
    # where each section starts (a line beginning with ':'), and the end of the last
    starts = [k for k, (_, s) in enumerate(lines) if s[0] == ":"] + [len(lines)]
    if starts[0] != 0:
        starts.insert(0, 0)
    for pos, end in pairwise(starts):
        n, s = lines[pos]
        if not s.startswith(":"):
            raise MocapError(f"expected a section keyword ({', '.join(SECTIONS)}), found "
                             f"{s.split()[0]!r}", path, n)
        toks = s.split()
        kw = toks[0].lower()
        if kw not in SECTIONS:
            raise MocapError(f"unknown section {toks[0]!r} (known: {', '.join(SECTIONS)})",
                             path, n)
        if kw in seen:
            raise MocapError(f"second {kw} section (the first is on line {seen[kw]})", path, n)
        seen[kw] = n
        _SECTION_PARSERS[kw](meta, toks[1:], lines[pos + 1:end], path, n)
    for kw in REQUIRED_SECTIONS:
        if kw not in seen:
            raise MocapError(f"no {kw} section (truncated file?)", path, lines[-1][0])
    _check_hierarchy(meta, path)
    return meta


def _no_args(kw, args, path, n):
    if args:
        raise MocapError(f"{kw} takes nothing on its line, found {args[0]!r}", path, n)


def _no_body(kw, body, path):
    if body:
        raise MocapError(f"unexpected {body[0][1].split()[0]!r} after {kw}", path, body[0][0])


def _parse_version(meta, args, body, path, n):
    if len(args) != 1:
        raise MocapError(":version needs one value", path, n)
    _no_body(":version", body, path)
    meta["asf_version"] = args[0]


def _parse_name(meta, args, body, path, n):
    if not args:
        raise MocapError(":name needs a value", path, n)
    _no_body(":name", body, path)
    meta["asf_name"] = " ".join(args)


def _parse_documentation(meta, args, body, path, n):
    meta["asf_documentation"] = tuple(([" ".join(args)] if args else []) + [s for _, s in body])


def _parse_units(meta, args, body, path, n):
    _no_args(":units", args, path, n)
    units = meta["asf_units"]
    given = set()
    for ln, s in body:
        toks = s.split()
        key = toks[0].lower()
        if key not in DEFAULT_UNITS:
            raise MocapError(f"unknown unit {toks[0]!r} (known: {', '.join(DEFAULT_UNITS)})",
                             path, ln)
        if key in given:
            raise MocapError(f"unit {key!r} given twice", path, ln)
        given.add(key)
        if len(toks) != 2:
            raise MocapError(f"unit {key!r} needs one value", path, ln)
        if key == "angle":
            if toks[1].lower() not in ANGLE_UNITS:
                raise MocapError(f"angle unit must be deg or rad, not {toks[1]!r}", path, ln)
            units[key] = toks[1].lower()
        else:
            value = number(toks[1], path, ln, f"unit {key}")
            if value <= 0:
                raise MocapError(f"unit {key} must be positive, not {toks[1]}", path, ln)
            units[key] = value


def _parse_root(meta, args, body, path, n):
    _no_args(":root", args, path, n)
    root: dict = {}
    for ln, s in body:
        toks = s.split()
        key = toks[0].lower()
        if key in root:
            raise MocapError(f"root {key!r} given twice", path, ln)
        if key == "order":
            order = [t.upper() for t in toks[1:]]
            for t in order:
                if t not in ROOT_CHANNELS:
                    raise MocapError(f"root order: unknown channel {t!r} (known: "
                                     f"{' '.join(ROOT_CHANNELS)})", path, ln)
            if len(set(order)) != len(order):
                raise MocapError("root order names a channel twice", path, ln)
            root[key] = tuple(order)
        elif key == "axis":
            if len(toks) != 2:
                raise MocapError("root axis needs one axis order such as XYZ", path, ln)
            root[key] = _order(toks[1], path, ln, "root axis")
        elif key in ("position", "orientation"):
            root[key] = tuple(_numbers(toks[1:], 3, path, ln, f"root {key}"))
        else:
            raise MocapError(f"unknown root keyword {toks[0]!r} (known: order, axis, "
                             "position, orientation)", path, ln)
        root[key + "_line"] = ln
    for key in ("order", "axis", "position", "orientation"):
        if key not in root:
            raise MocapError(f":root has no {key!r} line", path, n)
    meta["root"] = {k: v for k, v in root.items() if not k.endswith("_line")}


def _parse_bonedata(meta, args, body, path, n):
    _no_args(":bonedata", args, path, n)
    bones: list[dict] = []
    names: dict[str, int] = {}
    ids: dict[int, int] = {}
    bone = None
    limits_open = False
    for ln, s in body:
        toks = s.split()
        key = toks[0].lower()
        if bone is None:
            if key != "begin" or len(toks) != 1:
                raise MocapError(f"expected 'begin' of a bone, found {toks[0]!r}", path, ln)
            bone, start, limits_open = {"_lines": {}}, ln, False
            continue
        if key == "end" and len(toks) == 1:
            _finish_bone(bone, start, ln, path, meta["asf_units"]["angle"])
            if bone["name"] in names:
                raise MocapError(f"bone name {bone['name']!r} used twice (first on line "
                                 f"{names[bone['name']]})", path, bone["_lines"]["name"])
            if bone["id"] in ids:
                raise MocapError(f"bone id {bone['id']} used twice (first on line "
                                 f"{ids[bone['id']]})", path, bone["_lines"]["id"])
            names[bone["name"]] = bone["_lines"]["name"]
            ids[bone["id"]] = bone["_lines"]["id"]
            bones.append(bone)
            bone = None
            continue
        if s.startswith("(") and limits_open:
            bone["limits"].extend(_limit_pairs(s, path, ln))
            continue
        limits_open = False
        if key not in _BONE_KEY_SET:
            raise MocapError(f"unknown bone keyword {toks[0]!r} (known: {', '.join(BONE_KEYS)})",
                             path, ln)
        if key in bone:
            raise MocapError(f"bone keyword {key!r} given twice in one bone", path, ln)
        bone["_lines"][key] = ln
        vals = toks[1:]
        if key == "id":
            if len(vals) != 1 or not (vals[0].isascii() and vals[0].isdigit()):
                raise MocapError("bone id must be one non-negative integer", path, ln)
            bone[key] = whole_number(vals[0], path, ln, "bone id")
        elif key == "name":
            if len(vals) != 1:
                raise MocapError("bone name must be one word", path, ln)
            if vals[0] == ROOT_NAME:
                raise MocapError(f"a bone may not be called {ROOT_NAME!r}", path, ln)
            bone[key] = vals[0]
        elif key == "direction":
            bone[key] = tuple(_numbers(vals, 3, path, ln, "bone direction"))
        elif key in ("length", "bodymass", "cofmass"):
            (value,) = _numbers(vals, 1, path, ln, f"bone {key}")
            if value < 0:
                raise MocapError(f"bone {key} may not be negative ({vals[0]})", path, ln)
            bone[key] = value
        elif key == "axis":
            if len(vals) != 4:
                raise MocapError("bone axis needs three angles and an order such as XYZ",
                                 path, ln)
            bone[key] = tuple(_numbers(vals[:3], 3, path, ln, "bone axis"))
            bone["axis_order"] = _order(vals[3], path, ln, "bone axis")
        elif key == "dof":
            bone[key] = _dofs(vals, path, ln)
        elif key == "limits":
            bone[key] = _limit_pairs(" ".join(vals), path, ln)
            limits_open = True
    if bone is not None:
        raise MocapError("bone block has no 'end' (truncated file?)", path, start)
    meta["bones"] = tuple(bones)


def _dofs(vals, path, ln) -> tuple[str, ...]:
    if not vals:
        raise MocapError("dof line names no degree of freedom", path, ln)
    dofs = tuple(v.lower() for v in vals)
    for d in dofs:
        if d in UNSUPPORTED_DOFS:
            raise MocapError(f"dof {d!r} (bone {UNSUPPORTED_DOFS[d]}) is not supported: only "
                             "rotations rx ry rz", path, ln)
        if d not in BONE_DOFS:
            raise MocapError(f"unknown dof {d!r} (known: {' '.join(BONE_DOFS)})", path, ln)
    if len(set(dofs)) != len(dofs):
        raise MocapError("dof line names a degree of freedom twice", path, ln)
    return dofs


def _limit_pairs(text: str, path, ln) -> list[tuple[float, float]]:
    """``(lo hi) (lo hi) ...`` -> pairs; infinite limits allowed, NaN and lo > hi refused."""
    toks = text.replace("(", " ( ").replace(")", " ) ").split()
    if len(toks) % 4 or not toks:
        raise MocapError("limits must be pairs '(low high)'", path, ln)
    pairs = []
    for k in range(0, len(toks), 4):
        a, lo, hi, b = toks[k:k + 4]
        if a != "(" or b != ")":
            raise MocapError("limits must be pairs '(low high)'", path, ln)
        lo_v = number(lo, path, ln, "limit", allow_inf=True)
        hi_v = number(hi, path, ln, "limit", allow_inf=True)
        if lo_v > hi_v:
            raise MocapError(f"limit ({lo} {hi}): low is above high", path, ln)
        pairs.append((lo_v, hi_v))
    return pairs


def _finish_bone(bone: dict, start: int, end: int, path, angle_unit: str) -> None:
    for key in REQUIRED_BONE_KEYS:
        if key not in bone:
            what = f" {bone['name']!r}" if "name" in bone else ""
            raise MocapError(f"bone{what} has no {key!r} line", path, start)
    dofs = bone.setdefault("dof", ())
    if "limits" in bone:
        if len(bone["limits"]) != len(dofs):
            raise MocapError(f"bone {bone['name']!r}: {len(bone['limits'])} limits for "
                             f"{len(dofs)} dofs", path, bone["_lines"]["limits"])
        bone["limits"] = tuple(bone["limits"])


def _parse_hierarchy(meta, args, body, path, n):
    _no_args(":hierarchy", args, path, n)
    if not body or body[0][1].lower() != "begin":
        raise MocapError("the hierarchy must start with 'begin'", path,
                         body[0][0] if body else n)
    if len(body) < 2 or body[-1][1].lower() != "end":
        raise MocapError("the hierarchy has no 'end' (truncated file?)", path, body[-1][0])
    rows = []
    for ln, s in body[1:-1]:
        toks = s.split()
        if toks[0].lower() in ("begin", "end"):
            raise MocapError(f"unexpected {toks[0]!r} inside the hierarchy", path, ln)
        if len(toks) < 2:
            raise MocapError(f"hierarchy line names no child of {toks[0]!r}", path, ln)
        rows.append((ln, tuple(toks)))
    meta["hierarchy"] = tuple(r for _, r in rows)
    meta["_hierarchy_lines"] = tuple(ln for ln, _ in rows)


def _check_hierarchy(meta: dict, path) -> None:
    """Every name known, one parent each, no cycle, every bone reachable from the root."""
    bones = {b["name"]: b for b in meta["bones"]}
    parent: dict[str, str] = {}
    where: dict[str, int] = {}
    for ln, row in zip(meta.pop("_hierarchy_lines"), meta["hierarchy"]):
        p, kids = row[0], row[1:]
        if p != ROOT_NAME and p not in bones:
            raise MocapError(f"hierarchy names unknown bone {p!r}", path, ln)
        for c in kids:
            if c == ROOT_NAME:
                raise MocapError(f"{ROOT_NAME!r} cannot be a child (of {p!r})", path, ln)
            if c not in bones:
                raise MocapError(f"hierarchy names unknown bone {c!r}", path, ln)
            if c in parent:
                raise MocapError(f"bone {c!r} has two parents ({parent[c]!r} on line "
                                 f"{where[c]} and {p!r})", path, ln)
            if c == p:
                raise MocapError(f"bone {c!r} is its own parent", path, ln)
            parent[c], where[c] = p, ln
    reachable = {ROOT_NAME}          # bones known to lead to the root: each walked once
    for b in meta["bones"]:
        name = b["name"]
        if name not in parent:
            raise MocapError(f"bone {name!r} is not in the hierarchy (not reachable from "
                             f"{ROOT_NAME})", path, b["_lines"]["name"])
        chain, on_chain, node = [name], {name}, parent[name]
        while node not in reachable:
            if node in on_chain:
                loop = " -> ".join(chain[chain.index(node):] + [node])
                raise MocapError(f"hierarchy cycle {loop} (not reachable from {ROOT_NAME})",
                                 path, where[name])
            if node not in parent:
                raise MocapError(f"bone {name!r} is not reachable from {ROOT_NAME}: its "
                                 f"ancestor {node!r} has no parent", path, where[name])
            chain.append(node)
            on_chain.add(node)
            node = parent[node]
        reachable.update(chain)
    for b in meta["bones"]:
        b.pop("_lines", None)


_SECTION_PARSERS = {
    ":version": _parse_version, ":name": _parse_name, ":units": _parse_units,
    ":documentation": _parse_documentation, ":root": _parse_root, ":bonedata": _parse_bonedata,
    ":hierarchy": _parse_hierarchy,
}


# -- building the Skeleton ----------------------------------------------------------------------
def joint_order(meta: dict) -> list[str]:
    """Bone names depth-first from the root, children in hierarchy order (root excluded)."""
    children: dict[str, list[str]] = {}
    for row in meta["hierarchy"]:
        children.setdefault(row[0], []).extend(row[1:])
    out, stack = [], list(reversed(children.get(ROOT_NAME, [])))
    while stack:
        name = stack.pop()
        out.append(name)
        stack.extend(reversed(children.get(name, [])))
    return out


def skeleton_from_meta(meta: dict, path: str | None = None) -> Skeleton:
    """The :class:`Skeleton` of parsed ASF data (see the module docstring for the mapping)."""
    unit = meta["asf_units"]["angle"]
    root = meta["root"]
    bones = {b["name"]: b for b in meta["bones"]}
    order = joint_order(meta)
    index = {ROOT_NAME: 0, **{name: k + 1 for k, name in enumerate(order)}}
    parent_of = {c: row[0] for row in meta["hierarchy"] for c in row[1:]}
    has_children = {row[0] for row in meta["hierarchy"]}

    axes = rotations([root["axis"]] + [bones[name]["axis_order"] for name in order],
                     [root["orientation"]] + [bones[name]["axis"] for name in order], unit)
    channels: list[Channel] = []
    root_cols = []
    for t in root["order"]:
        root_cols.append(len(channels))
        channels.append(Channel(0, "position" if t[0] == "T" else "rotation", t[1].lower()))
    joints = [Joint(ROOT_NAME, -1, np.asarray(root["position"], dtype=np.float64),
                    channels=root_cols,
                    euler="".join(t[1].lower() for t in root["order"] if t[0] == "R"),
                    axis=axes[0])]
    for k, name in enumerate(order, 1):
        b = bones[name]
        cols = []
        for d in b["dof"]:
            cols.append(len(channels))
            channels.append(Channel(k, "rotation", d[1]))
        p = parent_of[name]
        offset = np.zeros(3) if p == ROOT_NAME else bone_vector(bones[p])
        joints.append(Joint(name, index[p], offset, channels=cols,
                            euler="".join(d[1] for d in b["dof"]), axis=axes[k],
                            end_site=None if name in has_children else bone_vector(b)))
    meta = dict(meta)
    if path is not None:
        meta["asf_path"] = str(path)
    return Skeleton(tuple(joints), tuple(channels), angle_unit=unit, source_format="asf",
                    meta=meta)


def bone_vector(bone: dict) -> np.ndarray:
    """(3,) ``direction * length`` of a bone, in the global rest frame (length units)."""
    return np.asarray(bone["direction"], dtype=np.float64) * bone["length"]


# -- writing ------------------------------------------------------------------------------------
def _limit(x: float) -> str:
    return ("-inf" if x < 0 else "inf") if np.isinf(x) else fmt(x)


def write_asf(skeleton: Skeleton) -> str:
    """ASF text (LF) of a skeleton read by :func:`read_asf` (from its ``meta``)."""
    meta = skeleton.meta
    if skeleton.source_format != "asf" or "bones" not in meta:
        raise MocapError("an ASF can only be written for a skeleton read from an ASF")
    out = list(meta.get("asf_header", ()))
    if "asf_version" in meta:
        out.append(f":version {meta['asf_version']}")
    if "asf_name" in meta:
        out.append(f":name {meta['asf_name']}")
    u = meta["asf_units"]
    out += [":units", f"  mass {fmt(u['mass'])}", f"  length {fmt(u['length'])}",
            f"  angle {u['angle']}"]
    if "asf_documentation" in meta:
        out += [":documentation"] + [f"  {s}" for s in meta["asf_documentation"]]
    r = meta["root"]
    out += [":root", f"  order {' '.join(r['order'])}", f"  axis {r['axis']}",
            f"  position {' '.join(map(fmt, r['position']))}",
            f"  orientation {' '.join(map(fmt, r['orientation']))}", ":bonedata"]
    for b in meta["bones"]:
        out += ["  begin", f"    id {b['id']}", f"    name {b['name']}",
                f"    direction {' '.join(map(fmt, b['direction']))}",
                f"    length {fmt(b['length'])}",
                f"    axis {' '.join(map(fmt, b['axis']))} {b['axis_order']}"]
        for key in ("bodymass", "cofmass"):
            if key in b:
                out.append(f"    {key} {fmt(b[key])}")
        if b["dof"]:
            out.append(f"    dof {' '.join(b['dof'])}")
        for k, (lo, hi) in enumerate(b.get("limits", ())):
            out.append(f"    {'limits' if k == 0 else '      '} ({_limit(lo)} {_limit(hi)})")
        out.append("  end")
    out += [":hierarchy", "  begin"] + [f"    {' '.join(row)}" for row in meta["hierarchy"]]
    out += ["  end", ""]
    return "\n".join(out)
