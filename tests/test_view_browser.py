"""The HTML pages in a real browser (Debian's headless chromium through selenium).

For the pages of ``view``, ``loopify --html``, ``blend --html`` and ``cluster --html`` on the
samples: they load from file:// with no console error and no request but the page itself, the
positions the renderer draws at frames 0, n/2 and n-1 are the tool's forward kinematics, play
advances the frame counter, a dendrogram leaf plays its motion, and screenshots are not blank
and change between two frames.
"""

from __future__ import annotations

import functools
import io
import time

import browser
import numpy as np
import pytest
from click.testing import CliRunner
from conftest import SAMPLES, sample

from mocapgeo.body.kinematics import world_positions
from mocapgeo.cli.main import cli

pytestmark = [pytest.mark.browser,
              pytest.mark.skipif(browser.why_not() is not None,
                                 reason=f"no browser test: {browser.why_not()}")]

#: positions agree to this many body heights (float32 near the capture area)
TOLERANCE = 1e-5
#: the blend of the pages
S_VALUES = (0.25, 0.5)
#: longest wait (seconds) for the page to play on a loaded machine
PLAY_WAIT = 10.0


@pytest.fixture(scope="module")
def pages(tmp_path_factory):
    """{kind: path} of the four pages, written by the command line."""
    d = tmp_path_factory.mktemp("pages")
    walk, run, jump = (str(SAMPLES / f"16_{n}.amc") for n in ("15", "35", "01"))
    runs = {"view": ["view", walk, run, jump, "-o", str(d / "view.html")],
            "loop": ["loopify", walk, "-o", str(d / "loop.bvh"), "--html", str(d / "loop.html")],
            "blend": ["blend", walk, run, "--space", "shape", "-o", str(d / "b_{s}.bvh"),
                      "--html", str(d / "blend.html")] + [a for s in S_VALUES
                                                           for a in ("-s", str(s))],
            "cluster": ["cluster", walk, run, jump, "-k", "2", "-o", str(d / "c.csv"),
                        "--html", str(d / "cluster.html")]}
    out = {}
    for kind, args in runs.items():
        r = CliRunner().invoke(cli, args + ["-q"])
        assert r.exit_code == 0, r.output
        out[kind] = d / f"{kind}.html"
    return out


@pytest.fixture(scope="module")
def driver():
    with browser.chromium() as d:
        d.get("about:blank")
        browser.requests(d), browser.console_problems(d)  # the browser's own start-up
        yield d


def _open(driver, path):
    url = path.as_uri()
    driver.get(url)
    assert driver.execute_script("return typeof window.mocapgeo") == "object"
    return url


@functools.cache
def _expected(kind: str) -> list[np.ndarray]:
    """The tool's FK of each clip of a page, (F, P, 3) file units; None: checked otherwise."""
    walk, run, jump = sample("16_15"), sample("16_35"), sample("16_01")
    if kind in ("view", "cluster"):  # clips in name order: 16_01, 16_15, 16_35
        return [world_positions(m) for m in (jump, walk, run)]
    if kind == "loop":
        from mocapgeo.loop.loopify import loopify

        return [world_positions(walk), world_positions(loopify(walk).motion)]
    from mocapgeo.blending.blend import blend

    res = blend(walk, run, list(S_VALUES) + [0.0, 1.0], space="shape", skeleton=walk.skeleton,
                windows=(None, None))
    a, b = res.motions[len(S_VALUES):]
    return [world_positions(m) for m in [a, *res.motions[:len(S_VALUES)], b]]


def _page_points(driver, m: int, f: int) -> np.ndarray:
    """(P, 3) file units of clip m at frame f, as the renderer drew it after a seek."""
    drawn = driver.execute_script(f"window.mocapgeo.seek({m}, {f}); return window.mocapgeo.drawn({m})")
    assert drawn["frame"] == f
    info = driver.execute_script(f"return window.mocapgeo.clips[{m}]")
    q = np.asarray(drawn["positions"], dtype=np.float64).reshape(-1, 3)
    return np.asarray(info["origin"]) + info["height"] * q, info


def _show(driver, m: int) -> None:
    """Make clip m visible: every blend side by side, or the leaf of clip m clicked."""
    if m in driver.execute_script("return window.mocapgeo.visible()"):
        return
    if driver.find_element("id", "slider-box").is_displayed():
        driver.find_element("id", "expand").click()
    else:
        item = driver.execute_script(
            "return JSON.parse(document.getElementById('mocapgeo-data').textContent)"
            f".cluster.clip_of.indexOf({m})")
        driver.execute_script(f"window.mocapgeo.selectLeaf({item})")
    assert m in driver.execute_script("return window.mocapgeo.visible()")


@pytest.mark.parametrize("kind", ["view", "loop", "blend", "cluster"])
def test_page_loads_offline_without_errors(driver, pages, kind):
    url = _open(driver, pages[kind])
    time.sleep(0.3)
    assert browser.console_problems(driver) == []
    assert set(browser.requests(driver)) == {url}


