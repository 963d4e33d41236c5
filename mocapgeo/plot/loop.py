"""The loopify figure: joint angles over two repetitions, and the seam as stick figures.

Top: the channels with the largest seam gaps, played twice, before (original window, grey)
and after (loop, colour), the seam marked.  Below: stick figures of the frames around the
seam as played in a loop, before and after, in place (travel removed), like the paper's
Figs. 3 and 4.
"""

from __future__ import annotations

import io

import numpy as np

from mocapgeo.body.kinematics import world_positions
from mocapgeo.io.atomic import write_bytes
from mocapgeo.loop.loopify import in_place_motions
from mocapgeo.plot.stick import draw_strip, point_parents

#: how many joint-angle channels the figure shows
CHANNELS_SHOWN = 4
#: frames on each side of the seam in the stick strips
STRIP_FRAMES = 4
#: step between the strip's frames (frames), so that the strip shows motion
STRIP_STEP = 3


def plot_loop(motion, result, path: str) -> None:
    """Write the figure of ``result`` (a LoopResult of ``motion``) as PNG to ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    m = result.window.n_frames
    before, after = result.before, result.after
    gaps = np.abs(before[m] - before[0])
    chosen = np.argsort(-gaps)[:CHANNELS_SHOWN]
    names = [f"{motion.skeleton.joints[motion.skeleton.channels[c].joint].name} "
             f"r{motion.skeleton.channels[c].axis}" for c in result.columns[chosen]]
    t = np.arange(2 * m + 1) * motion.frame_time
    fig = plt.figure(figsize=(10, 2.0 * CHANNELS_SHOWN / 2 + 4.2), dpi=100)
    grid = fig.add_gridspec(CHANNELS_SHOWN // 2 + 2, 2)
    for n, ch in enumerate(chosen):
        ax = fig.add_subplot(grid[n // 2, n % 2])
        twice_b = np.concatenate([before[:m, ch], before[:m + 1, ch]])
        twice_a = np.concatenate([after[:m, ch], after[:m + 1, ch]])
        ax.plot(t, np.rad2deg(twice_b), color="0.6", linewidth=1.0, label="before")
        ax.plot(t, np.rad2deg(twice_a), color="C0", linewidth=1.2, label="after")
        ax.axvline(m * motion.frame_time, color="C3", linewidth=0.8, linestyle=":")
        ax.set_title(names[n], fontsize=8)
        ax.tick_params(labelsize=7)
        if n == 0:
            ax.legend(fontsize=7, frameon=False)
        ax.set_xlabel("s", fontsize=7)
        ax.set_ylabel("deg", fontsize=7)
    ip_before, ip_after = in_place_motions(motion, result)
    parents = point_parents(motion.skeleton)
    travel = np.asarray(result.split.displacement, dtype=np.float64)
    direction = travel / np.linalg.norm(travel) if np.linalg.norm(travel) > 0 else None
    seam = [(m - STRIP_FRAMES * STRIP_STEP + k * STRIP_STEP) % m
            for k in range(2 * STRIP_FRAMES)]
    for row, (ip, label, color) in enumerate([(ip_before, "before", "0.4"),
                                              (ip_after, "after", "C0")]):
        ax = fig.add_subplot(grid[CHANNELS_SHOWN // 2 + row, :])
        pos = world_positions(ip)
        draw_strip(ax, pos, parents, seam, color=color, labels=seam, direction=direction)
        ax.set_title(f"{label}: frames around the seam (loop played twice)", fontsize=8)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", metadata={"Software": None})
    plt.close(fig)
    write_bytes(path, buf.getvalue())
