"""No silent waits: the first-run compile notice, plain tables and a closing line in logs."""

from __future__ import annotations

import os
import subprocess
import sys
import time

from conftest import MOCAPGEO, SAMPLES

from mocapgeo.cli.common import kernels_cached

TAKES = [SAMPLES / f"{n}.amc" for n in ("16_01", "16_15", "16_35")]
BOX = set("│┃━─┏┓┗┛╭╮╰╯")


def run(*args):
    return subprocess.run([*MOCAPGEO, *map(str, args)], capture_output=True, text=True,
                          check=False, env=dict(os.environ, NO_COLOR="1"))


def test_kernels_count_as_cached_only_with_a_fresh_index_for_each(tmp_path, monkeypatch):
    pkg = tmp_path / "kpkg"
    (pkg / "__pycache__").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    source = pkg / "_k.py"
    source.write_text("x = 1\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    tag = f"py{sys.version_info.major}{sys.version_info.minor}"
    kernels = ("a", "b")
    assert not kernels_cached("kpkg._k", kernels)               # nothing compiled yet
    (pkg / "__pycache__" / f"_k.a-3.{tag}.nbi").write_bytes(b"")
    assert not kernels_cached("kpkg._k", kernels)               # one of two
    elsewhere = tmp_path / "numba-cache" / "some" / "path"
    elsewhere.mkdir(parents=True)
    (elsewhere / f"_k.b-9.{tag}.nbi").write_bytes(b"")
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "numba-cache"))
    assert kernels_cached("kpkg._k", kernels)                   # both, in two places
    later = time.time() + 10
    os.utime(source, (later, later))                            # the source changed since
    assert not kernels_cached("kpkg._k", kernels)


def test_the_seam_table_is_plain_text_in_a_log(tmp_path):
    r = run("loopify", TAKES[1], "-o", tmp_path / "l.bvh")
    assert r.returncode == 0, r.stderr
    assert "seam:" in r.stderr and "pose gap, max (deg)" in r.stderr
    assert not BOX & set(r.stderr), r.stderr


def test_long_commands_close_with_one_line_in_a_log(tmp_path):
    r = run("distance", *TAKES, "--metric", "l2", "-o", tmp_path / "d.csv")
    assert r.returncode == 0, r.stderr
    last = r.stderr.strip().splitlines()[-1]
    assert last.startswith("mocapgeo: 3 x 3 l2 matrix in ") and last.endswith("d.csv")
    r = run("loopify", TAKES[1], TAKES[2], "-o", f"{tmp_path}/", "-q")
    assert r.returncode == 0 and r.stderr == ""                 # -q: nothing
    r = run("loopify", TAKES[1], TAKES[2], "-o", f"{tmp_path}/")
    assert r.stderr.strip().splitlines()[-1].startswith("mocapgeo: looped 2 of 2 inputs in ")
