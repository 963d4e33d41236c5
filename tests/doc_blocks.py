"""Run the examples of the README and of the pages in docs/: each ```console block's
``$ command`` lines (what they print, on stdout and stderr, follows them) and each ```python
block (what it prints is the ```text block right after it, if any), in a scratch copy of the
project's ``data/`` with the shared data set linked beside it as ``../shared``.

    python tests/doc_blocks.py [PAGE...]           check: exit 1 and a diff when an output differs
    python tests/doc_blocks.py --write [PAGE...]   refresh the outputs of the pages in place

Without PAGE, every page that has a ```console or ```python block.  Other blocks are shown, not
run (a scheduler address, an install step).  The installed ``mocapgeo`` beside this interpreter
is the one run.  Outputs are compared after :func:`normalise` (timings and the first-run
compile notice vary from run to run).
"""

from __future__ import annotations

import difflib
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"
#: the shared real data set (its ``data/`` folder is what the pages call ``../shared/data``)
SHARED = Path(os.environ.get("MOCAPGEO_SHARED", ROOT.parent / "shared"))
FENCE = re.compile(r"^```(\w*)\s*$")
#: the fences whose blocks are run
RUN = ("console", "python")
#: seconds a command may take (the first run compiles kernels)
TIMEOUT_S = 900


def blocks(text: str) -> list[tuple[str, int, int]]:
    """(language, first line, end line) of each fenced block's body (0-based, end exclusive)."""
    lines = text.split("\n")
    out, i = [], 0
    while i < len(lines):
        m = FENCE.match(lines[i])
        if m:
            j = i + 1
            while j < len(lines) and not lines[j].startswith("```"):
                j += 1
            out.append((m.group(1), i + 1, j))
            i = j + 1
        else:
            i += 1
    return out


#: significant digits compared of a long decimal (the last bits of the alignment kernels
#: may differ between CPUs of different vector width)
DIGITS = 6
#: a number this close to zero is compared as zero (round-off at a closed seam)
ROUND_OFF = 1e-9


def _number(m: re.Match) -> str:
    x = float(m.group())
    return "0" if abs(x) < ROUND_OFF else f"{x:.{DIGITS}g}"


def normalise(text: str) -> str:
    """What is compared: timings as 'N s', long decimals to DIGITS digits, round-off as 0,
    without the first-run compile notice."""
    lines = [ln for ln in text.split("\n") if "compiling kernels (first run only" not in ln]
    text = re.sub(r"\bin \d+(\.\d+)? s\b", "in N s", "\n".join(lines))
    text = re.sub(r"-?\d+\.\d{7,}|-?\d+(\.\d+)?e-\d+", _number, text)
    return text.rstrip("\n")


def _env(bin_dir: str) -> dict:
    return dict(os.environ, NO_COLOR="1", COLUMNS="100",
                PATH=bin_dir + os.pathsep + os.environ.get("PATH", ""))


def pages() -> list[Path]:
    """The README and the docs pages that hold a block to run."""
    out = [README, *sorted((ROOT / "docs").rglob("*.md"))]
    return [p for p in out if any(lang in RUN for lang, _, _ in blocks(p.read_text()))]


def needs_shared(text: str) -> bool:
    """Whether a page's runnable blocks use the shared data set."""
    lines = text.split("\n")
    return any("../shared" in "\n".join(lines[s:e]) for lang, s, e in blocks(text) if lang in RUN)


def commands(body: list[str]) -> list[list[str]]:
    """The lines of each ``$ command`` of a console block, with its ``\\`` continuation lines."""
    out: list[list[str]] = []
    for i, ln in enumerate(body):
        if ln.startswith("$ "):
            out.append([ln])
            while out[-1][-1].endswith("\\") and i + len(out[-1]) < len(body):
                out[-1].append(body[i + len(out[-1])])
    return out


def _run(args: list[str], cwd: Path, bin_dir: str) -> subprocess.CompletedProcess:
    return subprocess.run(args, cwd=cwd, capture_output=True, text=True, env=_env(bin_dir),
                          timeout=TIMEOUT_S, check=False)


def run_page(text: str) -> tuple[str, list[str]]:
    """(page text with fresh outputs, problems: commands that failed)."""
    lines = text.split("\n")
    problems: list[str] = []
    bin_dir = str(Path(sys.executable).parent)
    with tempfile.TemporaryDirectory(prefix="mocapgeo-docs-") as scratch:
        work = Path(scratch) / "project"
        shutil.copytree(ROOT / "data", work / "data")
        os.makedirs(work / "out")
        if SHARED.is_dir():
            os.symlink(SHARED.resolve(), Path(scratch) / "shared")
        new: list[str] = []
        done = 0
        printed = None  # the output of a python block, for the ```text block right after it
        for lang, start, end in blocks(text):
            new.extend(lines[done:start])
            body = lines[start:end]
            if lang == "console":
                for shown in commands(body):
                    cmd = "\n".join(shown)[2:]
                    p = _run(["bash", "-c", "{ " + cmd + "\n} 2>&1"], work, bin_dir)
                    if p.returncode != 0:
                        problems.append(f"exit {p.returncode}: {cmd}\n{p.stdout}{p.stderr}")
                    new.extend(shown)
                    out = p.stdout.replace(f"{work}/", "")
                    new.extend(ln for ln in out.rstrip("\n").split("\n") if out)
            elif lang == "text" and printed is not None and start == done + 2:
                new.extend(printed)
            else:
                new.extend(body)
            printed = None
            if lang == "python":
                p = _run([sys.executable, "-c", "\n".join(body)], work, bin_dir)
                if p.returncode != 0:
                    problems.append(f"python block at line {start}: {p.stderr}")
                printed = p.stdout.rstrip("\n").split("\n") if p.stdout else []
            done = end
        new.extend(lines[done:])
    return "\n".join(new), problems


def main(argv: list[str]) -> int:
    write = "--write" in argv
    chosen = [Path(a).resolve() for a in argv if a != "--write"] or pages()
    status = 0
    for page in chosen:
        text = page.read_text()
        fresh, problems = run_page(text)
        for p in problems:
            sys.stderr.write(f"{page.relative_to(ROOT)}: {p}\n")
        status |= bool(problems)
        if write:
            if fresh != text:
                page.write_text(fresh)
        elif normalise(fresh) != normalise(text):
            name = str(page.relative_to(ROOT))
            sys.stdout.writelines(difflib.unified_diff(
                normalise(text).splitlines(True), normalise(fresh).splitlines(True),
                name, f"{name} (run now)"))
            status = 1
    return status


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
