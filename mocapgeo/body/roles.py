"""Joints recognized by role: which joint of a rig is the pelvis, the left knee, the right wrist.

    ROLES                                   the 18 role names, body order
    REQUIRED                                the roles a body must have to be compared or retargeted
    read_joint_map(text, path) -> JointMap  a ``joint<TAB>role`` TSV (``--joint-map FILE``)
    find_roles(skeleton, joint_map) -> RoleMap   role -> joint index, found by name
    RoleMap.require(roles, path)            MocapError naming the roles that are missing

A role names a point of the body: the joint where the bone *starts* (``left_hip`` is where the
thigh turns, ``left_knee`` where the shin does, ``left_wrist`` the hand's joint).  ``spine``
is the chest: the spine joint the neck hangs from (the head's, without a neck).  Names are
read in the schemes users meet:

=============================  ===========  ==========  =======  =======  ==========  =========
scheme                         hip          knee        ankle    toe      shoulder    elbow
=============================  ===========  ==========  =======  =======  ==========  =========
CMU ASF, its BVH conversions   lfemur       ltibia      lfoot    ltoes    lhumerus    lradius
Mixamo, ``LeftUpLeg`` family   LeftUpLeg    LeftLeg     LeftFoot LeftToe  LeftArm     LeftForeArm
Biovision                      LeftHip      LeftKnee    LeftAnkle         LeftShoulder LeftElbow
3ds Max Biped                  Bip01 L Thigh  .. L Calf   .. L Foot .. L Toe0 .. L UpperArm .. L Forearm
=============================  ===========  ==========  =======  =======  ==========  =========

(``LeftUpArm / LeftLowArm``, ``thigh_l / calf_l / upperarm_l`` and ``Thigh.L`` work too;
a namespace ``xxx:`` or a ``Bip01`` prefix is ignored).  Where a rig has several candidates
the more specific word wins (``LeftArm`` over Mixamo's clavicle ``LeftShoulder``, ``lwrist``
over ``lhand``), and of equal words the one nearest the root.  A joint map overrides the names:
its joints get its roles, the other roles are still found by name.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType

from mocapgeo.errors import MocapError

#: the body's unsided roles
CENTRE = ("pelvis", "spine", "neck", "head")
#: the sided parts, each as ``left_<part>`` and ``right_<part>``
PARTS = ("hip", "knee", "ankle", "toe", "shoulder", "elbow", "wrist")
SIDES = ("left", "right")
ROLES = CENTRE + tuple(f"{s}_{p}" for p in PARTS for s in SIDES)
#: roles without which a motion is not compared across rigs, blended or retargeted: the neck
#: and the toes are missing from many rigs (Biovision has no toes, some rigs no neck)
OPTIONAL = ("neck", "left_toe", "right_toe")
REQUIRED = tuple(r for r in ROLES if r not in OPTIONAL)

#: words naming each part or centre role (lower case, separators removed), best first
WORDS: Mapping[str, tuple[str, ...]] = MappingProxyType({
    "pelvis": ("pelvis", "hips", "hip", "root"),
    "spine": ("thorax", "chest2", "chest", "spine2", "spine1", "spine", "upperback",
              "lowerback", "spine3", "spine03", "spine02", "spine01", "torso"),
    "neck": ("neck", "lowerneck", "neck1", "neck01", "upperneck"),
    "head": ("head",),
    "hip": ("femur", "upleg", "upperleg", "thigh", "uleg", "hip"),
    "knee": ("tibia", "knee", "lowleg", "lowerleg", "calf", "shin", "lleg", "leg"),
    "ankle": ("ankle", "foot"),
    "toe": ("toes", "toebase", "toe0", "toe", "ball"),
    "shoulder": ("humerus", "uparm", "upperarm", "arm", "shoulder"),
    "elbow": ("radius", "elbow", "forearm", "lowarm", "lowerarm"),
    "wrist": ("wrist", "hand"),
})
#: leading words dropped before reading a name (3ds Max Biped's ``Bip01``, ``Bip001``)
PREFIX = re.compile(r"^bip0*1[\s_]*")
#: how a side is written: a leading ``left``/``l`` or a trailing ``_l``/``.l``/`` l``/``left``
SIDE_FORMS = (
    (re.compile(r"^left[\s_.]*(.+)$"), "left"), (re.compile(r"^right[\s_.]*(.+)$"), "right"),
    (re.compile(r"^(.+?)[\s_.]*left$"), "left"), (re.compile(r"^(.+?)[\s_.]*right$"), "right"),
    (re.compile(r"^l[\s_.]*(.+)$"), "left"), (re.compile(r"^r[\s_.]*(.+)$"), "right"),
    (re.compile(r"^(.+?)[\s_.]+l$"), "left"), (re.compile(r"^(.+?)[\s_.]+r$"), "right"),
)
JOINT_MAP_HEADER = ("joint", "role")


def _plain(name: str) -> str:
    """Lower case, namespace (``mixamorig:``) and Biped prefix dropped, separators kept."""
    base = re.split(r"[:|]", name)[-1].strip().lower()
    return PREFIX.sub("", base)


def _squash(text: str) -> str:
    return re.sub(r"[\s_.\-]+", "", text)


def readings(name: str) -> list[tuple[str, int]]:
    """Every (role, rank) a joint name can mean; rank = position of its word in ``WORDS``
    (0 = the most specific)."""
    plain = _plain(name)
    out = []
    whole = _squash(plain)
    for role in CENTRE:
        if whole in WORDS[role]:
            out.append((role, WORDS[role].index(whole)))
    for pattern, side in SIDE_FORMS:
        m = pattern.match(plain)
        if not m:
            continue
        part = _squash(m.group(1))
        for p in PARTS:
            if part in WORDS[p]:
                out.append((f"{side}_{p}", WORDS[p].index(part)))
    return out


@dataclass(frozen=True)
class JointMap:
    """A user's ``joint<TAB>role`` table: ``pairs`` ((joint name, role), ...) in file order."""

    pairs: tuple[tuple[str, str], ...] = ()

    def __bool__(self) -> bool:
        return bool(self.pairs)


