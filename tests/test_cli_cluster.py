"""`mocapgeo cluster` end to end: matrix files and stdin, motion inputs, outputs, errors."""

from __future__ import annotations

import json
import os
import subprocess

import numpy as np
import pytest
from conftest import MOCAPGEO, ROOT, SAMPLES, SHARED, SUBJECT16, needs_shared

from mocapgeo.io.matrix import DistanceMatrix, dumps_matrix

LABELS = ROOT / "data" / "labels"


def run(*args, stdin: str | None = None, cwd=ROOT):
    """(exit status, stdout, stderr) of ``mocapgeo ARGS``."""
    p = subprocess.run([*MOCAPGEO, *map(str, args)], input=stdin, check=False,
                       capture_output=True, text=True, cwd=cwd,
                       env={"NO_COLOR": "1", "PATH": "/usr/bin:/bin"})
    return p.returncode, p.stdout, p.stderr


def blob_matrix(tmp_path, fmt="csv"):
    """A 9-motion matrix of three separated groups; its path and the labels file."""
    rng = np.random.default_rng(7)
    X = np.concatenate([rng.normal(size=(3, 2)) * 0.2 + c for c in ((0, 0), (9, 0), (0, 9))])
    D = np.linalg.norm(X[:, None] - X[None], axis=-1)
    names = [f"{kind}_{i}" for kind in ("jump", "run", "walk") for i in range(3)]
    path = tmp_path / f"m.{fmt}"
    path.write_text(dumps_matrix(DistanceMatrix(names, D, metric="shape"), fmt))
    labels = tmp_path / "labels.tsv"
    labels.write_text("name\tlabel\n" + "".join(f"{n}\t{n.split('_')[0]}\n" for n in names))
    return path, labels, names


def test_matrix_file_to_clusters_tree_and_newick(tmp_path):
    path, labels, _ = blob_matrix(tmp_path, "json")
    out, tree, nwk = tmp_path / "c.json", tmp_path / "t.json", tmp_path / "t.nwk"
    rc, stdout, err = run("cluster", path, "-k", "3", "--labels", labels, "-o", out,
                          "--tree", tree, "--newick", nwk)
    assert rc == 0, err
    assert stdout == ""
    assert "ARI 1.000" in err and "1-NN accuracy 1.000" in err
    doc = json.loads(out.read_text())
    assert doc["metric"] == "shape" and doc["method"] == "average" and doc["k"] == 3
    assert [r["cluster"] for r in doc["clusters"]] == [1, 1, 1, 2, 2, 2, 3, 3, 3]
    assert doc["scores"] == {"ari": 1.0, "nmi": pytest.approx(1.0), "purity": 1.0, "nn1": 1.0}
    assert json.loads(tree.read_text()) == doc["tree"]
    assert nwk.read_text() == doc["newick"] + "\n"
    first = out.read_bytes()
    assert run("cluster", path, "-k", "3", "--labels", labels, "-o", out)[0] == 0
    assert out.read_bytes() == first  # same input, same options -> same bytes


def test_stdin_and_csv_on_stdout(tmp_path):
    path, _, names = blob_matrix(tmp_path, "csv")
    rc, stdout, err = run("cluster", "-", "--threshold", "3", stdin=path.read_text())
    assert rc == 0, err
    lines = stdout.splitlines()
    assert lines[0] == "name,cluster"
    assert [ln.split(",")[0] for ln in lines[1:]] == names
    assert [int(ln.split(",")[1]) for ln in lines[1:]] == [1, 1, 1, 2, 2, 2, 3, 3, 3]
    rc, quiet_out, quiet_err = run("cluster", "-", "--threshold", "3", "-q",
                                   stdin=path.read_text())
    assert rc == 0 and quiet_out == stdout and quiet_err == ""


@pytest.mark.parametrize("method", ["average", "complete", "single", "ward"])
def test_every_method_without_a_cut_uses_the_widest_gap(tmp_path, method):
    path, _, _ = blob_matrix(tmp_path)
    rc, _, err = run("cluster", path, "--method", method)
    assert rc == 0, err
    assert "3 clusters" in err


def test_bad_inputs_give_one_line_and_status(tmp_path):
    path, _, _ = blob_matrix(tmp_path)
    bad = tmp_path / "bad.csv"
    bad.write_text("name,a,b\na,0,1\nb,x,0\n")
    rc, stdout, err = run("cluster", bad)
    assert rc == 1 and stdout == ""
    assert err.strip() == f"mocapgeo: {bad}:3: not a number: 'x'"
    short = tmp_path / "short.tsv"
    short.write_text("jump_0\tjump\n")
    out = tmp_path / "never.json"
    rc, _, err = run("cluster", path, "--labels", short, "-o", out)
    assert rc == 1 and "no label for 8 of 9 motions" in err and "Traceback" not in err
    assert not out.exists()  # nothing half-written
    rc, _, err = run("cluster", path, "-k", "2", "--threshold", "1")
    assert rc == 2 and "not both" in err
    rc, _, err = run("cluster", path, "-k", "20")
    assert rc == 1 and "k must lie in 1..9" in err
    rc, _, err = run("cluster", path, "-o", tmp_path / "c.txt")
    assert rc == 2
    rc, _, err = run("cluster", path, path)
    assert rc == 2
    rc, _, err = run("cluster", tmp_path / "missing.csv")
    assert rc == 1 and "missing.csv" in err and "Traceback" not in err


