"""The pages: which clips, lanes, tables and figures each command's ``--html`` shows.

    view_page(motions, labels)              motions side by side
    loop_page(motion, result, repeats)      the take and its loop played several times, seams
    blend_page(a, blends, b, s_values)      A, each s, B in step, a slider over s
    mean_page(motions, labels, mean)        the inputs and their mean in step
    cluster_page(c, D, motions)             dendrogram, ordered heatmap, a clip per leaf
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np
from scipy.cluster.hierarchy import dendrogram

from mocapgeo.body.kinematics import world_positions
from mocapgeo.body.model import Motion
from mocapgeo.loop.loopify import _frames
from mocapgeo.plot.cluster import _link_colour_func, label_colours
from mocapgeo.view.clips import chained, clip_of
from mocapgeo.view.html import Page, Table, Track

#: how many times the loop page plays the loop in a row
LOOP_REPEATS = 3


def _fmt(x) -> str:
    return "-" if x is None else f"{x:.3g}"


def _report(r) -> dict:
    """A report as a dict (reports are dicts or objects with ``to_dict()``)."""
    return r.to_dict() if hasattr(r, "to_dict") else dict(r)


def view_page(motions: Sequence[Motion], labels: Sequence[str], sync: str = "real",
              trails: bool = False, title: str = "") -> Page:
    """One lane per motion, played at each file's fps (``sync='real'``) or stretched to one
    period (``'normalized'``)."""
    clips = tuple(clip_of(m, lab) for m, lab in zip(motions, labels))
    tracks = tuple(Track(lab, (i,)) for i, lab in enumerate(labels))
    return Page(title or ", ".join(labels), "view", clips, tracks, sync=sync, trails=trails)


def loop_page(motion: Motion, result, label: str, repeats: int = LOOP_REPEATS,
              trails: bool = True) -> Page:
    """The take, and its loop played ``repeats`` times in a row (each cycle carried on by the
    loop's own travel and turn), its seams flashed, the seam measures in a table."""
    rep = _report(result.report)
    loop = result.motion
    m = loop.n_frames
    cycle = world_positions(loop)
    closing = cycle[0] if rep["method"]["in_place"] else _closing_pose(result, loop)
    world = chained(cycle, closing, repeats)
    seams = tuple(k * m for k in range(repeats))
    w = rep["window"]
    take = clip_of(motion, f"{label} (take, loop of frames {w['start']}..{w['end'] - 1})",
                   seams=(w["start"], w["end"]))
    looped = clip_of(loop, f"{label} loop x{repeats}", world=world)
    looped = _with_seams(looped, seams)
    b, a = rep["before"], rep["after"]
    rows = [("pose gap, max (deg)", _fmt(b["pose_gap_max_deg"]), _fmt(a["pose_gap_max_deg"])),
            ("velocity gap (deg/s)", _fmt(b["velocity_gap_deg_s"]),
             _fmt(a["velocity_gap_deg_s"])),
            ("seam jerk / median", _fmt(b["jerk_ratio"]), _fmt(a["jerk_ratio"])),
            ("world gap, max", _fmt(b["world_gap_max"]), _fmt(a["world_gap_max"])),
            ("world seam step / median", _fmt(b["world_step_ratio"]),
             _fmt(a["world_step_ratio"]))]
    root = rep["root"]
    info = [("window", f"frames {w['start']}..{w['end'] - 1}"),
            ("frames", str(w["frames"])), ("seconds", _fmt(w["seconds"])),
            ("cycles", str(w["cycles"] or "-")), ("chosen", str(w["chosen"])),
            ("root travel per cycle", _fmt(root["distance"])),
            ("turn per cycle (deg)", _fmt(root["turn_deg"]))]
    tables = (Table("seam", ("measure", "before", "after"), tuple(rows)),
              Table("loop", ("", ""), tuple(info)))
    return Page(f"loop of {label}", "loop", (take, looped),
                (Track(take.label, (0,)), Track(looped.label, (1,))), sync="real",
                trails=trails, tables=tables)


def _closing_pose(result, loop: Motion) -> np.ndarray:
    """(P, 3) world pose one cycle after frame 0 of a loop written with its drift: the closing
    end of the loop's curve, with the cycle's turn and travel."""
    full = _frames(result.source_frames, result.curve_after, result.split, result.layout,
                   loop.skeleton, False)
    return world_positions(loop.with_frames(full[-1:]))[0]


def _with_seams(c, seams):
    return replace(c, seams=tuple(int(s) for s in seams))


def blend_page(a: Motion, blends: Sequence[Motion], b: Motion, s_values: Sequence[float],
               labels: tuple[str, str] = ("A", "B"), trails: bool = False) -> Page:
    """A, the blends and B in step (time-normalized); several s: one lane with a slider."""
    la, lb = labels
    clips = [clip_of(a, f"{la} (s = 0)")]
    clips += [clip_of(m, f"s = {s:.2f}") for s, m in zip(s_values, blends)]
    clips.append(clip_of(b, f"{lb} (s = 1)"))
    n = len(blends)
    middle = Track("blend", tuple(range(1, n + 1)), tuple(float(s) for s in s_values), "s")
    tracks = (Track(clips[0].label, (0,)), middle, Track(clips[-1].label, (n + 1,)))
    rows = tuple((f"{s:.2f}", str(m.n_frames), f"{m.duration:.3f}")
                 for s, m in zip(s_values, blends))
    return Page(f"blend {la} -> {lb}", "blend", tuple(clips), tracks, sync="normalized",
                trails=trails, tables=(Table("blends", ("s", "frames", "seconds"), rows),))


def mean_page(motions: Sequence[Motion], labels: Sequence[str], mean: Motion,
              distances: Sequence[float] = (), trails: bool = False) -> Page:
    """The mean and the inputs in step (time-normalized), distances to the mean beside."""
    clips = (clip_of(mean, "mean"),) + tuple(clip_of(m, lab) for m, lab in zip(motions, labels))
    tracks = tuple(Track(c.label, (i,)) for i, c in enumerate(clips))
    rows = tuple((lab, f"{d:.4f}") for lab, d in zip(labels, distances))
    tables = (Table("distance to the mean", ("motion", "distance"), rows),) if rows else ()
    return Page(f"mean of {len(motions)} motions", "mean", clips, tracks, sync="normalized",
                trails=trails, tables=tables)


def cluster_page(c, D: np.ndarray, motions: dict, title: str = "") -> Page:
    """Dendrogram and heatmap of clustering ``c`` (coloured as :mod:`mocapgeo.plot.cluster`'s
    figure), one clip per leaf with a motion in ``motions`` ({name: Motion}); clicking a leaf
    plays its clip.  Without motions (a matrix input) the figures alone."""
    d = dendrogram(c.Z, no_plot=True, labels=list(c.names),
                   link_color_func=_link_colour_func(c))
    order = [int(i) for i in d["leaves"]]
    names = list(c.names)
    with_motion = [n for n in names if n in motions]
    clips = tuple(clip_of(motions[n], n) for n in with_motion)
    clip_index = {n: i for i, n in enumerate(with_motion)}
    leaf_colour = ([label_colours(c.labels)[c.labels[i]] for i in range(len(names))]
                   if c.labels is not None else ["#222222"] * len(names))
    M = np.asarray(D, dtype=np.float64)[np.ix_(order, order)]
    off = M[~np.eye(len(names), dtype=bool)]
    cluster = {"names": names, "order": order, "icoord": d["icoord"], "dcoord": d["dcoord"],
               "link_colours": d["color_list"], "leaf_colours": leaf_colour,
               "clusters": [int(k) for k in c.clusters],
               "labels": list(c.labels) if c.labels is not None else None,
               "clip_of": [clip_index.get(n, -1) for n in names],
               "matrix": [[float(v) for v in row] for row in M],
               "vmin": float(off.min()) if off.size else 0.0,
               "vmax": float(off.max()) if off.size else 1.0}
    tracks = (Track("selected", tuple(range(len(clips)))),) if clips else ()
    return Page(title or f"clustering, {c.method} linkage", "cluster", clips, tracks,
                sync="real", cluster=cluster)