def read_joint_map(text: str, path: str | None = None) -> JointMap:
    """The joint map in ``text`` (TSV ``joint<TAB>role``; optional header; ``#`` comments).

    MocapError ``path:line`` for an unknown role, a joint given twice or a role given twice."""
    pairs: list[tuple[str, str]] = []
    joints: set[str] = set()
    roles: set[str] = set()
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        fields = [f.strip() for f in raw.split("\t")]
        if len(fields) != 2 or not all(fields):
            raise MocapError("expected 'joint<TAB>role'", path, number)
        joint, role = fields
        if not pairs and (joint.lower(), role.lower()) == JOINT_MAP_HEADER:
            continue
        if role not in ROLES:
            raise MocapError(f"unknown role {role!r} (roles: {', '.join(ROLES)})", path, number)
        if joint in joints:
            raise MocapError(f"joint {joint!r} is mapped twice", path, number)
        if role in roles:
            raise MocapError(f"role {role!r} is given twice", path, number)
        joints.add(joint)
        roles.add(role)
        pairs.append((joint, role))
    if not pairs:
        raise MocapError("the joint map maps no joint", path)
    return JointMap(tuple(pairs))


def load_joint_map(path: str | None) -> JointMap:
    """The joint map in the file at ``path`` (empty map for None)."""
    if path is None:
        return JointMap()
    from mocapgeo.io import read_text

    return read_joint_map(read_text(path), str(path))


@dataclass(frozen=True)
class RoleMap:
    """Roles found on one skeleton: ``joints`` {role: joint index}, ``names`` {role: joint name}."""

    joints: Mapping[str, int]
    names: Mapping[str, str]

    def __post_init__(self):
        object.__setattr__(self, "joints", MappingProxyType(dict(self.joints)))
        object.__setattr__(self, "names", MappingProxyType(dict(self.names)))

    def missing(self, roles: Sequence[str] = REQUIRED) -> list[str]:
        return [r for r in roles if r not in self.joints]

    def require(self, roles: Sequence[str] = REQUIRED, path: str | None = None) -> RoleMap:
        """Self, or MocapError naming the missing roles (one line)."""
        gone = self.missing(roles)
        if gone:
            raise MocapError(f"no joint found for the role(s) {', '.join(gone)} (name them "
                             "with --joint-map FILE: joint<TAB>role)", path)
        return self


def _depth(parents: Sequence[int], i: int) -> int:
    d = 0
    while parents[i] >= 0:
        i = parents[i]
        d += 1
    return d


def _ancestors(parents: Sequence[int], i: int) -> list[int]:
    out = []
    while parents[i] >= 0:
        i = parents[i]
        out.append(i)
    return out


def find_roles(skeleton, joint_map: JointMap | None = None) -> RoleMap:
    """The roles of ``skeleton``'s joints: the joint map's first, the rest by name (module
    docstring).  A sided role is kept only below the pelvis; a limb joint only below its
    limb's previous joint (the knee below the hip, the wrist below the elbow)."""
    names = skeleton.names
    parents = [j.parent for j in skeleton.joints]
    found: dict[str, int] = {}
    if joint_map:
        index = {n: i for i, n in enumerate(names)}
        for joint, role in joint_map.pairs:
            if joint in index:
                found[role] = index[joint]
    taken = set(found.values())
    candidates: dict[str, list[tuple[int, int, int]]] = {r: [] for r in ROLES}
    for i, name in enumerate(names):
        if i in taken:
            continue
        for role, rank in readings(name):
            candidates[role].append((rank, _depth(parents, i), i))
    if "pelvis" not in found:
        pelvis = min(candidates["pelvis"], default=(0, 0, 0))[2]
        found["pelvis"] = pelvis
    chain = {
        "knee": "hip", "ankle": "knee", "toe": "ankle", "elbow": "shoulder", "wrist": "elbow"}
    for part in PARTS:
        for side in SIDES:
            role = f"{side}_{part}"
            if role in found:
                continue
            above = found.get(f"{side}_{chain[part]}", found["pelvis"]) if part in chain \
                else found["pelvis"]
            ok = [c for c in candidates[role]
                  if c[2] not in found.values() and above in _ancestors(parents, c[2])]
            if ok:
                found[role] = min(ok)[2]
    for role in ("neck", "head"):
        if role not in found:
            ok = [c for c in candidates[role] if c[2] not in found.values()
                  and found["pelvis"] in _ancestors(parents, c[2])]
            if ok:
                found[role] = min(ok)[2]
    if "spine" not in found:
        top = found.get("neck", found.get("head"))
        if top is not None:
            line = _ancestors(parents, top)
            ok = [c for c in candidates["spine"] if c[2] in line and c[2] != found["pelvis"]
                  and c[2] not in found.values()]
            if ok:
                found["spine"] = min(ok)[2]
    ordered = {r: found[r] for r in ROLES if r in found}
    return RoleMap(ordered, {r: names[i] for r, i in ordered.items()})
