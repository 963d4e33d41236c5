"""``mocapgeo distance`` and ``mocapgeo index`` from the command line."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from conftest import ROOT, SAMPLES, SUBJECT16, needs_shared

from mocapgeo.io import matrix as matrix_io

SAMPLE_FILES = [str(SAMPLES / f) for f in ("16_01.amc", "16_15.amc", "16_35.amc")]


def run(*args, stdin=None):
    return subprocess.run([sys.executable, "-m", "mocapgeo", *map(str, args)], check=False,
                          cwd=ROOT, capture_output=True, text=True, input=stdin, timeout=600)


def test_csv_to_stdout_and_json_file_agree(tmp_path):
    r = run("distance", *SAMPLE_FILES, "--metric", "open", "-M", "40", "-o", "-")
    assert r.returncode == 0, r.stderr
    first = r.stdout
    csv_dm = matrix_io.read_matrix(first)
    assert csv_dm.names == ("16_01", "16_15", "16_35")
    out = tmp_path / "d.json"
    r = run("distance", str(SAMPLES), "--metric", "open", "-M", "40", "-o", out, "-j", "2")
    assert r.returncode == 0, r.stderr
    doc = json.loads(out.read_text())
    assert doc["metric"] == "open" and doc["options"]["samples"] == 40
    assert doc["names"] == list(csv_dm.names) and len(doc["sha256"][0]) == 64
    assert np.array_equal(matrix_io.read_matrix(str(out)).matrix, csv_dm.matrix)
    # same input, same options: the same bytes, whatever the input order
    again = run("distance", *SAMPLE_FILES[::-1], "--metric", "open", "-M", "40", "-o", "-")
    assert again.stdout == first == matrix_io.dumps_matrix(csv_dm, "csv")


def test_query_lists_the_nearest_sorted(tmp_path):
    r = run("distance", *SAMPLE_FILES, "--metric", "l2", "-M", "40", "--query", SAMPLE_FILES[1],
            "-k", "5", "-o", "-")
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert lines[0] == "name,distance" and len(lines) == 3  # the probe itself is left out
    values = [float(x.split(",")[1]) for x in lines[1:]]
    assert values == sorted(values)
    full = matrix_io.read_matrix(run("distance", *SAMPLE_FILES, "--metric", "l2", "-M",
                                     "40").stdout)
    assert {x.split(",")[0]: float(x.split(",")[1]) for x in lines[1:]} == {
        n: full.matrix[1, i] for i, n in enumerate(full.names) if i != 1}


def test_index_then_distance_reuses_curves(tmp_path):
    db = tmp_path / "db.npz"
    r = run("index", *SAMPLE_FILES, "-M", "40", "-o", db)
    assert r.returncode == 0, r.stderr
    assert "3 read" in r.stderr
    r = run("index", *SAMPLE_FILES, "-M", "40", "-o", db)
    assert "3 reused" in r.stderr
    direct = run("distance", *SAMPLE_FILES, "--metric", "open", "-M", "40")
    via = run("distance", db, "--metric", "open", "-M", "40")
    assert via.returncode == 0, via.stderr
    assert via.stdout == direct.stdout
    r = run("distance", db, "--metric", "open", "-M", "50")
    assert r.returncode == 1 and "rebuild" in r.stderr


def test_cache_folder_fills_and_is_reused(tmp_path):
    cache = tmp_path / "cache"
    first = run("distance", *SAMPLE_FILES, "--metric", "open", "-M", "40", "--cache", cache)
    assert first.returncode == 0, first.stderr
    (f,) = list(cache.iterdir())
    assert len(f.read_text().splitlines()) == 3
    second = run("distance", *SAMPLE_FILES, "--metric", "open", "-M", "40", "--cache", cache)
    assert second.stdout == first.stdout
    assert len(f.read_text().splitlines()) == 3


def test_bad_inputs_one_line_no_output(tmp_path):
    out = tmp_path / "d.csv"
    r = run("distance", *SAMPLE_FILES[:2], tmp_path / "missing.amc", "-o", out)
    assert r.returncode == 1 and r.stderr.count("\n") == 1 and "missing.amc" in r.stderr
    assert not out.exists()
    r = run("distance", *SAMPLE_FILES, "--metric", "nope")
    assert r.returncode == 2
    r = run("distance", *SAMPLE_FILES, "-o", tmp_path / "d.txt")
    assert r.returncode == 1 and "extension" in r.stderr
    assert "Traceback" not in r.stderr


@needs_shared
def test_bad_amc_reported_and_keep_going_writes_the_rest(tmp_path):
    bad = SUBJECT16.parent.parent / "bad" / "16_11_mismatched_dofs.amc"
    asf = SUBJECT16 / "16.asf"
    args = ["distance", *SAMPLE_FILES, bad, "--asf", asf, "--metric", "l2", "-M", "30"]
    r = run(*args)
    assert r.returncode == 1 and "16_11_mismatched_dofs.amc" in r.stderr and not r.stdout
    assert "Traceback" not in r.stderr
    r = run(*args, "--keep-going")
    assert r.returncode == 1 and "16_11_mismatched_dofs.amc" in r.stderr
    assert matrix_io.read_matrix(r.stdout).names == ("16_01", "16_15", "16_35")


def test_matrix_from_stdin_reads_back():
    r = run("distance", *SAMPLE_FILES, "--metric", "l2", "-M", "30", "--format", "json")
    dm = matrix_io.read_matrix(r.stdout)
    assert dm.metric == "l2" and dm.matrix.shape == (3, 3)
    code = ("import sys; from mocapgeo.io.matrix import read_matrix; "
            "print(read_matrix('-').names)")
    p = subprocess.run([sys.executable, "-c", code], input=r.stdout, capture_output=True,
                       check=False, text=True, cwd=ROOT)
    assert "16_35" in p.stdout, p.stderr


@pytest.mark.parametrize("option,default,other", [("--heading-weight", 5.0, 0.0),
                                                   ("--route-weight", 0.25, 0.0)])
def test_weight_options_reach_the_curves_the_index_and_cluster(tmp_path, option, default, other):
    key = option[2:].replace("-", "_")
    base = ("--metric", "open", "-M", "40")
    given = run("distance", *SAMPLE_FILES, *base, "--format", "json")
    changed = run("distance", *SAMPLE_FILES, *base, option, f"{other:g}", "--format", "json")
    assert given.returncode == changed.returncode == 0, given.stderr + changed.stderr
    assert json.loads(given.stdout)["options"][key] == default
    assert json.loads(changed.stdout)["options"][key] == other
    assert json.loads(given.stdout)["matrix"] != json.loads(changed.stdout)["matrix"]
    db = tmp_path / "db.npz"
    assert run("index", *SAMPLE_FILES, "-M", "40", option, f"{other:g}", "-o", db).returncode == 0
    via = run("distance", db, *base, option, f"{other:g}", "--format", "json")
    assert via.stdout == changed.stdout
    refused = run("distance", db, *base)
    assert refused.returncode == 1 and f"{key} {other:g}" in refused.stderr
    assert run("distance", *SAMPLE_FILES, option, "-1").returncode == 2

    def cophenetic(*args, stdin=None):
        r = run("cluster", *args, "-k", "2", "--format", "json", stdin=stdin)
        assert r.returncode == 0, r.stderr
        return json.loads(r.stdout)["cophenetic_correlation"]

    piped = cophenetic("-", stdin=run("distance", *SAMPLE_FILES, *base, option, "2").stdout)
    assert cophenetic(*SAMPLE_FILES, *base, option, "2") == piped
    assert cophenetic(*SAMPLE_FILES, *base) != piped


def test_k_without_query_is_a_usage_error():
    """-k means nothing without --query: refused (exit 2), not silently ignored."""
    p = run("distance", SAMPLES, "-k", "2")
    assert p.returncode == 2 and p.stdout == "" and "--query" in p.stderr


@pytest.mark.parametrize("option, value", [("--heading-weight", "nan"), ("--route-weight", "inf"),
                                           ("--root-weight", "nan")])
def test_non_finite_weights_are_usage_errors(option, value):
    """nan compares false with any bound, so a range check alone would let it through."""
    p = run("distance", SAMPLES, option, value)
    assert p.returncode == 2 and "finite" in p.stderr and p.stdout == ""
