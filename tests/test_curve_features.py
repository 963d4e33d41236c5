"""`--features rotvec`: distance curves made of the joints' rotation vectors (convention-free)."""

from __future__ import annotations

import json
import subprocess

import numpy as np
import pytest
from conftest import MOCAPGEO, ROOT, SAMPLES, sample

from mocapgeo.body.features import joint_rotation_vectors
from mocapgeo.errors import MocapError
from mocapgeo.library import dataset, motion_curves
from mocapgeo.library import distance as dist
from mocapgeo.library.motion_curves import CurveOptions
from mocapgeo.manifold.curves import lowpass, resample

SAMPLE_TAKES = ("16_01", "16_15", "16_35")
SAMPLE_FILES = [str(SAMPLES / f"{t}.amc") for t in SAMPLE_TAKES]


def test_rotvec_curve_is_the_resampled_rotation_vectors_then_heading_and_route():
    m = sample("16_15")
    opts = CurveOptions(30, features="rotvec", heading_weight=5.0, route_weight=0.25)
    c = motion_curves.motion_curve(m, opts)
    rv = joint_rotation_vectors(m)
    assert c.shape == (31, rv.shape[1] + 1 + motion_curves.ROUTE_DIMS)
    sigma = motion_curves.smoothing_sigma(m, opts)   # every column low-passed alike
    assert sigma > 0
    assert np.allclose(c[:, :rv.shape[1]], resample(lowpass(rv, sigma), 30), rtol=0, atol=1e-12)
    euler = motion_curves.motion_curve(m, CurveOptions(30, heading_weight=5.0, route_weight=0.25))
    assert np.array_equal(c[:, rv.shape[1]:], euler[:, -1 - motion_curves.ROUTE_DIMS:])
    with_root = motion_curves.motion_curve(m, CurveOptions(30, "rotations", 2.0, 0.0, 0.0, "rotvec"))
    root = m.angles(m.skeleton.columns("root_rotation"))
    assert np.allclose(with_root[:, :3], 2.0 * resample(lowpass(root, sigma), 30), rtol=0,
                       atol=1e-12)


def test_features_are_part_of_every_key():
    a, b = CurveOptions(50), CurveOptions(50, features="euler")
    assert a.features == motion_curves.DEFAULT_FEATURES == "rotvec"
    assert dist.options("l2").curve.features == "euler"           # the paper's baseline
    assert dist.options("shape").curve.features == "rotvec"
    assert dataset.content_key("f", "s", a) != dataset.content_key("f", "s", b)
    with pytest.raises(MocapError, match="unknown joint features"):
        CurveOptions(50, features="quaternions")


@pytest.mark.parametrize("field, kept, other, named", [
    ("features", "euler", "rotvec", "features euler"),
    ("heading_weight", 4.0, 2.0, "heading_weight 4"),
    ("route_weight", 0.25, 0.5, "route_weight 0.25"),
    ("smooth", 0.03, 0.0, "smooth 0.03"),
])
def test_index_keeps_its_curve_options_and_refuses_others(tmp_path, field, kept, other, named):
    """An index gives the matrix of its files, and refuses curves made another way, naming
    the option it was built with."""
    opts = dist.options("open", 30, **{field: kept})
    ix = tmp_path / "db.npz"
    dataset.save_index(dataset.load_set(SAMPLE_FILES, opts.curve), str(ix))
    assert dataset.load_index(str(ix)).options == opts.curve
    assert np.array_equal(dist.distance_matrix([str(ix)], opts).matrix,
                          dist.distance_matrix(SAMPLE_FILES, opts).matrix)
    with pytest.raises(MocapError, match=named):
        dist.distance_matrix([str(ix)], dist.options("open", 30, **{field: other}))


def test_cli_features_option_reaches_distance_and_cluster():
    def run(*args, stdin=None):
        return subprocess.run([*MOCAPGEO, *map(str, args)], input=stdin,
                              capture_output=True, text=True, check=False, cwd=ROOT)

    base = ("--metric", "shape", "-M", "30", "--format", "json")
    rv = run("distance", *SAMPLE_FILES, *base)
    eu = run("distance", *SAMPLE_FILES, *base, "--features", "euler")
    assert rv.returncode == eu.returncode == 0, rv.stderr + eu.stderr
    doc_rv, doc_eu = json.loads(rv.stdout), json.loads(eu.stdout)
    assert doc_rv["options"]["features"] == "rotvec" and doc_eu["options"]["features"] == "euler"
    m = np.array(doc_rv["matrix"])
    assert np.array_equal(m, m.T) and not np.array_equal(m, np.array(doc_eu["matrix"]))
    piped = run("cluster", "-", "-k", "2", "--format", "json", stdin=rv.stdout)
    direct = run("cluster", *SAMPLE_FILES, "--metric", "shape", "-M", "30", "--features", "rotvec",
                 "-k", "2", "--format", "json")
    assert piped.returncode == direct.returncode == 0, piped.stderr + direct.stderr
    assert json.loads(piped.stdout)["clusters"] == json.loads(direct.stdout)["clusters"]
    assert run("distance", *SAMPLE_FILES, "--features", "nope").returncode == 2
