"""Ground-truth labels of motions: the ``name<TAB>label`` TSV.

    read_labels(text, path)              {name: label} from a labels TSV
    write_labels(mapping)                the TSV text (header ``name<TAB>label``, sorted names)
    match_labels(names, mapping, path)   one label per motion name (matched by name or stem)

Labels TSV: one ``name<TAB>label`` per line; an optional first line ``name<TAB>label``;
blank lines and lines starting with ``#`` are ignored. A name is a motion's file name with or
without its extension (``16_01`` or ``16_01.amc``).
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence

from mocapgeo.errors import MocapError

HEADER = ("name", "label")


def read_labels(text: str, path: str | None = None) -> dict[str, str]:
    """{name: label} from the text of a labels TSV (MocapError ``path:line`` if malformed)."""
    out: dict[str, str] = {}
    first = True
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        fields = [f.strip() for f in raw.rstrip("\r\n").split("\t")]
        if first and tuple(f.lower() for f in fields[:2]) == HEADER:
            first = False
            continue
        first = False
        if len(fields) < 2 or not fields[0] or not fields[1]:
            raise MocapError("expected 'name<TAB>label'", path, number)
        if len(fields) > 2 and any(fields[2:]):
            raise MocapError(f"expected 2 tab-separated fields, found {len(fields)}", path, number)
        name, label = fields[0], fields[1]
        if name in out:
            raise MocapError(f"{name!r} is labelled twice", path, number)
        out[name] = label
    if not out:
        raise MocapError("no labels in the file", path)
    return out


def write_labels(mapping: Mapping[str, str], comment: str | None = None) -> str:
    """TSV text of ``mapping``: an optional ``# comment`` line, the header line, then
    ``name<TAB>label`` lines in name order."""
    lines = [] if comment is None else [f"# {line}" for line in comment.splitlines()]
    lines.append("\t".join(HEADER))
    for name in sorted(mapping):
        label = mapping[name]
        if "\t" in name or "\n" in name or "\t" in label or "\n" in label:
            raise ValueError(f"a name or label holds a tab or newline: {name!r} -> {label!r}")
        lines.append(f"{name}\t{label}")
    return "\n".join(lines) + "\n"


def _keys(name: str) -> list[str]:
    """Ways a motion name may appear in a labels file: as is, its base name, its stem."""
    base = os.path.basename(name)
    stem = os.path.splitext(base)[0]
    return list(dict.fromkeys([name, base, stem]))


def match_labels(names: Sequence[str], mapping: Mapping[str, str],
                 path: str | None = None) -> list[str]:
    """The label of each name (tried as is, as base name, as stem; also the file's names
    without extension). MocapError naming the first unlabelled motions if any is missing."""
    by_key: dict[str, str] = {}
    for key, label in mapping.items():
        for k in _keys(key):
            by_key.setdefault(k, label)
    out, missing = [], []
    for name in names:
        label = next((by_key[k] for k in _keys(str(name)) if k in by_key), None)
        if label is None:
            missing.append(str(name))
        out.append(label)
    if missing:
        shown = ", ".join(missing[:5]) + (f" and {len(missing) - 5} more" if len(missing) > 5
                                         else "")
        raise MocapError(f"no label for {len(missing)} of {len(names)} motions: {shown}", path)
    return out
