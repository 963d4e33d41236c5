"""Benchmark of the HTML viewer in Debian's headless chromium (selenium, nothing downloaded).

Measured in this run, on the sample walk ``16_15.amc`` (38 points) and a 60-point version of it
(its FK points plus 22 bone midpoints, what a 60-joint skeleton draws):

- the size of the page of one 500-frame take, and of the renderer alone (script, style, shell);
- one full scene draw (grid, shadows, bones, joints, labels, the controls' text) at
  1280 x 800, read back so that it is rasterized: 5 clips of 60 points against 1 clip of 38
  (the baseline), the best of a few batches' means;
- frames drawn per second while playing 5 clips of 60 points (the browser's frame clock);
- opening a 10,000-frame take: the script's time from start to the first frame drawn, and
  the page's load event, against a 500-frame take (the baseline), best of a few openings.

    .venv/bin/python bench/viewer.py [--results]     (--results writes docs/results/viewer.md)
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from dataclasses import replace

import numpy as np
from _paths import ROOT, SAMPLES

sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))
RESULTS = ROOT / "docs" / "results" / "viewer.md"
#: the targets of the viewer
TARGET_FPS = 60
TARGET_OPEN_S = 1.0
TARGET_500_BYTES = 1_500_000
#: draws averaged per batch, batches and page openings (the best is kept: the machine is
#: shared, the least disturbed run is the one that measures the page), seconds of play counted
DRAWS = 40
BATCHES = 5
OPENINGS = 3
PLAY_S = 3.0


def sixty_points(clip):
    """The clip with 22 bone midpoints added (60 points), each a child of its bone's start."""
    bones = [(j, p) for j, p in enumerate(clip.parents) if p >= 0][:60 - clip.points.shape[1]]
    mids = np.stack([(clip.points[:, j] + clip.points[:, p]) / 2 for j, p in bones], axis=1)
    return replace(clip, points=np.concatenate([clip.points, mids], axis=1).astype("<f4"),
                   parents=clip.parents + tuple(p for _, p in bones))


def tiled(motion, frames: int):
    reps = -(-frames // motion.n_frames)
    return motion.with_frames(np.tile(motion.frames, (reps, 1))[:frames])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--results", action="store_true", help=f"write {RESULTS.relative_to(ROOT)}")
    args = ap.parse_args(argv)
    import browser

    from mocapgeo import __version__
    from mocapgeo.io import load
    from mocapgeo.view.clips import clip_of
    from mocapgeo.view.html import Page, Track, render

    why = browser.why_not()
    if why:
        print(f"bench/viewer.py: {why}", file=sys.stderr)
        return 1
    walk = load(str(SAMPLES / "16_15.amc"))
    base = clip_of(walk, "16_15")
    wide = sixty_points(base)

    def page(clips):
        return render(Page("bench", "view", tuple(clips),
                           tuple(Track(c.label, (i,)) for i, c in enumerate(clips))))

    sizes = {"500": len(page([clip_of(tiled(walk, 500), "500")]).encode()),
             "10000": len(page([clip_of(tiled(walk, 10_000), "10k")]).encode()),
             "renderer": len(page([]).encode())}
    rows = []
    with tempfile.TemporaryDirectory() as tmp, browser.chromium() as d:
        def open_page(name, clips):
            path = os.path.join(tmp, name)
            with open(path, "w", encoding="utf-8") as fh:
                fh.write(page(clips))
            d.get("file://" + path)
            return d.execute_script(
                "const n = performance.getEntriesByType('navigation')[0];"
                "return [window.mocapgeo.startupMs, n.loadEventEnd];")

        # each draw is read back (one pixel), so that the canvas is rasterized, not only
        # recorded: the time of what a frame costs on screen
        draws = (f"const g = document.getElementById('scene').getContext('2d'), t0 = "
                 f"performance.now(); for (let i = 0; i < {DRAWS}; i++) {{ "
                 f"window.mocapgeo.seek(0, (i * 7) % window.mocapgeo.clips[0].frames); "
                 f"g.getImageData(0, 0, 1, 1); }} return (performance.now() - t0) / {DRAWS};")

        def draw_ms():
            d.execute_script(draws)  # warm-up
            return min(d.execute_script(draws) for _ in range(BATCHES))

        def open_best(name, clips):
            runs = [open_page(name, clips) for _ in range(OPENINGS)]
            return min(r[0] for r in runs), min(r[1] for r in runs)

        open_page("one.html", [base])
        one = draw_ms()
        open_page("five.html", [replace(wide, label=f"clip {i}") for i in range(5)])
        five = draw_ms()
        d.execute_script("window.mocapgeo.play()")
        n0 = d.execute_script("return window.mocapgeo.draws()")
        time.sleep(PLAY_S)
        fps = (d.execute_script("return window.mocapgeo.draws()") - n0) / PLAY_S
        open_page("warm.html", [clip_of(tiled(walk, 500), "500")])  # the browser's first page
        small = open_best("500.html", [clip_of(tiled(walk, 500), "500")])
        big = open_best("10k.html", [clip_of(tiled(walk, 10_000), "10k")])
    rows = [
        ("page of one 500-frame take (bytes)", f"{sizes['500']:,}",
         f"< {TARGET_500_BYTES:,} plus the library"),
        ("renderer alone: script, style, shell (bytes)", f"{sizes['renderer']:,}", ""),
        ("page of one 10,000-frame take (bytes)", f"{sizes['10000']:,}", ""),
        ("one draw, 1 clip x 38 points (ms)", f"{one:.2f}", "baseline"),
        ("one draw, 5 clips x 60 points (ms)", f"{five:.2f}",
         f"{five / one:.1f}x baseline; {1000 / five:.0f} draws/s possible"),
        ("frames drawn per second, playing 5 x 60", f"{fps:.1f}", f"target {TARGET_FPS}"),
        ("open 500 frames: script to first frame (ms)", f"{small[0]:.0f}", "baseline"),
        ("open 500 frames: load event (ms)", f"{small[1]:.0f}", ""),
        ("open 10,000 frames: script to first frame (ms)", f"{big[0]:.0f}",
         f"{big[0] / max(small[0], 1e-9):.1f}x baseline"),
        ("open 10,000 frames: load event (ms)", f"{big[1]:.0f}",
         f"target < {TARGET_OPEN_S * 1000:.0f}"),
    ]
    load_avg = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    lines = ["# Viewer: page size, draw time, opening time", "",
             (f"Written by `bench/viewer.py --results` (mocapgeo {__version__}, "
              f"{browser.chromium_version()}, headless, software rendering, "
              f"1280 x 800; load average {load_avg:.1f} at the end of the run)."), "",
             "| measure | value | against |", "| --- | ---: | --- |"]
    lines += [f"| {a} | {b} | {c} |" for a, b, c in rows]
    text = "\n".join(lines) + "\n"
    print(text)
    if args.results:
        RESULTS.parent.mkdir(parents=True, exist_ok=True)
        RESULTS.write_text(text, encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
