"""The README is a short guide, and its examples and those of docs/ are real: their commands
run and print what the pages show; and no file of the project speaks of its development history."""

from __future__ import annotations

import re
import shutil
import subprocess

import doc_blocks
import pytest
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
@pytest.mark.parametrize("page", doc_blocks.pages(), ids=lambda p: str(p.relative_to(ROOT)))
def test_the_pages_print_what_they_show(page):
    text = page.read_text()
    if doc_blocks.needs_shared(text) and not (doc_blocks.SHARED / "data").is_dir():
        pytest.skip(f"{page.name} runs on the shared data set, not beside the clone "
                    f"({doc_blocks.SHARED} is missing; set MOCAPGEO_SHARED)")
    fresh, problems = doc_blocks.run_page(text)
    assert not problems, problems
    assert doc_blocks.normalise(fresh) == doc_blocks.normalise(text), (
        f"{page.relative_to(ROOT)}: its outputs are out of date: run make docs")


@pytest.mark.skipif(shutil.which("git") is None or not (ROOT / ".git").exists(),
                    reason="not a git checkout (the check reads the tracked files)")
def test_no_development_history_in_the_project():
    p = subprocess.run(["git", "-C", str(ROOT), "grep", "-nIiE", HISTORY, "--", ".",
                        ":!tests/test_docs.py"], capture_output=True, text=True, check=False)
    assert p.stdout == "", p.stdout
