"""The blend figure: one stick-figure strip per motion, A on top, the blends, B at the bottom
(like the paper's Fig. 5), each strip showing evenly spaced frames of one clip."""

from __future__ import annotations

import io

import numpy as np

from mocapgeo.body.kinematics import world_positions
from mocapgeo.io.atomic import write_bytes
from mocapgeo.plot.stick import draw_strip, point_parents

#: figures per strip
STRIP_FIGURES = 8


def plot_blend(rows, path: str) -> None:
    """Write a PNG to ``path``: ``rows`` is a list of (label, Motion), drawn top to bottom."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(rows), 1, figsize=(10, 1.6 * len(rows)), squeeze=False)
    for k, (ax, (label, motion)) in enumerate(zip(axes[:, 0], rows)):
        pos = world_positions(motion)
        frames = np.unique(np.linspace(0, motion.n_frames - 1, STRIP_FIGURES).round().astype(int))
        colour = "C0" if k == 0 else ("C3" if k == len(rows) - 1 else "C2")
        draw_strip(ax, pos, point_parents(motion.skeleton), frames, color=colour)
        ax.set_title(label, fontsize=8, loc="left")
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, metadata={"Software": None})
    plt.close(fig)
    write_bytes(path, buf.getvalue())
