"""Subject 16's label files: coarse and fine labels from CMU's DESCRIPTIONS.tsv.

    python studies/subject16_labels/subject16_labels.py DESCRIPTIONS.tsv OUTDIR

writes ``OUTDIR/subject16.tsv`` and ``OUTDIR/subject16_fine.tsv`` (the labels TSV of
:mod:`mocapgeo.io.labels`).  Coarse labels: ``jump``, ``run`` (run and run/jog), ``walk``; fine
labels: ``jump`` and, for walks and runs, the gait and the path: ``walk-straight``,
``walk-veer``, ``walk-turn`` (90-degree turn), ``walk-stop`` and the same four for ``run``.
Left and right are merged.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence

from mocapgeo.errors import MocapError
from mocapgeo.io import read_text
from mocapgeo.io.atomic import write_text
from mocapgeo.io.labels import write_labels

#: first line of a DESCRIPTIONS.tsv
DESCRIPTIONS_HEADER = ("trial", "description")
#: (word in the description, path label), first match wins; else PATH_DEFAULT
PATH_WORDS = (("stop", "stop"), ("90-degree", "turn"), ("veer", "veer"))
PATH_DEFAULT = "straight"
#: first line of the generated label files
GENERATED = ("CMU subject 16, from DESCRIPTIONS.tsv by: python "
             "studies/subject16_labels/subject16_labels.py DESCRIPTIONS.tsv OUTDIR")


def descriptions(text: str, path: str | None) -> dict[str, str]:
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
    for trial, description in descriptions(text, path).items():
        try:
            coarse[trial], fine[trial] = describe(description)
        except ValueError as e:
            raise MocapError(f"{trial}: {e}", path) from None
    return coarse, fine


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("descriptions", help="CMU subject 16's DESCRIPTIONS.tsv")
    parser.add_argument("outdir", help="folder for subject16.tsv and subject16_fine.tsv")
    args = parser.parse_args(argv)
    try:
        coarse, fine = subject16_labels(read_text(args.descriptions), args.descriptions)
    except MocapError as e:
        sys.stderr.write(f"mocapgeo: {e}\n")
        return 1
    write_text(os.path.join(args.outdir, "subject16.tsv"), write_labels(coarse, GENERATED))
    write_text(os.path.join(args.outdir, "subject16_fine.tsv"), write_labels(fine, GENERATED))
    return 0


if __name__ == "__main__":
    sys.exit(main())
