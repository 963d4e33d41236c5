"""The loopify figure: joint angles over two repetitions, and the seam as stick figures.

Title: the file, the loop's frames and the largest pose gap at the seam before and after.
Top: the channels with the largest seam gaps, played twice, before (the take's frames, grey)
and after (the loop, colour), the seam marked and in the legend.  Below: stick figures of
the frames around the seam as played in a loop, before and after, in place (travel removed),
the seam marked.
"""

from __future__ import annotations

import io
import os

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


def plot_loop(motion, result, path: str, source: str = "") -> None:
    """Write the figure of ``result`` (a LoopResult of ``motion``, read from the file
    ``source``) as PNG to ``path``."""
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
        ax.plot(t, np.rad2deg(twice_b), color="0.6", linewidth=1.0,
                label="before (the take's frames)")
        ax.plot(t, np.rad2deg(twice_a), color="C0", linewidth=1.2, label="after (the loop)")
        ax.axvline(m * motion.frame_time, color="C3", linewidth=0.9, linestyle=":",
                   label="seam (last frame -> frame 0)")
        ax.set_title(f"{names[n]} (gap at the seam before: {gaps[ch] * 180 / np.pi:.2g} deg)",
                     fontsize=8)
        ax.tick_params(labelsize=7)
        if n == 0:
            ax.legend(fontsize=7, frameon=False, loc="best")
        ax.set_xlabel("time, loop played twice (s)", fontsize=7)
        ax.set_ylabel("joint angle (deg)", fontsize=7)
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
        end = draw_strip(ax, pos, parents, seam, color=color, labels=seam, direction=direction)
        seam_x = (STRIP_FRAMES - 0.5) * end / len(seam)   # between frame m - step and 0
        ax.axvline(seam_x, color="C3", linewidth=0.9, linestyle=":")
        ax.set_title(f"{label}: the frames around the seam (red dots), every {STRIP_STEP} "
                     "frames, numbered as in the loop", fontsize=8)
    rep = result.report.to_dict()
    w, gap_b, gap_a = rep["window"], rep["before"], rep["after"]
    name = os.path.basename(source) if source else "motion"
    fig.suptitle(f"{name}: loop of frames {w['start']}..{w['end'] - 1} ({w['frames']} frames, "
                 f"{w['seconds']:.2f} s); largest pose gap at the seam "
                 f"{_deg(gap_b['pose_gap_max_deg'])} -> {_deg(gap_a['pose_gap_max_deg'])} deg",
                 fontsize=9)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", metadata={"Software": None})
    plt.close(fig)
    write_bytes(path, buf.getvalue())


#: a pose gap below this (degrees) is printed as 0 in the title
ZERO_DEG = 1e-6


def _deg(value) -> str:
    if value is None:
        return "-"
    return "0" if abs(value) < ZERO_DEG else f"{value:.2g}"
