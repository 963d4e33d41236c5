"""The HTML document: one file holding the page data (JSON, positions as float32 base64), the
renderer (``viewer.js``) and its style (``viewer.css``), with no external reference at all.

Same page data => same bytes: JSON with sorted keys, Python's shortest float repr, little-endian
float32, no dates or random ids.
"""

from __future__ import annotations

import base64
import html as html_escape
import json
import math
from dataclasses import dataclass, field
from importlib import resources

import numpy as np

from mocapgeo.io.atomic import write_text
from mocapgeo.view.clips import Clip

#: clip colours in order (matplotlib's tab10, as the PNG figures)
CLIP_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2",
                "#7f7f7f", "#bcbd22", "#17becf")
#: playback clocks: every clip at its own fps, or all stretched to one period
SYNC_MODES = ("real", "normalized")


@dataclass(frozen=True)
class Track:
    """One lane of the scene: the clips it can show (indices into the page's clips); with
    several, ``values`` (one per clip) label a slider choosing the one shown."""

    label: str
    clips: tuple[int, ...]
    values: tuple[float, ...] = ()
    value_name: str = ""


@dataclass(frozen=True)
class Table:
    """A table beside the scene: a title, column heads and rows of text cells."""

    title: str
    columns: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]


@dataclass(frozen=True)
class Page:
    """Everything one HTML file shows.

    kind: 'view', 'loop', 'blend', 'mean' or 'cluster'; sync: one of SYNC_MODES;
    trails: foot trails shown at first; cluster: the dendrogram / heatmap data (see
    :func:`mocapgeo.view.pages.cluster_page`) or None.
    """

    title: str
    kind: str
    clips: tuple[Clip, ...]
    tracks: tuple[Track, ...]
    sync: str = "real"
    trails: bool = False
    tables: tuple[Table, ...] = ()
    cluster: dict | None = field(default=None, hash=False)

    def __post_init__(self):
        if self.sync not in SYNC_MODES:
            raise ValueError(f"sync must be one of {SYNC_MODES}, not {self.sync!r}")


def _asset(name: str) -> str:
    return resources.files("mocapgeo.view").joinpath(name).read_text(encoding="utf-8")


def _b64(a: np.ndarray) -> str:
    return base64.b64encode(np.ascontiguousarray(a, dtype="<f4").tobytes()).decode("ascii")


def json_ready(x):
    """JSON-ready copy: floats must be finite (NaN/inf become None), arrays become lists."""
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    if isinstance(x, dict):
        return {str(k): json_ready(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [json_ready(v) for v in x]
    if isinstance(x, np.ndarray):
        return json_ready(x.tolist())
    if isinstance(x, np.generic):
        return json_ready(x.item())
    return x


def clip_data(c: Clip, colour: str) -> dict:
    """The JSON of one clip; ``data`` is its (F, P, 3) float32 points, base64."""
    f, p, _ = c.points.shape
    lo, hi = c.points.min(axis=(0, 1)), c.points.max(axis=(0, 1))
    return {"label": c.label, "frames": f, "points": p, "fps": c.fps, "height": c.height,
            "origin": [float(v) for v in c.origin], "parents": list(c.parents),
            "feet": list(c.feet), "seams": list(c.seams), "colour": colour,
            "lo": [float(v) for v in lo], "hi": [float(v) for v in hi], "data": _b64(c.points)}


def page_data(page: Page) -> dict:
    return {"title": page.title, "kind": page.kind, "sync": page.sync, "trails": page.trails,
            "clips": [clip_data(c, CLIP_COLOURS[i % len(CLIP_COLOURS)])
                      for i, c in enumerate(page.clips)],
            "tracks": [{"label": t.label, "clips": list(t.clips), "values": list(t.values),
                        "value_name": t.value_name} for t in page.tracks],
            "tables": [{"title": t.title, "columns": list(t.columns),
                        "rows": [list(r) for r in t.rows]} for t in page.tables],
            "cluster": page.cluster}


def render(page: Page) -> str:
    """The whole HTML document of ``page``."""
    data = json.dumps(json_ready(page_data(page)), sort_keys=True, separators=(",", ":"),
                      allow_nan=False)
    # inside <script>, "</" would end the element: JSON allows the escaped solidus
    data = data.replace("</", "<\\/")
    title = html_escape.escape(page.title)
    return (_asset("viewer.html")
            .replace("@TITLE@", title)
            .replace("@CSS@", _asset("viewer.css"))
            .replace("@JS@", _asset("viewer.js"))
            .replace("@DATA@", data))


def write(page: Page, path: str) -> None:
    """Write the page to ``path`` atomically."""
    write_text(path, render(page))
