"""Figures of a clustering: dendrogram with coloured labels, heatmap ordered by the tree.

    save_cluster_figure(path, c, D, title)        dendrogram + ordered heatmap of one matrix
    save_comparison_figure(path, panels, title)   dendrograms side by side (e.g. l2 vs shape)

``c`` is a :class:`mocapgeo.library.cluster.Clustering`. Leaf names are coloured by their true
label when the clustering has labels; each cluster's links take the colour of its majority
label (or a colour of its own without labels), so a leaf whose colour differs from its
branch is a misplaced motion. matplotlib (extra ``plot``) is imported only here, without
pyplot (no global state); files are written atomically with fixed metadata, so the same
clustering gives the same bytes.
"""

from __future__ import annotations

import io
import os
from collections.abc import Sequence

import numpy as np
from scipy.cluster.hierarchy import dendrogram

from mocapgeo.errors import MocapError
from mocapgeo.io.atomic import write_bytes

#: colours of the labels / clusters, in sorted label order (matplotlib's tab10)
PALETTE = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2",
           "#7f7f7f", "#bcbd22", "#17becf")
#: colour of the links above the cut
ABOVE_CUT = "#555555"
#: figure height per leaf (inches) and the smallest figure height
INCH_PER_LEAF = 0.16
MIN_HEIGHT = 4.0
#: width (inches) of one dendrogram panel and of the heatmap
DENDROGRAM_WIDTH = 4.5
HEATMAP_WIDTH = 6.0
LEAF_FONT_SIZE = 7
DPI = 120
#: metadata that would otherwise change from run to run or between versions
FIXED_METADATA = {"png": {"Software": None}, "svg": {"Date": None, "Creator": None},
                  "pdf": {"CreationDate": None, "Creator": None, "Producer": None}}


def _matplotlib():
    try:
        from matplotlib.figure import Figure
    except ImportError:
        raise MocapError("plots need matplotlib: pip install 'mocapgeo[plot]'") from None
    return Figure


def _colour(i: int) -> str:
    return PALETTE[i % len(PALETTE)]


def label_colours(labels: Sequence[str]) -> dict[str, str]:
    """{label: colour}, labels in sorted order."""
    return {lab: _colour(i) for i, lab in enumerate(sorted(set(labels)))}


def _cluster_colours(c) -> dict[int, str]:
    """{cluster number: colour}: its majority label's colour, or its own without labels."""
    if c.labels is None:
        return {k: _colour(k - 1) for k in range(1, c.k + 1)}
    colours = label_colours(c.labels)
    out = {}
    labels = np.array(c.labels, dtype=object)
    for k in range(1, c.k + 1):
        members = sorted(labels[c.clusters == k].tolist())
        majority = max(sorted(set(members)), key=members.count)
        out[k] = colours[majority]
    return out


def _link_colour_func(c):
    """scipy ``link_color_func``: a link inside one cluster gets that cluster's colour."""
    colours = _cluster_colours(c)
    owner = [int(x) for x in c.clusters]  # node id -> cluster number, or 0 if mixed
    for a, b, _, _ in c.Z:
        ca, cb = owner[int(a)], owner[int(b)]
        owner.append(ca if ca == cb else 0)
    return lambda node: colours[owner[node]] if owner[node] else ABOVE_CUT


def draw_dendrogram(ax, c, title: str = "") -> list[int]:
    """Draw the tree of ``c`` on ``ax`` (leaves on the left axis, height to the right);
    returns the leaf order (item indices from bottom to top)."""
    d = dendrogram(c.Z, ax=ax, orientation="right", labels=list(c.names),
                   link_color_func=_link_colour_func(c), leaf_font_size=LEAF_FONT_SIZE)
    order = [int(i) for i in d["leaves"]]
    _draw_cut(ax, c, order)
    if c.labels is not None:
        colours = label_colours(c.labels)
        for tick, i in zip(ax.get_yticklabels(), order):
            tick.set_color(colours[c.labels[i]])
        handles = [_patch(colour, lab) for lab, colour in colours.items()]
        handles += [h for h in ax.get_legend_handles_labels()[0]]
        ax.legend(handles=handles, loc="upper right", fontsize=LEAF_FONT_SIZE, frameon=False)
    elif ax.get_legend_handles_labels()[0]:
        ax.legend(loc="upper right", fontsize=LEAF_FONT_SIZE, frameon=False)
    ax.set_xlabel("distance at which the branches merge")
    ax.set_title(title, fontsize=9)
    for side in ("top", "right"):
        ax.spines[side].set_visible(False)
    return order


