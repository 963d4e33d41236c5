"""The blend figure: one stick-figure strip per motion, A on top, the blends, B at the bottom,
each strip showing evenly spaced frames of one clip (time under each figure), the figure as
wide as the strips so that nothing is left empty."""

from __future__ import annotations

import io

import numpy as np

from mocapgeo.body.kinematics import UP, world_positions
from mocapgeo.io.atomic import write_bytes
from mocapgeo.plot.stick import draw_strip, point_parents

#: figures per strip
STRIP_FIGURES = 8
#: gap between figures, in skeleton heights (wider than the strips' default: walks spread out)
SPACING_HEIGHTS = 0.7
#: figure width (inches); each strip's height follows from its drawn aspect
WIDTH_IN = 10.0
#: room for a strip's title and time labels (inches)
STRIP_MARGIN_IN = 0.55


def plot_blend(rows, path: str, title: str = "") -> None:
    """Write a PNG to ``path``: ``rows`` is a list of (label, Motion), drawn top to bottom;
    ``title`` goes above them (e.g. the files and the blend space)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    positions = [world_positions(motion) for _, motion in rows]
    height = max(float(np.ptp(p[..., UP])) for p in positions) or 1.0
    spacing = SPACING_HEIGHTS * height
    aspect = (1.25 * height) / (STRIP_FIGURES * spacing)        # drawn height / width
    strip_in = WIDTH_IN * aspect + STRIP_MARGIN_IN
    top_in = 0.45 if title else 0.1
    fig, axes = plt.subplots(len(rows), 1, figsize=(WIDTH_IN, strip_in * len(rows) + top_in),
                             squeeze=False)
    for k, (ax, (label, motion), pos) in enumerate(zip(axes[:, 0], rows, positions)):
        frames = np.unique(np.linspace(0, motion.n_frames - 1, STRIP_FIGURES).round().astype(int))
        colour = "C0" if k == 0 else ("C3" if k == len(rows) - 1 else "C2")
        times = [f"{f * motion.frame_time:.2f} s" for f in frames]
        draw_strip(ax, pos, point_parents(motion.skeleton), frames, color=colour,
                   spacing=spacing, labels=times, start=0.5 * spacing)
        ax.set_xlim(0.0, STRIP_FIGURES * spacing)
        ax.set_title(f"{label}: {motion.n_frames} frames, {motion.duration:.2f} s", fontsize=8,
                     loc="left")
    if title:
        fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, metadata={"Software": None})
    plt.close(fig)
    write_bytes(path, buf.getvalue())
