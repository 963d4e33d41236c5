"""Does `closed` work on one canonical gait cycle per take?  (issue 6: the paper's C^c metric)

Whole takes rescaled to [0, 1] hold different numbers of steps at different phases, so their
projected SRVs are nearly orthogonal (subject16_closed.py).  Here each take is cut to one gait
cycle (the loop window of ``mocapgeo loopify``, ``window.find_window(cycles=1)``; takes without
a period, the jumps, keep all their frames) and started at a canonical event, the frame where
the left knee (``ltibia``) reaches farthest forward of the root in the body's heading frame.
Curves: joint rotation vectors + heading x5 (the distance defaults, without the route), M = 100,
projected onto C^c; distance: the angle on C^c (the path-straightening length differs from it by
well under the spread between takes).  Prints ARI per linkage and leave-one-out 1-NN for the
3 coarse and the 9 fine labels of subject 16.

    python studies/subject16_closed_cycle/subject16_closed_cycle.py
"""

from __future__ import annotations

import argparse
import glob
import os
import sys

from mocapgeo.threads import single_blas_thread

single_blas_thread()

import numpy as np

from mocapgeo import io
from mocapgeo.body.features import joint_rotation_vectors
from mocapgeo.body.kinematics import point_names, world_positions
from mocapgeo.errors import MocapError
from mocapgeo.io.labels import read_labels
from mocapgeo.library import cluster as cl
from mocapgeo.library import evaluate as ev
from mocapgeo.library import motion_curves
from mocapgeo.loop import window
from mocapgeo.manifold import closed as closed_curves
from mocapgeo.manifold import curves, sphere

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "bench"))
from _paths import LABELS, SUBJECT16

SAMPLES = 100
HEADING_WEIGHT = motion_curves.DEFAULT_HEADING_WEIGHT
#: the point whose farthest reach forward starts every cycle
EVENT_POINT = "ltibia"
LINKAGES = ("average", "complete", "single", "ward")


def cycle_srv(path: str) -> np.ndarray:
    """Unit SRV (SAMPLES, n) on C^c of one canonical gait cycle of the take at ``path``."""
    m = io.load(path)
    try:
        w = window.find_window(m, cycles=1)
        i, j = w.start, w.end
    except MocapError:                      # no gait period (a jump): the whole take
        i, j = 0, m.n_frames - 1
    p = world_positions(m)
    d = p[:, point_names(m.skeleton).index(EVENT_POINT)] - p[:, 0]
    h = motion_curves.heading(m)
    forward = np.cos(h) * d[:, 2] + np.sin(h) * d[:, 0]       # y up: heading 0 faces +z
    start = i + int(np.argmax(forward[i:j]))
    feats = np.column_stack([joint_rotation_vectors(m), HEADING_WEIGHT * h])[i:j]
    c = curves.resample(np.roll(feats, i - start, axis=0), SAMPLES, closed=True)
    q, _ = curves.unit_and_length(curves.srv(c, closed=True))
    return closed_curves.project(q)


def main() -> None:
    argparse.ArgumentParser(description=__doc__,
                            formatter_class=argparse.RawDescriptionHelpFormatter).parse_args()
    files = sorted(glob.glob(os.path.join(SUBJECT16, "*.amc")))
    names = [os.path.basename(f)[:-4] for f in files]
    qs = [cycle_srv(f) for f in files]
    n = len(qs)
    dmat = np.zeros((n, n))
    for a in range(n):
        for b in range(a + 1, n):
            dmat[a, b] = dmat[b, a] = float(sphere.distance(qs[a], qs[b]))
    for lab in ("subject16", "subject16_fine"):
        with open(os.path.join(LABELS, f"{lab}.tsv")) as fh:
            truth = read_labels(fh.read())
        y = [truth[x] for x in names]
        k = len(set(y))
        aris = [ev.adjusted_rand_index(y, cl.cut(cl.linkage(dmat, m), k=k)) for m in LINKAGES]
        print(f"{lab}: ARI " + " / ".join(f"{a:.3f}" for a in aris)
              + f" ({' / '.join(LINKAGES)}), 1-NN {ev.nn1_accuracy(dmat, y):.3f}")


if __name__ == "__main__":
    main()