def cut_height(c) -> float | None:
    """Where the tree is cut: the threshold asked for, else halfway between the last merge
    inside a cluster and the first merge above the cut (None when nothing is cut)."""
    heights = np.asarray(c.Z[:, 2], dtype=np.float64)
    n = len(c.names)
    if c.threshold is not None:
        return float(c.threshold)
    if c.k < 2 or n < 2:
        return None
    inside = float(heights[n - c.k - 1]) if c.k < n else 0.0   # merges 0 .. n-k-1 are inside
    return 0.5 * (inside + float(heights[n - c.k]))


def _draw_cut(ax, c, order: list[int]) -> None:
    """The cut as a dashed line (in the legend) and each cluster's number beside its leaves."""
    cut = cut_height(c)
    if cut is None:
        return
    ax.axvline(cut, color="C3", linestyle="--", linewidth=0.9,
               label=f"cut: {c.k} cluster{'s' if c.k != 1 else ''}")
    # scipy places leaf i (bottom to top) at y = 10 i + 5
    where = {item: 10 * i + 5 for i, item in enumerate(order)}
    for k in range(1, c.k + 1):
        ys = [where[i] for i in range(len(c.names)) if int(c.clusters[i]) == k]
        ax.text(cut, float(np.mean(ys)), f" {k} ", color="white", fontsize=7, ha="center",
                va="center", fontweight="bold",
                bbox={"boxstyle": "round,pad=0.2", "facecolor": _cluster_colours(c)[k],
                      "edgecolor": "none"})


def _patch(colour: str, label: str):
    from matplotlib.patches import Patch

    return Patch(color=colour, label=label)


def _height(n: int) -> float:
    return max(MIN_HEIGHT, INCH_PER_LEAF * n + 1.5)


def save_cluster_figure(path: str, c, D: np.ndarray, title: str = "",
                        metric: str = "") -> None:
    """Dendrogram of ``c`` beside the (N, N) matrix ``D`` with rows and columns in leaf order;
    ``title`` above both (e.g. the source and the linkage), ``metric`` names the colour bar."""
    Figure = _matplotlib()
    n = len(c.names)
    fig = Figure(figsize=(DENDROGRAM_WIDTH + HEATMAP_WIDTH, _height(n)), dpi=DPI)
    ax_tree, ax_map = fig.subplots(1, 2, width_ratios=[DENDROGRAM_WIDTH, HEATMAP_WIDTH])
    order = draw_dendrogram(ax_tree, c, "tree (leaves: motions)")
    M = np.asarray(D, dtype=np.float64)[np.ix_(order, order)]
    off = M[~np.eye(n, dtype=bool)]  # colour range of the pairs, not of the zero diagonal
    import matplotlib

    cmap = matplotlib.colormaps["viridis"].with_extremes(bad="white")  # the diagonal
    shown = np.ma.masked_array(M, mask=np.eye(n, dtype=bool))
    im = ax_map.imshow(shown, origin="lower", cmap=cmap, interpolation="nearest",
                       aspect="auto", vmin=float(off.min()), vmax=float(off.max()))
    leaf_names = [c.names[i] for i in order]
    ax_map.set_xticks(range(n), leaf_names, rotation=90, fontsize=LEAF_FONT_SIZE)
    ax_map.set_yticks(range(n), leaf_names, fontsize=LEAF_FONT_SIZE)
    ax_map.set_title("distances between the motions, in the tree's order", fontsize=9)
    bar = fig.colorbar(im, ax=ax_map, fraction=0.04, pad=0.02)
    bar.set_label(f"{metric} distance" if metric else "distance", fontsize=8)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    save_figure(fig, path)


def save_comparison_figure(path: str, panels: Sequence[tuple[str, object]],
                           title: str = "") -> None:
    """Dendrograms side by side, one per (panel title, Clustering)."""
    Figure = _matplotlib()
    n = max(len(c.names) for _, c in panels)
    fig = Figure(figsize=(DENDROGRAM_WIDTH * len(panels), _height(n)), dpi=DPI)
    axes = np.atleast_1d(fig.subplots(1, len(panels)))
    for ax, (sub, c) in zip(axes, panels):
        draw_dendrogram(ax, c, sub)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    save_figure(fig, path)


def save_figure(fig, path: str) -> None:
    """Render ``fig`` in the format of ``path``'s extension and write it atomically."""
    ext = os.path.splitext(str(path))[1].lower().lstrip(".")
    if ext not in FIXED_METADATA:
        raise MocapError(f"cannot draw a .{ext} file (use .png, .svg or .pdf)", path)
    import matplotlib

    buf = io.BytesIO()
    with matplotlib.rc_context({"svg.hashsalt": "mocapgeo"}):
        fig.savefig(buf, format=ext, metadata=FIXED_METADATA[ext])
    write_bytes(path, buf.getvalue())
