"""Stick-figure strips: poses drawn side by side on a matplotlib Axes (paper Figs. 3 and 4).

Shared by the loop and blend figures.  Figures are drawn in a vertical plane: the horizontal
axis of the plot is a chosen ground direction (default: the direction of travel), the vertical
axis is up (y).  Each figure is centred on its root's horizontal position and the figures are
laid out left to right, ``spacing`` apart.
"""

from __future__ import annotations

import numpy as np

from mocapgeo.body.kinematics import GROUND, UP

#: default gap between figures, in skeleton heights (as measured on the drawn poses)
SPACING_HEIGHTS = 0.45


def point_parents(skeleton) -> np.ndarray:
    """(P,) parent point of each point of ``world_positions`` (joints, then end sites); -1 root."""
    parents = [j.parent for j in skeleton.joints]
    parents += [i for i, j in enumerate(skeleton.joints) if j.end_site is not None]
    return np.asarray(parents, dtype=np.intp)


def travel_direction(positions: np.ndarray) -> np.ndarray:
    """(2,) unit ground direction (x, z) of the root's travel, or of its widest spread."""
    root = np.asarray(positions)[:, 0, list(GROUND)]
    d = root[-1] - root[0]
    if np.linalg.norm(d) < 1e-9 * (1.0 + np.abs(root).max()):
        centred = root - root.mean(axis=0)
        _, _, vt = np.linalg.svd(centred + 1e-12, full_matrices=False)
        d = vt[0]
    return d / (np.linalg.norm(d) or 1.0)


def draw_strip(ax, positions: np.ndarray, parents: np.ndarray, frames, spacing=None,
               direction=None, color="C0", alpha=1.0, linewidth=1.2, labels=None,
               start: float = 0.0) -> float:
    """Draw the poses ``positions[frames]`` (positions (F, P, 3)) as a strip on ``ax``.

    parents: (P,) from :func:`point_parents`; spacing: plot units between figures (default
    ``SPACING_HEIGHTS`` of the figure height); direction: (2,) ground direction for the plot's
    horizontal axis (default :func:`travel_direction`); labels: text under each figure;
    start: horizontal position of the first figure.  Returns the position after the last.
    """
    p = np.asarray(positions, dtype=np.float64)
    frames = list(frames)
    if direction is None:
        direction = travel_direction(p)
    u = np.zeros(3)
    u[list(GROUND)] = direction
    height = float(np.ptp(p[frames][..., UP])) or 1.0
    if spacing is None:
        spacing = SPACING_HEIGHTS * height
    floor = float(p[frames][..., UP].min())
    x = start
    for n, f in enumerate(frames):
        pose = p[f].copy()
        pose[:, list(GROUND)] -= p[f, 0, list(GROUND)]
        h = pose @ u + x
        v = pose[:, UP]
        segs = [(c, parents[c]) for c in range(len(parents)) if parents[c] >= 0]
        for c, par in segs:
            ax.plot([h[par], h[c]], [v[par], v[c]], color=color, alpha=alpha,
                    linewidth=linewidth, solid_capstyle="round")
        if labels is not None:
            ax.text(x, floor - 0.06 * height, str(labels[n]), ha="center", va="top",
                    fontsize=7, color=color)
        x += spacing
    ax.set_aspect("equal")
    ax.axis("off")
    return x