@pytest.mark.parametrize("kind", ["view", "loop", "blend", "cluster"])
def test_drawn_positions_are_the_forward_kinematics(driver, pages, kind):
    _open(driver, pages[kind])
    expected = _expected(kind)
    assert driver.execute_script("return window.mocapgeo.clips.length") == len(expected)
    for m, w in enumerate(expected):
        _show(driver, m)
        n = driver.execute_script(f"return window.mocapgeo.clips[{m}].frames")
        if kind == "loop" and m == 1:
            _check_chained_loop(driver, w, n)
            continue
        assert n == len(w)
        for f in (0, n // 2, n - 1):
            got, info = _page_points(driver, m, f)
            assert np.abs(got - w[f]).max() < TOLERANCE * info["height"], (kind, m, f)


def _check_chained_loop(driver, cycle: np.ndarray, n: int) -> None:
    """The loop clip plays the loop's FK in its first cycle; later cycles are the same poses
    moved rigidly (equal distances between all points)."""
    period = len(cycle)
    assert n % period == 0 and n // period > 1
    for f in (0, period // 2, period - 1):
        got, info = _page_points(driver, 1, f)
        assert np.abs(got - cycle[f]).max() < TOLERANCE * info["height"]
    for f in (n // 2, n - 1):
        got, info = _page_points(driver, 1, f)
        want = cycle[f % period]
        dg = np.linalg.norm(got[:, None] - got[None], axis=-1)
        dw = np.linalg.norm(want[:, None] - want[None], axis=-1)
        assert np.abs(dg - dw).max() < 4 * TOLERANCE * info["height"]


def _counter(driver) -> int:
    text = driver.find_element("id", "frame").text  # "frame 12 / 470"
    return int(text.split()[1])


def _wait_for_frame_change(driver, before: int) -> int:
    t0 = time.monotonic()
    while time.monotonic() - t0 < PLAY_WAIT:
        now = _counter(driver)
        if now != before:
            return now
        time.sleep(0.1)
    return before


@pytest.mark.parametrize("kind", ["view", "loop", "blend", "cluster"])
def test_play_advances_the_frame_counter(driver, pages, kind):
    _open(driver, pages[kind])
    driver.execute_script("window.mocapgeo.seek(window.mocapgeo.visible()[0], 0)")
    assert _counter(driver) == 0
    driver.find_element("id", "play").click()
    assert driver.execute_script("return window.mocapgeo.playing()")
    assert _wait_for_frame_change(driver, 0) > 0


def test_clicking_a_leaf_plays_that_motion(driver, pages):
    _open(driver, pages["cluster"])
    labels = driver.execute_script("return window.mocapgeo.clips.map(c => c.label)")
    for name in ("16_35", "16_01"):
        driver.find_element("css selector", f".leaf[data-name='{name}']").click()
        shown = driver.execute_script("return window.mocapgeo.visible()")
        assert [labels[i] for i in shown] == [name]
        assert driver.execute_script("return window.mocapgeo.playing()")
        assert _wait_for_frame_change(driver, 0) > 0


def _scene(driver) -> np.ndarray:
    """(h, w, 3) the screenshot's pixels of the 3D scene (the canvas)."""
    from PIL import Image

    img = np.asarray(Image.open(io.BytesIO(driver.get_screenshot_as_png())).convert("RGB"))
    r = driver.find_element("id", "scene").rect
    x, y = int(r["x"]), int(r["y"])
    return img[y:y + int(r["height"]), x:x + int(r["width"])].astype(np.int32)


def _rgb(hex_colour: str) -> np.ndarray:
    return np.array([int(hex_colour[k:k + 2], 16) for k in (1, 3, 5)])


@pytest.mark.parametrize("kind", ["view", "loop", "blend", "cluster"])
def test_screenshots_are_not_blank_and_change(driver, pages, kind):
    pytest.importorskip("PIL", reason="screenshots are decoded with Pillow (extra plot)")
    _open(driver, pages[kind])
    m = driver.execute_script("return window.mocapgeo.visible()[0]")
    n = driver.execute_script(f"return window.mocapgeo.clips[{m}].frames")
    colour = _rgb(driver.execute_script(
        f"return JSON.parse(document.getElementById('mocapgeo-data').textContent)"
        f".clips[{m}].colour"))
    shots = []
    for f in (n // 4, n // 2):  # frames without a seam flash
        driver.execute_script(f"window.mocapgeo.seek({m}, {f})")
        shots.append(_scene(driver))
    for img in shots:
        # the figure is drawn: many pixels of its colour on the light background
        assert (np.abs(img - colour).sum(axis=-1) < 60).sum() > 150, "the scene is blank"
    assert (np.abs(shots[0] - shots[1]).sum(axis=-1) > 30).sum() > 200
