"""Synthetic smooth curves and real subject-16 curves for the manifold-core tests (helper core)."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from mocapgeo.manifold import closed as closed_curves
from mocapgeo.manifold import curves

#: Fourier harmonics of the synthetic curves
HARMONICS = 4


def smooth_curve(seed: int, m: int, n: int, closed: bool, drift: float = 0.0) -> np.ndarray:
    """A random smooth curve: (m, n) periodic (closed) or (m + 1, n) on [0, 1] (open).

    drift adds a linear trend (a closed curve with drift is far from closed as an SRV).
    """
    rng = np.random.default_rng(seed)
    t = curves.sample_times(m if closed else m + 1, closed)
    c = np.zeros((len(t), n))
    for f in range(1, HARMONICS + 1):
        phase = rng.uniform(0, 2 * np.pi, n)
        c += np.sin(2 * np.pi * f * t[:, None] + phase) * rng.normal(size=n) / f
    return c + drift * t[:, None] * rng.normal(size=n)


def unit_srv(seed: int, m: int, n: int, closed: bool) -> np.ndarray:
    """Unit SRV (m, n) of :func:`smooth_curve`, projected onto C^c when closed."""
    q = curves.to_srv(smooth_curve(seed, m, n, closed), closed).q
    return closed_curves.project(q) if closed else q


#: (seed, M, n) of a random smooth curve, n from 2 to 120
curve_params = st.tuples(st.integers(0, 2 ** 31), st.integers(8, 200), st.integers(2, 120))


def subject16_curve(path, m: int, closed: bool, translation_scale=None) -> np.ndarray:
    """Unit SRV (m, n) of a whole AMC take read as an open curve (m + 1 samples); projected
    onto C^c when ``closed`` (as loopify does with a window that is not periodic)."""
    from mocapgeo import io
    from mocapgeo.library import motion_curves

    c = motion_curves.channel_curve(io.load(path), translation_scale)
    q = curves.to_srv(curves.resample(c, m)).q
    return closed_curves.project(q) if closed else q
