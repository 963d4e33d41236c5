"""Where the benchmarks find their data, and how they write their results.

    ROOT       the repository (Path)
    SHARED     the shared data folder: $MOCAPGEO_SHARED/data, else ../shared/data beside ROOT
    SUBJECT16  SHARED/cmu/subject16 (all 58 motions of CMU subject 16)
    SAMPLES    ROOT/data/samples (the few CMU files shipped with the project)
    LABELS     ROOT/data/labels (subject 16's label files)
    append_lines(path, lines)
    publish(text, results, write)

Scripts in ``bench/`` import it directly; ``studies/`` scripts put ``bench/`` on
``sys.path`` first.
"""

from __future__ import annotations

import os
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SHARED = Path(os.environ.get("MOCAPGEO_SHARED", ROOT.parent / "shared")) / "data"
SUBJECT16 = SHARED / "cmu" / "subject16"
SAMPLES = ROOT / "data" / "samples"
LABELS = ROOT / "data" / "labels"


def append_lines(path, lines) -> None:
    """Append ``lines`` (strings), one per line, to the text file at ``path``."""
    with open(path, "a", encoding="utf-8") as fh:
        fh.write("\n".join(lines) + "\n")


def publish(text: str, results: Path, write: bool) -> None:
    """Print a bench's page ``text``; with ``write`` (``--results``) also put it in the file
    ``results`` (its folder made if needed)."""
    print(text)
    if write:
        results.parent.mkdir(parents=True, exist_ok=True)
        results.write_text(text, encoding="utf-8")
