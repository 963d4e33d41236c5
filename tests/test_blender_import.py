"""The shipped Blender import script outside Blender: its path, its arguments, its refusal to
run without Blender (the import itself is tested in a real Blender, tests/test_blender.py)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from mocapgeo import blender_import


def test_path_names_the_shipped_script(tmp_path):
    # from a scratch folder: the module imported here, not a source tree in the current one
    out = subprocess.run([sys.executable, "-m", "mocapgeo.blender_import", "--path"],
                         capture_output=True, text=True, check=True, cwd=tmp_path).stdout.strip()
    assert Path(out) == Path(blender_import.__file__).resolve()
    assert Path(out).is_file()


def test_arguments_after_the_double_dash():
    argv = ["blender", "-b", "--python", "x.py", "--", "a.bvh", "--cyclic", "b.bvh",
            "--save", "s.blend", "--summary", "s.json"]
    assert blender_import._arguments(argv) == (["a.bvh", "b.bvh"], True, "s.blend", "s.json")
    assert blender_import._arguments(["blender"]) == ([], False, None, None)


def test_without_blender_it_says_how_to_run_it():
    r = subprocess.run([sys.executable, "-m", "mocapgeo.blender_import"], capture_output=True,
                       text=True, check=False)
    assert r.returncode == 2 and "blender --python" in r.stderr
