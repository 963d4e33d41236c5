"""The route term of the distances: the root's path on the ground, compared beside the curves."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from conftest import ROOT, SAMPLES, SUBJECT16, needs_shared, sample, sample_bvh
from hypothesis import given, settings
from hypothesis import strategies as st

from mocapgeo.body.model import Skeleton
from mocapgeo.errors import MocapError
from mocapgeo.io import load
from mocapgeo.library import dataset, motion_curves
from mocapgeo.library import distance as dist
from mocapgeo.library.motion_curves import CurveOptions
from mocapgeo.manifold.curves import lowpass, resample, srv

#: agreement asked of two routes of the same path (heights)
TOL = 1e-9
SAMPLE_TAKES = ("16_01", "16_15", "16_35")
SAMPLE_FILES = [str(SAMPLES / f"{t}.amc") for t in SAMPLE_TAKES]


def moved(motion, yaw_deg: float, shift: np.ndarray):
    """A BVH motion (root YXZ intrinsic) turned by ``yaw_deg`` about the vertical and shifted
    by ``shift`` (x, z) on the ground: the same take, captured facing elsewhere."""
    sk = motion.skeleton
    root = sk.joints[0]
    assert root.euler[0] == "Y"
    cols = {sk.channels[c].axis: int(c) for c in root.channels
            if sk.channels[c].kind == "position"}
    yaw_col = next(int(c) for c in root.channels
                   if sk.channels[c].kind == "rotation" and sk.channels[c].axis == "y")
    f = np.array(motion.frames, dtype=np.float64)
    t = np.radians(yaw_deg)
    c, s = np.cos(t), np.sin(t)
    x, z = f[:, cols["x"]].copy(), f[:, cols["z"]].copy()
    f[:, cols["x"]] = c * x + s * z + shift[0]      # R_y(t) applied to (x, z)
    f[:, cols["z"]] = -s * x + c * z + shift[1]
    f[:, yaw_col] += yaw_deg
    return motion.with_frames(f)


def scaled(motion, factor: float):
    """The motion of an actor ``factor`` times as large (every offset and translation)."""
    sk = motion.skeleton
    joints = [dataclasses.replace(j, offset=np.asarray(j.offset) * factor,
                                  end_site=None if j.end_site is None
                                  else np.asarray(j.end_site) * factor) for j in sk.joints]
    big = Skeleton(joints, sk.channels, sk.angle_unit, sk.source_format, sk.meta)
    f = np.array(motion.frames, dtype=np.float64)
    f[:, sk.columns("root_translation")] *= factor
    return dataclasses.replace(motion, skeleton=big, frames=f)


@settings(deadline=None, max_examples=15)
@given(yaw=st.floats(-180, 180), dx=st.floats(-500, 500), dz=st.floats(-500, 500))
def test_route_does_not_depend_on_where_and_which_way_the_take_starts(yaw, dx, dz):
    m = sample_bvh("16_15")
    assert np.abs(motion_curves.route(moved(m, yaw, np.array([dx, dz]))) - motion_curves.route(m)).max() \
        < TOL * 1e3


@pytest.mark.parametrize("take", SAMPLE_TAKES)
def test_route_is_the_same_for_the_asf_take_and_its_bvh(take):
    assert np.abs(motion_curves.route(sample(take)) - motion_curves.route(sample_bvh(take))).max() < 1e-6


@pytest.mark.parametrize("factor", [0.5, 2.54])
def test_route_is_measured_in_skeleton_heights(factor):
    m = sample("16_15")
    assert np.abs(motion_curves.route(scaled(m, factor)) - motion_curves.route(m)).max() < TOL


def test_route_starts_at_zero_and_a_straight_walk_goes_forward():
    r = motion_curves.route(sample("16_15"))
    assert r.shape == (sample("16_15").n_frames, motion_curves.ROUTE_DIMS)
    assert np.array_equal(r[0], [0.0, 0.0])
    forward, sideways = r[-1]
    assert forward > 2.0 and abs(sideways) < 0.2 * forward   # 2.7 heights, nearly straight


def test_route_columns_end_the_curve_unweighted():
    m = sample("16_35")
    plain = motion_curves.motion_curve(m, CurveOptions(30, route_weight=0))
    with_r = motion_curves.motion_curve(m, CurveOptions(30, route_weight=3.0))
    assert with_r.shape == (31, plain.shape[1] + motion_curves.ROUTE_DIMS)
    assert np.array_equal(with_r[:, :-motion_curves.ROUTE_DIMS], plain)
    sigma = motion_curves.smoothing_sigma(m, CurveOptions(30))   # every column alike
    assert np.allclose(with_r[:, -motion_curves.ROUTE_DIMS:],
                       resample(lowpass(motion_curves.route(m), sigma), 30),
                       rtol=0, atol=1e-12)


@pytest.mark.parametrize("metric", ["l2", "open", "shape"])
def test_route_term_adds_in_quadrature(metric):
    """d = sqrt(d_curves^2 + (w d_route)^2), d_route the L2 distance of the routes' SRVs."""
    w = 0.7
    with_r = dist.distance_matrix(SAMPLE_FILES, dist.options(metric, 30, route_weight=w))
    plain = dist.distance_matrix(SAMPLE_FILES, dist.options(metric, 30, route_weight=0))
    sigma = [motion_curves.smoothing_sigma(sample(t), dist.options(metric, 30).curve)
             for t in SAMPLE_TAKES]                  # the route is low-passed like the rest
    q = [srv(resample(lowpass(motion_curves.route(sample(t)), s), 30))
         for t, s in zip(SAMPLE_TAKES, sigma)]
    for i in range(3):
        for j in range(3):
            d_route = np.sqrt(np.mean(np.sum((q[i] - q[j]) ** 2, axis=1)))
            assert with_r.matrix[i, j] == pytest.approx(np.hypot(plain.matrix[i, j], w * d_route),
                                                        rel=1e-12, abs=1e-15)
    assert np.array_equal(with_r.matrix, with_r.matrix.T)
    assert with_r.options["route_weight"] == w


