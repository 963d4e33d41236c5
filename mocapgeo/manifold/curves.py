"""Curves, resampling (with its low-pass), and the exactly invertible SRV map
(docs/geometry.md §1-§2).

A *curve* is an (N, n) float64 array of points in R^n (n = number of channels used).

- open curve: N = M + 1 points at t_k = k / M on [0, 1] (M segments);
- closed curve: N = M points at t_k = k / M on the circle [0, 1); segment M - 1 runs from the
  last point back to the first.  A clip of F frames read as a loop gives M = F segments: the
  frames are c_0..c_{F-1} and the closing segment c_{F-1} -> c_0 is one more segment, as for a
  loop window whose frame F would repeat frame 0.

The SRV q (M, n) has q_k = v_k / sqrt|v_k|, v_k = (c_{k+1} - c_k) / h, h = 1 / M (q_k = 0 where
v_k = 0); |q|^2 = h sum |q_k|^2 is the curve's length (in radians of joint space).  Its inverse
c_{k+1} = c_k + h q_k |q_k| needs the start point c_0.  :class:`SRVCurve` bundles the unit SRV
with the length and start point that undo the normalization.  A Motion becomes a curve in
:mod:`mocapgeo.library.motion_curves`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.ndimage import gaussian_filter1d

#: resampling kinds understood by :func:`resample`
KINDS = ("linear", "cubic")
#: response of the anti-alias low-pass (:func:`antialias_sigma`) at the target grid's
#: Nyquist frequency: what is left of a wiggle that the grid cannot represent
ANTIALIAS_GAIN = 0.1
#: the Gaussian kernel of :func:`lowpass` is cut at this many standard deviations
KERNEL_SIGMAS = 4.0


@dataclass(frozen=True, eq=False)
class SRVCurve:
    """A unit SRV with what undoes the normalization.

    q: (M, n) unit SRV; length: the curve's length (|R[c]|^2, > 0); start: (n,) point c_0;
    closed: whether q describes a closed curve (M points) or an open one (M + 1 points).
    """

    q: np.ndarray
    length: float
    start: np.ndarray
    closed: bool

    def __post_init__(self):
        q = np.array(self.q, dtype=np.float64, copy=True)
        s = np.array(self.start, dtype=np.float64, copy=True)
        if q.ndim != 2 or s.shape != (q.shape[1],):
            raise ValueError(f"q must be (M, n) and start (n,), got {q.shape} and {s.shape}")
        q.setflags(write=False)
        s.setflags(write=False)
        object.__setattr__(self, "q", q)
        object.__setattr__(self, "start", s)
        object.__setattr__(self, "length", float(self.length))
        object.__setattr__(self, "closed", bool(self.closed))

    def curve(self) -> np.ndarray:
        """The curve: (M + 1, n) open or (M, n) closed."""
        return srv_inverse(self.q * np.sqrt(self.length), self.start, self.closed)

    def with_q(self, q: np.ndarray) -> SRVCurve:
        """Same length, start point and closedness, another unit SRV (e.g. a projected one)."""
        return SRVCurve(q, self.length, self.start, self.closed)


# -- SRV map ---------------------------------------------------------------------------------

def _velocities(curve: np.ndarray, closed: bool) -> np.ndarray:
    c = np.asarray(curve, dtype=np.float64)
    if c.ndim != 2:
        raise ValueError(f"curve must be (N, n), got shape {c.shape}")
    if closed:
        if len(c) < 2:
            raise ValueError("a closed curve needs at least 2 points")
        d = np.roll(c, -1, axis=0) - c
        return d * len(c)
    if len(c) < 2:
        raise ValueError("an open curve needs at least 2 points")
    return np.diff(c, axis=0) * (len(c) - 1)


def srv(curve: np.ndarray, closed: bool = False) -> np.ndarray:
    """SRV q (M, n) of a curve ((M+1, n) open, (M, n) closed); not normalized."""
    v = _velocities(curve, closed)
    speed = np.linalg.norm(v, axis=1)
    root = np.sqrt(speed)
    return np.divide(v, root[:, None], out=np.zeros_like(v), where=root[:, None] > 0)


def srv_inverse(q: np.ndarray, start: np.ndarray, closed: bool = False) -> np.ndarray:
    """Exact inverse of :func:`srv`: c_{k+1} = c_k + h q_k |q_k| from c_0 = ``start``.

    q: (M, n); start: (n,).  Returns (M + 1, n) for open curves, (M, n) for closed ones (the
    last segment is the closing one; it ends at c_0 only when G(q) = 0).
    """
    q = np.asarray(q, dtype=np.float64)
    start = np.asarray(start, dtype=np.float64)
    if q.ndim != 2 or start.shape != (q.shape[1],):
        raise ValueError(f"q must be (M, n) and start (n,), got {q.shape} and {start.shape}")
    m = q.shape[0]
    steps = q * np.linalg.norm(q, axis=1)[:, None] / m
    c = np.empty((m + 1, q.shape[1]))
    c[0] = start
    np.cumsum(steps, axis=0, out=c[1:])
    c[1:] += start
    return c[:m] if closed else c


def unit_and_length(q: np.ndarray) -> tuple[np.ndarray, float]:
    """(q / |q|, length): the unit SRV and the curve length |q|^2 that undoes it."""
    q = np.asarray(q, dtype=np.float64)
    length = float(np.sum(q * q) / q.shape[0])
    if not length > 0:
        raise ValueError("the curve does not move (zero length): it has no unit SRV")
    return q / np.sqrt(length), length


def to_srv(curve: np.ndarray, closed: bool = False) -> SRVCurve:
    """:class:`SRVCurve` of a curve ((M+1, n) open, (M, n) closed)."""
    qu, length = unit_and_length(srv(curve, closed))
    return SRVCurve(qu, length, np.asarray(curve, dtype=np.float64)[0], closed)


# -- resampling ------------------------------------------------------------------------------

def sample_times(n_points: int, closed: bool) -> np.ndarray:
    """Parameters of the points of a curve: k/(N-1) on [0, 1] open, k/N on the circle closed."""
    if closed:
        return np.arange(n_points) / n_points
    return np.linspace(0.0, 1.0, n_points)


def evaluate(curve: np.ndarray, t: np.ndarray, closed: bool = False,
             kind: str = "linear") -> np.ndarray:
    """The curve through ``curve``'s points evaluated at parameters ``t`` (T,) -> (T, n).

    Points sit at :func:`sample_times`; closed curves are periodic (t taken modulo 1),
    open ones are clamped to [0, 1].  kind: 'linear' or 'cubic' (scipy CubicSpline,
    periodic for closed curves, not-a-knot for open ones; linear below 4 points).
    """
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, not {kind!r}")
    c = np.asarray(curve, dtype=np.float64)
    t = np.asarray(t, dtype=np.float64)
    knots = sample_times(len(c), closed)
    if closed:
        knots = np.append(knots, 1.0)
        c = np.vstack([c, c[:1]])
        t = np.mod(t, 1.0)
    else:
        t = np.clip(t, 0.0, 1.0)
    if kind == "cubic" and len(c) >= 4:
        spline = CubicSpline(knots, c, axis=0, bc_type="periodic" if closed else "not-a-knot")
        return spline(t)
    idx = np.clip(np.searchsorted(knots, t, side="right") - 1, 0, len(knots) - 2)
    w = (t - knots[idx]) / (knots[idx + 1] - knots[idx])
    return c[idx] * (1.0 - w)[:, None] + c[idx + 1] * w[:, None]


def resample(curve: np.ndarray, m: int, closed: bool = False,
             kind: str = "linear") -> np.ndarray:
    """The curve resampled to ``m`` segments: (m + 1, n) open on [0, 1], (m, n) closed."""
    if m < 1 or (closed and m < 2):
        raise ValueError(f"cannot resample to {m} segments")
    n_points = m if closed else m + 1
    return evaluate(curve, sample_times(n_points, closed), closed, kind)


def lowpass(curve: np.ndarray, sigma: float, closed: bool = False) -> np.ndarray:
    """A zero-phase Gaussian low-pass of a curve (N, n), standard deviation ``sigma`` samples.

    Open curves are extended past each end by point reflection (c_0 - (c_k - c_0), ...), so
    a straight piece stays straight, the end points stay where they are and the ends keep
    their slope (a plain mirror would flatten the velocity, which the SRV sees, at both
    ends); closed curves are periodic.  sigma <= 0 returns a copy.
    """
    c = np.array(curve, dtype=np.float64)
    if c.ndim != 2:
        raise ValueError(f"curve must be (N, n), got shape {c.shape}")
    if not sigma > 0 or len(c) < 2:
        return c

    if closed:
        return gaussian_filter1d(c, sigma, axis=0, mode="wrap", truncate=KERNEL_SIGMAS)
    pad = min(len(c) - 1, int(np.ceil(KERNEL_SIGMAS * sigma)))
    ext = np.concatenate([2.0 * c[:1] - c[pad:0:-1], c, 2.0 * c[-1:] - c[-2:-pad - 2:-1]])
    out = gaussian_filter1d(ext, sigma, axis=0, mode="nearest", truncate=KERNEL_SIGMAS)
    return out[pad:pad + len(c)]


def antialias_sigma(n_points: int, m: int, closed: bool = False) -> float:
    """Standard deviation (samples of the input) of the Gaussian that anti-aliases resampling
    a curve of ``n_points`` points to ``m`` segments: its response at the target's Nyquist
    frequency (m / 2 cycles per unit time) is ``ANTIALIAS_GAIN``.  0 when the target grid is
    not coarser than the input's.

    The Gaussian of standard deviation s (unit time) passes exp(-2 pi^2 s^2 f^2) of frequency
    f, so s = sqrt(-2 ln g) / (pi m), in samples times the input's segments.
    """
    segments = n_points if closed else n_points - 1
    if m >= segments:
        return 0.0
    return float(np.sqrt(-2.0 * np.log(ANTIALIAS_GAIN)) / (np.pi * m) * segments)
