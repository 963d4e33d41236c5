"""The heading channel of the distance curves: the root's yaw about the vertical, from FK."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import ROOT, SAMPLES, SUBJECT16, needs_shared, sample, sample_bvh
from hypothesis import given, settings
from hypothesis import strategies as st

from mocapgeo.body.convert import to_bvh
from mocapgeo.errors import MocapError
from mocapgeo.io import load
from mocapgeo.library import dataset, motion_curves
from mocapgeo.library import distance as dist
from mocapgeo.library.motion_curves import CurveOptions
from mocapgeo.manifold.curves import lowpass, resample

#: agreement asked of two headings computed from the same world rotations
TOL = 1e-9
SAMPLE_TAKES = ("16_01", "16_15", "16_35")


def root_columns(motion) -> dict[str, int]:
    """{axis: frame column} of the root's rotation channels."""
    sk = motion.skeleton
    return {sk.channels[c].axis: int(c) for c in sk.columns("root_rotation")}


def with_root(motion, yaw: np.ndarray, tilt_axis: str = "x", tilt: np.ndarray | None = None):
    """The motion with root rotations yaw about y (radians) and a tilt about one horizontal
    axis; in a BVH (intrinsic YXZ) root the tilt acts after the yaw, in the body frame."""
    cols = root_columns(motion)
    rad = np.zeros((motion.n_frames, 3))
    rad[:, 0] = yaw
    if tilt is not None:
        rad[:, 1] = tilt
    return motion.with_angles(np.array([cols["y"], cols[tilt_axis], cols["z" if tilt_axis == "x"
                                                                         else "x"]]), rad)


@pytest.mark.parametrize("take", SAMPLE_TAKES)
def test_heading_does_not_depend_on_the_euler_convention(take):
    """ASF (extrinsic xyz) and our converted BVH (intrinsic YXZ): the same heading curve."""
    amc = sample(take)
    bvh = to_bvh(amc)
    assert amc.skeleton.joints[0].euler != bvh.skeleton.joints[0].euler
    assert np.abs(motion_curves.heading(amc) - motion_curves.heading(bvh)).max() < TOL
    opts = CurveOptions(40, "joints", heading_weight=5.0)
    a, b = motion_curves.motion_curve(amc, opts), motion_curves.motion_curve(bvh, opts)
    assert np.abs(a[:, -1] - b[:, -1]).max() < 5.0 * TOL


@settings(deadline=None, max_examples=25)
@given(turns=st.floats(-3.0, 3.0), start=st.floats(-np.pi, np.pi), tilt=st.floats(-1.4, 1.4),
       axis=st.sampled_from("xz"))
def test_heading_is_the_known_turn_and_is_unwrapped(turns, start, tilt, axis):
    """A root turning about y by several full turns, tilted in its own frame: heading = yaw,
    continuous (no 2 pi jumps) however far it turns and however much it tilts (< 90 deg)."""
    base = sample_bvh("16_15")
    t = np.linspace(0.0, 1.0, base.n_frames)
    yaw = start + 2 * np.pi * turns * t
    m = with_root(base, yaw, axis, np.full(base.n_frames, tilt))
    h = motion_curves.heading(m)
    assert np.abs(np.diff(h)).max() < np.pi / 8
    k = np.round((h[0] - yaw[0]) / (2 * np.pi))
    assert np.abs(h - 2 * np.pi * k - yaw).max() < TOL


def test_heading_of_an_asf_root_turning_about_y():
    amc = sample("16_35")
    yaw = np.linspace(0.0, 5 * np.pi, amc.n_frames)
    m = with_root(amc, yaw)
    assert np.abs(motion_curves.heading(m) - yaw).max() < TOL
    assert np.array_equal(np.asarray(amc.frames), np.asarray(load(str(SAMPLES / "16_35.amc"))
                                                             .frames))


def test_heading_column_is_the_weighted_resampled_heading():
    m = sample("16_15")
    plain = motion_curves.motion_curve(m, CurveOptions(30, heading_weight=0, route_weight=0))
    with_h = motion_curves.motion_curve(m, CurveOptions(30, heading_weight=7.0, route_weight=0))
    assert with_h.shape == (31, plain.shape[1] + 1)
    assert np.array_equal(with_h[:, :-1], plain)
    sigma = motion_curves.smoothing_sigma(m, CurveOptions(30))   # every column alike
    h = resample(lowpass(motion_curves.heading(m)[:, None], sigma), 30)[:, 0]
    assert np.allclose(with_h[:, -1], 7.0 * h, rtol=0, atol=1e-12)


def test_heading_weight_is_part_of_every_key_and_checked():
    a, b = CurveOptions(50), CurveOptions(50, heading_weight=10.0)
    assert dataset.content_key("f", "s", a) != dataset.content_key("f", "s", b)
    assert dataset.content_key("f", "s", b) == dataset.content_key(
        "f", "s", CurveOptions(50, heading_weight=10))
    assert dist.options("shape", heading_weight=3).as_dict()["heading_weight"] == 3.0
    assert dist.options("l2").curve.heading_weight == 0.0
    assert dist.options("shape").curve.heading_weight == motion_curves.DEFAULT_HEADING_WEIGHT
    for bad in (-1.0, float("nan"), float("inf")):
        with pytest.raises(MocapError, match="heading_weight"):
            CurveOptions(50, heading_weight=bad)


def test_cli_default_agrees_with_the_library():
    from mocapgeo.cli.distance import HEADING_DEFAULT, ROUTE_DEFAULT

    assert HEADING_DEFAULT == motion_curves.DEFAULT_HEADING_WEIGHT
    assert ROUTE_DEFAULT == motion_curves.DEFAULT_ROUTE_WEIGHT


@needs_shared
def test_subject16_turns_show_in_the_heading():
    """Takes labelled as 90-degree turns turn by about 90 degrees; straight walks hardly turn."""
    from mocapgeo.io import read_text
    from mocapgeo.io.labels import read_labels

    fine = read_labels(read_text(str(ROOT / "data" / "labels" / "subject16_fine.tsv")))
    turned = {}
    for name, label in fine.items():
        h = motion_curves.heading(load(str(SUBJECT16 / f"{name}.amc")))
        turned.setdefault(label, []).append(abs(np.degrees(h[-1] - h[0])))
    turns = [v for k, vs in turned.items() if "turn" in k for v in vs]
    straight = [v for k, vs in turned.items() if "straight" in k for v in vs]
    assert turns and straight
    assert np.median(turns) > 60 and np.median(straight) < 30
