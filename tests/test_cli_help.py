"""Every command's --help: examples, the words of animators (the maths lives in docs/), no
placeholder text; run in-process through the group the console script runs."""

from __future__ import annotations

import re
import subprocess
import sys
import tomllib

import pytest
from click.testing import CliRunner
from conftest import MOCAPGEO, ROOT

from mocapgeo.cli.main import COMMANDS, cli

#: maths names that belong in docs/geometry.md, not in --help
MATHS = re.compile(r"C\^c|C\^1|Karcher|geodesic|eq\. ?\d|paper|Sec\. ?\d|manifold|SRV|slerp",
                   re.IGNORECASE)


def help_text(*args: str) -> str:
    r = CliRunner().invoke(cli, [*args, "--help"], prog_name="mocapgeo")
    assert r.exit_code == 0, r.output
    return r.output


def test_the_console_script_is_the_group_main_runs():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert project["project"]["scripts"] == {"mocapgeo": "mocapgeo.cli.main:main"}


@pytest.mark.parametrize("command", [None, *COMMANDS])
def test_help_has_examples_in_plain_words(command):
    text = help_text(*([command] if command else []))
    examples = text[text.index("Examples:"):].splitlines()[1:]
    runs = [ln.strip() for ln in examples if ln.strip().startswith("mocapgeo ")]
    assert 2 <= len(runs) <= 4, text
    if command:
        assert all(r.split()[1] == command or "&&" in r or r.split()[1] == "distance"
                   for r in runs), runs
    assert not MATHS.search(text), MATHS.search(text)
    assert "None" not in text and "RANGE [x<=" not in text


def test_python_m_and_the_console_script_agree():
    a = subprocess.run([sys.executable, "-m", "mocapgeo", "--help"], capture_output=True,
                       text=True, check=True).stdout
    b = subprocess.run([*MOCAPGEO, "--help"], capture_output=True, text=True, check=True).stdout
    assert a == b


def test_the_option_reference_is_generated_from_the_options():
    from mocapgeo.cli.reference import reference

    committed = (ROOT / "docs" / "options.md").read_text()
    assert committed == reference(), ("docs/options.md is out of date: run "
                                      "python -m mocapgeo.cli.reference docs/options.md")