def test_route_weight_is_part_of_every_key_checked_and_defaulted():
    a, b = CurveOptions(50), CurveOptions(50, route_weight=1.0)
    assert dataset.content_key("f", "s", a) != dataset.content_key("f", "s", b)
    assert dist.options("shape").curve.route_weight == motion_curves.DEFAULT_ROUTE_WEIGHT > 0
    assert dist.options("closed").curve.route_weight == motion_curves.DEFAULT_ROUTE_WEIGHT
    assert dist.options("l2").curve.route_weight == 0.0
    for bad in (-1.0, float("nan"), float("inf")):
        with pytest.raises(MocapError, match="route_weight"):
            CurveOptions(50, route_weight=bad)
    with pytest.raises(MocapError, match="no route columns"):
        dataset.metric_data(np.zeros((2, 9, motion_curves.ROUTE_DIMS)), "open", route_weight=1.0)


@needs_shared
def test_subject16_routes_follow_the_labels():
    """Turns end travelling sideways, straight takes forward, stops at rest (heights/s)."""
    from mocapgeo.io import read_text
    from mocapgeo.io.labels import read_labels

    fine = read_labels(read_text(str(ROOT / "data" / "labels" / "subject16_fine.tsv")))
    for name in ("16_15", "16_17", "16_19", "16_33", "16_43", "16_57"):
        m = load(str(SUBJECT16 / f"{name}.amc"))
        r = motion_curves.route(m)
        tail = r[-max(2, m.n_frames // 10):]
        travel = tail[-1] - tail[0]
        angle = np.degrees(np.arctan2(abs(travel[1]), travel[0]))
        speed = np.linalg.norm(travel) / (m.frame_time * (len(tail) - 1))
        label = fine[name]
        if label.endswith("turn"):
            assert angle > 60, (name, angle)
        elif label.endswith("straight"):
            assert angle < 20, (name, angle)
        elif label.endswith("stop"):
            assert speed < 0.1, (name, speed)


def test_routed_matrix_is_symmetric_and_the_same_for_any_jobs_and_order():
    opts = dist.options("shape", 30)
    assert opts.curve.route_weight > 0
    serial = dist.distance_matrix(SAMPLE_FILES, opts, jobs=1)
    m = serial.matrix
    assert np.array_equal(m, m.T) and np.all(np.diag(m) == 0) and np.all(m + np.eye(3) > 0)
    # the pool even for a small job
    assert np.array_equal(dist.distance_matrix(SAMPLE_FILES, opts, jobs=2,
                                               pool_min_seconds=0.0).matrix, m)
    assert np.array_equal(dist.distance_matrix(SAMPLE_FILES[::-1], opts).matrix, m)


@needs_shared
def test_subject16_route_term_tells_the_paths_apart():
    """Walks and runs that go straight, veer, turn or stop (two takes each, one direction):
    with the route term every take's nearest neighbour shares its fine label."""
    from mocapgeo.io import read_text
    from mocapgeo.io.labels import match_labels, read_labels
    from mocapgeo.library.evaluate import nn1_accuracy

    takes = ("16_15", "16_16", "16_17", "16_18", "16_11", "16_12", "16_33", "16_34",
             "16_35", "16_36", "16_37", "16_38", "16_41", "16_42", "16_08", "16_57")
    fine = read_labels(read_text(str(ROOT / "data" / "labels" / "subject16_fine.tsv")))
    paths = [str(SUBJECT16 / f"{t}.amc") for t in takes]
    # the route weight was chosen on the raw frames (smooth 0); with the default low-pass one
    # of these 16 takes finds a take of another fine label first (docs/metric.md)
    dm = dist.distance_matrix(paths, dist.options("shape", 40, smooth=0.0))
    without = dist.distance_matrix(paths, dist.options("shape", 40, route_weight=0,
                                                       smooth=0.0))
    labels = match_labels(dm.names, fine)
    assert nn1_accuracy(dm.matrix, labels) == 1.0 >= nn1_accuracy(without.matrix, labels)
