"""The HTML viewer's page data, without a browser: FK positions, determinism, size, no links out."""

from __future__ import annotations

import base64
import json
import re

import numpy as np
import pytest
from click.testing import CliRunner
from conftest import SAMPLES, sample
from hypothesis import given, settings
from hypothesis import strategies as st

from mocapgeo.body.kinematics import point_names, world_positions
from mocapgeo.cli.main import cli
from mocapgeo.view.clips import chained, clip_of, foot_points
from mocapgeo.view.html import Page, Track, page_data, render
from mocapgeo.view.pages import view_page

#: float32 keeps this many body heights near the capture area
TOLERANCE = 1e-5


def _page_json(text: str) -> dict:
    m = re.search(r'<script id="mocapgeo-data" type="application/json">(.*?)</script>', text,
                  re.DOTALL)
    return json.loads(m.group(1))


def _decoded(c: dict) -> np.ndarray:
    a = np.frombuffer(base64.b64decode(c["data"]), dtype="<f4")
    return a.reshape(c["frames"], c["points"], 3)


@pytest.mark.parametrize("name", ["16_01", "16_15", "16_35"])
def test_clip_holds_the_forward_kinematics(name):
    m = sample(name)
    c = clip_of(m, name)
    w = world_positions(m)
    assert c.points.dtype == np.float32 and c.points.shape == w.shape
    assert np.abs(c.points - (w - c.origin) / c.height).max() < TOLERANCE
    assert np.abs(c.file_units() - w).max() < TOLERANCE * c.height
    assert c.points[..., 1].min() == 0.0  # the ground is the take's lowest point


def test_bones_and_feet_of_the_sample_skeleton():
    m = sample("16_15")
    c = clip_of(m, "walk")
    names = point_names(m.skeleton)
    assert len(c.parents) == len(names) and c.parents[0] == -1
    assert all(-1 <= p < i or names[i].endswith("/end") for i, p in enumerate(c.parents))
    assert sorted(names[i] for i in foot_points(m.skeleton, world_positions(m))) == [
        "ltoes/end", "rtoes/end"]


@settings(max_examples=40, deadline=None)
@given(angle=st.floats(-3.1, 3.1), tx=st.floats(-50, 50), tz=st.floats(-50, 50),
       repeats=st.integers(1, 4))
def test_chained_cycles_move_by_the_closing_turn_and_travel(angle, tx, tz, repeats):
    cycle = world_positions(sample("16_15"))[:20]
    c, s = np.cos(angle), np.sin(angle)
    R = np.array([[c, 0, -s], [0, 1, 0], [s, 0, c]])
    t = np.array([tx, 0.0, tz])
    closing = cycle[0] @ R.T + t
    out = chained(cycle, closing, repeats)
    assert out.shape == (20 * repeats,) + cycle.shape[1:]
    np.testing.assert_allclose(out[:20], cycle)
    cur = cycle
    for k in range(1, repeats):
        cur = cur @ R.T + t
        np.testing.assert_allclose(out[20 * k:20 * (k + 1)], cur, atol=1e-8)


def test_same_input_same_bytes_and_nothing_from_outside():
    a = render(view_page([sample("16_15"), sample("16_35")], ["walk", "run"]))
    b = render(view_page([sample("16_15"), sample("16_35")], ["walk", "run"]))
    assert a == b
    # nothing the browser would fetch: no src/href/url(), no fetch or XHR, CSP 'none'
    assert not re.search(r"\b(src|href)\s*=|url\(|@import|fetch\(|XMLHttpRequest|import\(", a)
    assert "default-src 'none'" in a


def test_labels_cannot_end_the_data_script():
    m = sample("16_35")
    evil = "</script><script>alert(1)</script>"
    text = render(Page(evil, "view", (clip_of(m, evil),), (Track(evil, (0,)),)))
    assert text.count("</script>") == 2  # the data's and the renderer's
    assert _page_json(text)["clips"][0]["label"] == evil


