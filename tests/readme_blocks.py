"""Run the README's examples: each ```console block's ``$ command`` lines (their output follows
them) and each ```python block, on a copy of data/samples in a scratch folder.

    python tests/readme_blocks.py           check: exit 1 and a diff when an output differs
    python tests/readme_blocks.py --write   refresh the outputs in README.md in place

The installed ``mocapgeo`` beside this interpreter is the one run.  Outputs are compared after
:func:`normalise` (timings and the first-run compile notice vary from run to run).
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
FENCE = re.compile(r"^```(\w*)\s*$")
#: seconds a README command may take (the first run compiles kernels)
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


def run_readme(text: str) -> tuple[str, list[str]]:
    """(README text with fresh outputs, problems: commands that failed)."""
    lines = text.split("\n")
    problems: list[str] = []
    bin_dir = str(Path(sys.executable).parent)
    with tempfile.TemporaryDirectory(prefix="mocapgeo-readme-") as work:
        shutil.copytree(ROOT / "data" / "samples", Path(work) / "data" / "samples")
        os.makedirs(Path(work) / "out")
        new: list[str] = []
        done = 0
        for lang, start, end in blocks(text):
            new.extend(lines[done:start])
            body = lines[start:end]
            if lang == "console":
                for cmd in (ln[2:] for ln in body if ln.startswith("$ ")):
                    p = subprocess.run(["bash", "-c", cmd + " 2>&1"], cwd=work,
                                       capture_output=True, text=True, env=_env(bin_dir),
                                       timeout=TIMEOUT_S, check=False)
                    if p.returncode != 0:
                        problems.append(f"exit {p.returncode}: {cmd}\n{p.stdout}{p.stderr}")
                    new.append("$ " + cmd)
                    new.extend(ln for ln in p.stdout.rstrip("\n").split("\n") if p.stdout)
            else:
                if lang == "python":
                    p = subprocess.run([sys.executable, "-c", "\n".join(body)], cwd=work,
                                       capture_output=True, text=True, env=_env(bin_dir),
                                       timeout=TIMEOUT_S, check=False)
                    if p.returncode != 0:
                        problems.append(f"python block at line {start}: {p.stderr}")
                new.extend(body)
            done = end
        new.extend(lines[done:])
    return "\n".join(new), problems


def main(argv: list[str]) -> int:
    text = README.read_text()
    fresh, problems = run_readme(text)
    for p in problems:
        sys.stderr.write(p + "\n")
    if "--write" in argv:
        if fresh != text:
            README.write_text(fresh)
        return 1 if problems else 0
    if normalise(fresh) != normalise(text):
        sys.stdout.writelines(difflib.unified_diff(
            normalise(text).splitlines(True), normalise(fresh).splitlines(True),
            "README.md", "README.md (run now)"))
        return 1
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
