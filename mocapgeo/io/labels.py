"""Ground-truth labels of motions: the ``name<TAB>label`` TSV, and subject 16's labels.

    read_labels(text, path)              {name: label} from a labels TSV
    write_labels(mapping)                the TSV text (header ``name<TAB>label``, sorted names)
    match_labels(names, mapping, path)   one label per motion name (matched by name or stem)
    subject16_labels(text, path)         ({trial: coarse}, {trial: fine}) from DESCRIPTIONS.tsv

Labels TSV: one ``name<TAB>label`` per line; an optional first line ``name<TAB>label``;
blank lines and lines starting with ``#`` are ignored. A name is a motion's file name with or
without its extension (``16_01`` or ``16_01.amc``).

Subject 16 (CMU): coarse labels ``jump``, ``run`` (run and run/jog), ``walk``; fine labels
``jump`` and, for walks and runs, the gait and the path: ``walk-straight``, ``walk-veer``,
``walk-turn`` (90-degree turn), ``walk-stop`` and the same four for ``run``. Left and right
are merged. Run ``python -m mocapgeo.io.labels DESCRIPTIONS.tsv OUTDIR`` to (re)write
``OUTDIR/subject16.tsv`` and ``OUTDIR/subject16_fine.tsv``.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Mapping, Sequence

from mocapgeo.errors import MocapError
from mocapgeo.io import read_text
from mocapgeo.io.atomic import write_text

HEADER = ("name", "label")
#: first line of a DESCRIPTIONS.tsv
DESCRIPTIONS_HEADER = ("trial", "description")

#: (word in the description, path label), first match wins; else PATH_DEFAULT
PATH_WORDS = (("stop", "stop"), ("90-degree", "turn"), ("veer", "veer"))
PATH_DEFAULT = "straight"
#: first line of the generated label files
GENERATED = ("CMU subject 16, from DESCRIPTIONS.tsv by: python -m mocapgeo.io.labels "
             "DESCRIPTIONS.tsv OUTDIR")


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


def _descriptions(text: str, path: str | None) -> dict[str, str]:
    """{trial: description} of a CMU DESCRIPTIONS.tsv."""
    out: dict[str, str] = {}
    for number, raw in enumerate(text.splitlines(), start=1):
        if not raw.strip():
            continue
        fields = raw.split("\t")
        if number == 1 and tuple(f.strip().lower() for f in fields[:2]) == DESCRIPTIONS_HEADER:
            continue
        if len(fields) < 2 or not fields[0].strip():
            raise MocapError("expected 'trial<TAB>description'", path, number)
        out[fields[0].strip()] = fields[1].strip().lower()
    if not out:
        raise MocapError("no trials in the file", path)
    return out


def describe(description: str) -> tuple[str, str]:
    """(coarse, fine) labels of one CMU subject-16 description, e.g. 'run/jog, veer left'
    -> ('run', 'run-veer'); ValueError if it is not a jump, run or walk."""
    d = description.lower()
    if "jump" in d:
        return "jump", "jump"
    if "run" in d:
        gait = "run"
    elif "walk" in d:
        gait = "walk"
    else:
        raise ValueError(f"not a jump, run or walk: {description!r}")
    route = next((label for word, label in PATH_WORDS if word in d), PATH_DEFAULT)
    return gait, f"{gait}-{route}"


def subject16_labels(text: str, path: str | None = None) -> tuple[dict[str, str], dict[str, str]]:
    """({trial: coarse label}, {trial: fine label}) from the text of DESCRIPTIONS.tsv."""
    coarse, fine = {}, {}
    for trial, description in _descriptions(text, path).items():
        try:
            coarse[trial], fine[trial] = describe(description)
        except ValueError as e:
            raise MocapError(f"{trial}: {e}", path) from None
    return coarse, fine


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m mocapgeo.io.labels DESCRIPTIONS.tsv OUTDIR``: write the two label files."""
    args = list(sys.argv[1:] if argv is None else argv)
    if len(args) != 2:
        sys.stderr.write("usage: python -m mocapgeo.io.labels DESCRIPTIONS.tsv OUTDIR\n")
        return 2
    source, outdir = args
    try:
        coarse, fine = subject16_labels(read_text(source), source)
    except MocapError as e:
        sys.stderr.write(f"mocapgeo: {e}\n")
        return 1
    write_text(os.path.join(outdir, "subject16.tsv"), write_labels(coarse, GENERATED))
    write_text(os.path.join(outdir, "subject16_fine.tsv"), write_labels(fine, GENERATED))
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