def test_plot_is_written_and_deterministic(tmp_path):
    pytest.importorskip("matplotlib")
    path, labels, _ = blob_matrix(tmp_path)
    for ext in ("png", "svg"):
        fig = tmp_path / f"d.{ext}"
        assert run("cluster", path, "--labels", labels, "--plot", fig, "-q")[0] == 0
        first = fig.read_bytes()
        assert len(first) > 1000
        assert run("cluster", path, "--labels", labels, "--plot", fig, "-q")[0] == 0
        assert fig.read_bytes() == first
    assert run("cluster", path, "--plot", tmp_path / "d.gif")[0] == 2


def test_motion_inputs_match_the_distance_pipeline():
    samples = sorted(str(p.relative_to(ROOT)) for p in SAMPLES.glob("*.amc"))
    rc, direct, err = run("cluster", *samples, "--metric", "l2", "-k", "2")
    assert rc == 0, err
    rc, matrix, err = run("distance", *samples, "--metric", "l2", "-o", "-")
    assert rc == 0, err
    rc, piped, err = run("cluster", "-", "-k", "2", stdin=matrix)
    assert rc == 0, err
    assert direct == piped
    # a folder, in any order of the arguments, gives the same clusters
    assert run("cluster", "data/samples", "--metric", "l2", "-k", "2")[1] == direct
    assert run("cluster", *reversed(samples), "--metric", "l2", "-k", "2")[1] == direct


@needs_shared
def test_mixing_skeletons_is_clustered_on_bodies():
    """MotionBuilder's BVH of 16_15 beside the AMC samples: compared by bone directions, it
    joins the AMC of its own take."""
    bvh = SHARED / "bvh" / "cmu-imusim-motionbuilder" / "16_15.bvh"
    rc, stdout, err = run("cluster", SAMPLES / "16_15.amc", SAMPLES / "16_35.amc",
                          SAMPLES / "16_01.amc", bvh, "--metric", "open", "-M", "30", "-k", "3")
    assert rc == 0, err
    rows = {os.path.basename(n): c for n, c in (ln.split(",") for ln in stdout.splitlines()[1:])}
    assert rows["16_15.bvh"] == rows["16_15.amc"] != rows["16_35"]


@needs_shared
def test_subject16_linear_baseline(tmp_path):
    """The l2 baseline on all 58 motions: what the geodesic metrics must beat."""
    out = tmp_path / "l2.json"
    rc, _, err = run("cluster", SUBJECT16, "--metric", "l2", "-k", "3", "--labels",
                     LABELS / "subject16.tsv", "-o", out)
    assert rc == 0, err
    doc = json.loads(out.read_text())
    assert len(doc["clusters"]) == 58
    s = doc["scores"]
    assert 0.4 < s["ari"] < 0.8  # linear distances mix jumps into the walks (paper, Fig. 6)
    assert s["nn1"] == 1.0


@needs_shared
def test_subject16_subset_clusters_perfectly_in_motion_space(tmp_path):
    """Three jumps, three runs, three walks (of different lengths and paths): the shape metric
    puts each kind in its own cluster, and the cluster numbers follow the sorted names."""
    trials = ["16_01", "16_05", "16_09", "16_11", "16_19", "16_33", "16_35", "16_41", "16_57"]
    out = tmp_path / "c.json"
    rc, _, err = run("cluster", *(SUBJECT16 / f"{t}.amc" for t in trials), "--metric", "shape",
                     "-j", "2", "-k", "3", "--labels", LABELS / "subject16.tsv", "-o", out)
    assert rc == 0, err
    doc = json.loads(out.read_text())
    assert doc["scores"]["ari"] == 1.0 and doc["scores"]["nn1"] == 1.0
    assert [r["cluster"] for r in doc["clusters"]] == [1, 1, 1, 2, 2, 2, 3, 3, 3]
    assert doc["metric"] == "shape"


def test_two_motions_write_a_tree_without_nan(tmp_path):
    """The smallest matrix clusters; its undefined cophenetic correlation is said, not NaN."""
    out = tmp_path / "tree.json"
    rc, _, err = run("cluster", "-", "-k", "2", "-o", out, stdin="name,a,b\na,0,1\nb,1,0\n")
    assert rc == 0, err
    assert "cophenetic correlation undefined" in err and "Traceback" not in err
    assert json.loads(out.read_text())["cophenetic_correlation"] is None