def test_page_data_round_trips_the_positions():
    m = sample("16_01")
    d = page_data(view_page([m], ["jump"]))
    (c,) = d["clips"]
    w = world_positions(m)
    q = _decoded(c)
    np.testing.assert_allclose(np.asarray(c["origin"]) + c["height"] * q.astype(float), w,
                               atol=TOLERANCE * c["height"])
    assert c["fps"] == m.fps and c["frames"] == m.n_frames


def test_a_500_frame_take_stays_under_1_5_mb():
    m = sample("16_15")
    frames = np.concatenate([m.frames, m.frames])[:500]
    text = render(view_page([m.with_frames(frames)], ["walk"]))
    assert len(text.encode()) < 1_500_000


def test_view_command_writes_the_same_page_twice(tmp_path):
    runner = CliRunner()
    outs = []
    for k in range(2):
        out = tmp_path / f"v{k}.html"
        r = runner.invoke(cli, ["view", str(SAMPLES / "16_15.amc"), str(SAMPLES / "16_35.amc"),
                                "-o", str(out), "--trails"])
        assert r.exit_code == 0, r.output
        outs.append(out.read_bytes())
    assert outs[0] == outs[1]
    d = _page_json(outs[0].decode())
    assert [c["label"] for c in d["clips"]] == ["16_15", "16_35"] and d["trails"]


def test_view_of_a_missing_file_is_one_line(tmp_path):
    from mocapgeo.cli.main import main

    with pytest.raises(SystemExit) as e:
        main(["view", str(tmp_path / "nope.amc"), "-o", str(tmp_path / "v.html")])
    assert e.value.code == 1
    assert not (tmp_path / "v.html").exists()


def test_loopify_html_for_several_inputs_goes_to_a_folder(tmp_path):
    runner = CliRunner()
    r = runner.invoke(cli, ["loopify", str(SAMPLES / "16_15.amc"), str(SAMPLES / "16_35.amc"),
                            "-o", f"{tmp_path / 'loops'}/", "--html", f"{tmp_path / 'pages'}/",
                            "-q"])
    assert r.exit_code == 0, r.output
    for stem in ("16_15", "16_35"):
        d = _page_json((tmp_path / "pages" / f"{stem}_loop.html").read_text())
        take, loop = d["clips"]
        assert take["frames"] == sample(stem).n_frames
        m = loop["frames"] // 3
        assert loop["seams"] == [0, m, 2 * m]
        assert d["tables"][0]["title"] == "seam"


def test_mean_html_plays_the_mean_and_the_inputs_in_step(tmp_path):
    out = tmp_path / "mean.html"
    r = CliRunner().invoke(cli, ["mean", str(SAMPLES / "16_15.amc"), str(SAMPLES / "16_35.amc"),
                                 "--space", "open", "-o", str(tmp_path / "mean.bvh"),
                                 "--html", str(out), "-q"])
    assert r.exit_code == 0, r.output
    d = _page_json(out.read_text())
    assert [c["label"] for c in d["clips"]] == ["mean", "16_15", "16_35"]
    assert d["sync"] == "normalized" and len(d["tracks"]) == 3
    assert [row[0] for row in d["tables"][0]["rows"]] == ["16_15", "16_35"]


def test_cluster_html_of_a_matrix_has_the_figures_and_no_motions(tmp_path):
    csv = tmp_path / "d.csv"
    csv.write_text("name,a,b,c\na,0,1,4\nb,1,0,3\nc,4,3,0\n")
    out = tmp_path / "c.html"
    r = CliRunner().invoke(cli, ["cluster", str(csv), "-k", "2", "--html", str(out), "-q"])
    assert r.exit_code == 0, r.output
    d = _page_json(out.read_text())
    cl = d["cluster"]
    assert d["clips"] == [] and cl["clip_of"] == [-1, -1, -1]
    assert sorted(cl["order"]) == [0, 1, 2] and cl["names"] == ["a", "b", "c"]
    # the heatmap is the matrix in leaf order, colours span the pairs (not the zero diagonal)
    assert (cl["vmin"], cl["vmax"]) == (1.0, 4.0)
    order = cl["order"]
    full = np.array([[0, 1, 4], [1, 0, 3], [4, 3, 0]], dtype=float)
    np.testing.assert_array_equal(np.array(cl["matrix"]), full[np.ix_(order, order)])
