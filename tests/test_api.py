"""The Python API (mocapgeo.api, at the top level): Motions in memory, paths, or both, give
what the command line gives, to the bit."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from conftest import ROOT, SAMPLES, sample
from hypothesis import given, settings
from hypothesis import strategies as st

import mocapgeo as mg
from mocapgeo.cli.main import cli
from mocapgeo.io import matrix as matrix_io

WALK, WALK2, JUMP = (str(SAMPLES / f"{n}.amc") for n in ("16_15", "16_35", "16_01"))
#: a short curve grid keeps the SRV metrics quick
M = 40


def run_cli(*args) -> str:
    """stdout of ``mocapgeo ARGS`` run in this process (exit 0 asserted)."""
    r = CliRunner().invoke(cli, [str(a) for a in args], catch_exceptions=False)
    assert r.exit_code == 0, r.output
    return r.stdout


def test_the_package_exports_the_api_lazily():
    code = ("import sys, mocapgeo as mg; assert 'numpy' not in sys.modules; "
            "assert set(mg.API) <= set(dir(mg)) and set(mg.API) <= set(mg.__all__); "
            "mg.load; assert 'numpy' in sys.modules")
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                       check=False, timeout=300)
    assert r.returncode == 0, r.stderr
    with pytest.raises(AttributeError):
        mg.no_such_function  # noqa: B018


def test_the_one_liner_prints_the_distance():
    code = (f"import mocapgeo as mg; a = mg.load({WALK!r}); b = mg.load({WALK2!r}); "
            "print(mg.distance(a, b))")
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                       check=False, timeout=600)
    assert r.returncode == 0, r.stderr
    cli_dm = matrix_io.read_matrix(run_cli("distance", WALK, WALK2))
    assert float(r.stdout) == cli_dm.matrix[0, 1]


@pytest.mark.parametrize("metric", ["l2", "open", "closed", "shape"])
def test_matrix_of_motions_in_memory_is_the_commands_to_the_bit(metric):
    motions = [sample("16_35"), sample("16_01"), sample("16_15")]
    dm = mg.distance_matrix(motions, metric=metric, samples=M)
    text = run_cli("distance", WALK, WALK2, JUMP, "--metric", metric, "-M", M)
    assert matrix_io.dumps_matrix(dm, "csv") == text
    # mixed: paths and motions, in any order
    mixed = mg.distance_matrix([WALK, Path(JUMP), sample("16_35")], metric=metric, samples=M)
    assert mixed.names == dm.names and np.array_equal(mixed.matrix, dm.matrix)
    assert mg.distance(sample("16_15"), WALK2, metric=metric, samples=M) == \
        dm.matrix[dm.names.index("16_15"), dm.names.index("16_35")]


def test_distance_is_symmetric_and_zero_for_the_same_content():
    a, b = sample("16_15"), sample("16_01")
    assert mg.distance(a, b, metric="open", samples=M) == mg.distance(b, a, metric="open",
                                                                      samples=M)
    renamed = a.with_frames(a.frames, source="elsewhere/other.bvh")
    assert mg.distance(a, renamed, metric="open", samples=M) == pytest.approx(0.0, abs=1e-6)


def test_motion_digest_follows_the_content_not_the_name():
    from mocapgeo.library.dataset import motion_sha256

    a = sample("16_15")
    assert motion_sha256(a) == motion_sha256(a.with_frames(a.frames, source="x.bvh"))
    frames = np.array(a.frames)
    frames[3, 7] += 1e-9
    assert motion_sha256(a) != motion_sha256(a.with_frames(frames))
    assert len(motion_sha256(a)) == 64


def test_nearest_on_motions_is_the_commands():
    probe = sample("16_15")
    near = mg.nearest(probe, [probe, sample("16_35"), JUMP], k=2, metric="l2", samples=M)
    text = run_cli("distance", WALK, WALK2, JUMP, "--metric", "l2", "-M", M, "--query", WALK,
                   "-k", 2)
    assert near.probe == "16_15" and sorted(near.names) == ["16_01", "16_35"]
    assert near.distances.shape == (2,) and near.distances[0] <= near.distances[1]
    assert not near.distances.flags.writeable
    assert text == matrix_io.dumps_neighbours(near.probe, near.names, near.distances,
                                              "csv", metric="l2", options=_options("l2"),
                                              version=mg.__version__)


def _options(metric):
    from mocapgeo.library.distance import options

    return options(metric, M).as_dict()


def test_cluster_of_motions_and_of_its_matrix_agree(tmp_path):
    motions = [sample("16_15"), sample("16_35"), JUMP]
    c = mg.cluster(motions, k=2, metric="open", samples=M)
    assert c.names == ("16_01", "16_15", "16_35")
    assert c.clusters[1] == c.clusters[2] != c.clusters[0]  # the two walks together
    dm = mg.distance_matrix(motions, metric="open", samples=M)
    matrix_io.write_matrix(dm, str(tmp_path / "d.csv"))
    for source in (dm, tmp_path / "d.csv"):
        again = mg.cluster(source, k=2)
        assert np.array_equal(again.Z, c.Z) and np.array_equal(again.clusters, c.clusters)
    scored = mg.cluster(dm, labels={"16_01": "jump", "16_15": "walk", "16_35": "walk"})
    assert scored.k == 2 and scored.scores["ari"] == 1.0


def test_loopify_in_memory_writes_the_commands_bytes(tmp_path):
    res = mg.loopify(sample("16_15"))
    mg.save(res.motion, tmp_path / "api.bvh")
    run_cli("loopify", WALK, "-o", tmp_path / "cli.bvh", "-q")
    assert (tmp_path / "api.bvh").read_bytes() == (tmp_path / "cli.bvh").read_bytes()
    # the loop closes: the frame after the last is the first
    assert res.motion.n_frames == res.report.window["frames"]
    assert np.allclose(res.after[0], res.after[-1], atol=1e-9)


def test_blend_and_mean_in_memory_write_the_commands_bytes(tmp_path):
    a, b = sample("16_15"), sample("16_35")
    res = mg.blend(a, WALK2, [0.0, 0.5], space="open")
    assert np.abs(res.motions[0].frames - a.frames).max() < 1e-9  # s = 0 gives A
    mg.save(res.motions[1], tmp_path / "api.bvh")
    run_cli("blend", WALK, WALK2, "-s", 0.5, "--space", "open", "-o", tmp_path / "cli.bvh",
            "-q")
    assert (tmp_path / "api.bvh").read_bytes() == (tmp_path / "cli.bvh").read_bytes()
    m = mg.mean([a, b], space="open", weights=[1, 3])
    mg.save(m.motion, tmp_path / "mean_api.bvh")
    run_cli("mean", WALK, WALK2, "-w", 1, "-w", 3, "--space", "open", "-o",
            tmp_path / "mean_cli.bvh", "-q")
    assert (tmp_path / "mean_api.bvh").read_bytes() == (tmp_path / "mean_cli.bvh").read_bytes()


def test_load_and_save_round_trip_paths_and_motions(tmp_path):
    a = mg.load(WALK)
    assert mg.load(a) is a
    mg.save(WALK, tmp_path / "walk.bvh")          # a path is read first: save converts
    b = mg.load(tmp_path / "walk.bvh")
    mg.save(b, tmp_path / "again.bvh")
    assert (tmp_path / "walk.bvh").read_bytes() == (tmp_path / "again.bvh").read_bytes()


# -- bad input: one short line, never the repr of a motion -------------------------------------

@settings(max_examples=20, deadline=None)
@given(st.one_of(st.integers(), st.floats(allow_nan=False), st.none(), st.binary(max_size=8),
                 st.lists(st.integers(), max_size=3)))
def test_an_input_that_is_no_motion_is_named_by_its_type(junk):
    with pytest.raises(mg.MocapError) as err:
        mg.distance_matrix([sample("16_15"), junk], metric="l2", samples=M)
    assert len(str(err.value)) < 200 and type(junk).__name__ in str(err.value)
    with pytest.raises(mg.MocapError) as err:
        mg.distance(junk, sample("16_15"), metric="l2", samples=M)
    assert len(str(err.value)) < 200


def test_errors_about_motions_in_memory_stay_short():
    a = sample("16_15")
    short = a.with_frames(a.frames[:1], source="")
    with pytest.raises(mg.MocapError) as err:
        mg.distance_matrix([a, short], metric="l2", samples=M)
    assert len(str(err.value)) < 200 and "motion1" in str(err.value)
    with pytest.raises(mg.MocapError) as err:
        mg.distance_matrix([a, a], metric="l2", samples=M)
    assert len(str(err.value)) < 200 and "16_15" in str(err.value)
    with pytest.raises(mg.MocapError, match="sequence"):
        mg.distance_matrix(WALK)
    with pytest.raises(mg.MocapError, match="seam"):
        mg.loopify(a, seam="c2")


def test_heavy_calls_run_on_one_blas_thread_and_restore_the_callers():
    from threadpoolctl import threadpool_info, threadpool_limits

    from mocapgeo import api

    seen = []

    @api._single_blas_thread
    def probe():
        seen.extend(p["num_threads"] for p in threadpool_info() if p["user_api"] == "blas")

    with threadpool_limits(2, user_api="blas"):
        before = [p["num_threads"] for p in threadpool_info() if p["user_api"] == "blas"]
        probe()
        after = [p["num_threads"] for p in threadpool_info() if p["user_api"] == "blas"]
    assert seen and set(seen) == {1}
    assert after == before
