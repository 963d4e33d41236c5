"""The README is a short guide whose examples are real: its commands run on the samples and
print what it shows; and no file of the project speaks of its development history."""

from __future__ import annotations

import re
import shutil
import subprocess

import pytest
import readme_blocks
from conftest import ROOT

#: the README's size limit (bytes)
README_MAX_BYTES = 12 * 1024
#: development-history notes, which project files must not hold
HISTORY = r"session[ -][0-9]|issue #?[0-9]|the issue'?s?\b|was [0-9.]+ before|previous(ly)? version"


def test_the_readme_is_short():
    assert len((ROOT / "README.md").read_bytes()) <= README_MAX_BYTES


def test_the_readme_links_exist():
    text = (ROOT / "README.md").read_text()
    for target in re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", text):
        if not target.startswith("http"):
            assert (ROOT / target).exists(), target


@pytest.mark.slow
def test_the_readme_commands_print_what_it_shows():
    text = (ROOT / "README.md").read_text()
    fresh, problems = readme_blocks.run_readme(text)
    assert not problems, problems
    assert readme_blocks.normalise(fresh) == readme_blocks.normalise(text), (
        "README outputs are out of date: run make readme")


@pytest.mark.skipif(shutil.which("git") is None or not (ROOT / ".git").exists(),
                    reason="not a git checkout (the check reads the tracked files)")
def test_no_development_history_in_the_project():
    p = subprocess.run(["git", "-C", str(ROOT), "grep", "-nIiE", HISTORY, "--", ".",
                        ":!tests/test_readme.py"], capture_output=True, text=True, check=False)
    assert p.stdout == "", p.stdout
