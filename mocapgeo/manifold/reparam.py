"""Reparametrization of SRVs, elastic alignment and motion-space distances (docs/geometry.md §6).

The group action (q, phi) -> (q o phi) sqrt(phi') is applied on the curve level: the curve of
q is evaluated at phi(t_k) and the SRV is taken again.  The curve between its vertices is
not the polyline that the piecewise-constant q defines (docs/geometry.md §2) but the C2 cubic
spline through the same vertices (not-a-knot when open; when closed, periodic after removing
the curve's increment per period; ``_spline``).  Reason: two polylines inscribed in one
smooth curve at different points have chord SRVs that differ by O(h) however well they are
aligned, so the polyline action leaves d(c, c o gamma) at 0.3-0.7 / M even for the true warp;
the spline's points are O(h^4) off the curve, its chords' SRVs O(h^3), and the recovered
distance falls like M^-3.5 (docs/results/reparam.md).  The spline passes through the
vertices, so a segment from one integer knot to the next is that cell's chord: the identity warp and
integer start-point shifts return q bit for bit.  Warps are samples phi (K+1,) of an
increasing map [0, 1] -> [0, 1] at t_k = k/K; a closed curve's circle map is
t -> shift + phi(t) (mod 1), shift in periods.

Alignment of g to b: a dynamic programme over warps (``_dp``, numba) on the inner-product
matrix S = b g^T, then a refinement of the warp's knots on the exact aligned inner product
(Gauss-Newton on the curves blurred by a few cells, then on the curves themselves, alternated
with knot-by-knot cell searches).  The spline also makes that objective smooth
in the knots (no kinks at cell boundaries).  Closed curves: all M integer start points are
scored at once by FFT cross-correlation, the best few peaks are aligned by DP, those near the
best DP cosine are refined on the blurred curves, and the best of them on the curves, with the
start point free (which settles fractional shifts).  How many, how near and how long:
:class:`AlignOptions`.

Distances are made exactly symmetric by aligning both ways and keeping the smaller value:
closed curves both ways in full (the two directions share the matrix S, transposed); open
curves in a canonical order (the bytes of their unit SRVs), the second one aligned in full and
the first one then refined from the inverse of that warp (``_open_pair``).
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np
import scipy.fft
from scipy.interpolate import CubicSpline
from scipy.linalg import solve_banded
from scipy.ndimage import gaussian_filter1d

from mocapgeo.manifold import closed as closed_curves
from mocapgeo.manifold import curves, sphere
from mocapgeo.manifold.geodesic import path_straighten


@dataclass(frozen=True, kw_only=True)
class AlignOptions:
    """How hard the elastic alignment searches (docs/results/reparam.md for the choices).

    Parameters
    ----------
    max_step : int
        Largest step of a DP move, in cells: moves are (di, dj) with 1 <= di, dj <= max_step,
        coprime, so the two curves' cell counts may differ by this factor at most.
    start_candidates : int
        Closed curves: how many start-point peaks of the FFT correlation get the warp DP.
    start_margin : float
        ... of those, the ones whose DP cosine is within this of the best get the blurred
        refinement (a difference of cosines, dimensionless) ...
    refined_starts : int
        ... and at most this many of the best of those the refinement on the curves themselves
    refine_margin : float
        ... if their cosine after the blurred stage is within this of the best one's.
    refine_iterations : int
        Gauss-Newton iterations per run of the knot refinement after the DP (0: no refinement).
    refine_tol : float
        The refinement stops when an iteration gains less than this fraction of 1 - cos ...
    blur_tol : float
        ... on the blurred curves, this fraction ...
    refine_min_scale : float
        ... or when even this fraction of the Gauss-Newton step does not raise the cosine.
    refine_max_scale : float
        An accepted step grows up to this multiple of the Gauss-Newton step.
    refine_max_move : float
        Largest knot move of one refinement step, in cells of the aligned curve.
    refine_sweeps : int
        Passes of the knot-by-knot cell search alternated with the Gauss-Newton refinement.
    sweep_reach : int
        A sweep tries the cells up to this many away from each knot's own.
    open_blur_tol : float
        Open pairs: the first direction's blurred-stage tolerance (for ``blur_tol``) ...
    open_sweeps : int
        ... and sweeps (for ``refine_sweeps``), looser than a closed curve's; ...
    inverse_sweeps : int
        ... the second direction, refined from the inverse of the first one's warp, makes up
        for it with this many sweeps.
    refine_smoothing : float
        Width (Gaussian sigma, in cells) of the blur of both curves for the first stage of the
        refinement: on rough motion curves it escapes cell-scale local optima.  Applied by
        :func:`prepare`: a :class:`Prepared` curve carries the blur it was made with.
    """

    max_step: int = 6
    start_candidates: int = 5
    start_margin: float = 0.03
    refined_starts: int = 3
    refine_margin: float = 0.05
    refine_iterations: int = 30
    refine_tol: float = 1e-4
    blur_tol: float = 1e-4
    refine_min_scale: float = 1.0 / 32.0
    refine_max_scale: float = 4.0
    refine_max_move: float = 0.5
    refine_sweeps: int = 3
    sweep_reach: int = 2
    open_blur_tol: float = 1e-3
    open_sweeps: int = 2
    inverse_sweeps: int = 1
    refine_smoothing: float = 1.0

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            low = 1 if f.name in ("max_step", "start_candidates") else 0
            if f.type == "int":
                ok = isinstance(v, (int, np.integer)) and not isinstance(v, bool) and v >= low
            else:
                ok = isinstance(v, (int, float, np.floating)) and bool(np.isfinite(v)) and v >= 0
                ok = ok and (v > 0 or f.name not in ("refine_min_scale", "refine_max_move"))
            if not ok:
                kind = f"a whole number >= {low}" if f.type == "int" else "a finite number >= 0"
                raise ValueError(f"AlignOptions.{f.name} must be {kind}, not {v!r}")


#: (numerical guards, not settings: below them a result is wrong, not worse)
#: curves with fewer cells get their spline from scipy (the not-a-knot rows coincide at M = 2)
SPLINE_SOLVE_MIN = 4
#: knots closer than this (in cells) to a cell boundary are snapped onto it
SNAP = 1e-9
#: lower bound of the slope of a refined warp, relative to the cell (keeps the map invertible)
MIN_SEGMENT = 1e-6


# -- warps -----------------------------------------------------------------------------------

def identity(m: int) -> np.ndarray:
    """Identity warp samples (m+1,): k/m."""
    return np.arange(m + 1) / m


def compose(phi: np.ndarray, psi: np.ndarray) -> np.ndarray:
    """Samples of phi o psi at psi's grid: (len(psi),), phi sampled uniformly on [0, 1]."""
    phi = np.asarray(phi, dtype=np.float64)
    return np.interp(psi, identity(len(phi) - 1), phi)


def invert(phi: np.ndarray) -> np.ndarray:
    """Samples of phi^-1 (K+1,) on the same uniform grid (phi increasing, piecewise linear)."""
    grid = identity(len(phi) - 1)
    return np.interp(grid, phi, grid)


def check_warp(phi: np.ndarray) -> np.ndarray:
    """phi as float64 (K+1,), K >= 1, nondecreasing from 0 to 1; ValueError otherwise."""
    phi = np.asarray(phi, dtype=np.float64)
    if phi.ndim != 1 or len(phi) < 2:
        raise ValueError(f"a warp is (K+1,) samples with K >= 1, got shape {phi.shape}")
    if phi[0] != 0.0 or phi[-1] != 1.0 or np.any(np.diff(phi) < 0):
        raise ValueError("a warp must increase from phi(0) = 0 to phi(1) = 1")
    return phi


def _snap(u: np.ndarray) -> np.ndarray:
    r = np.round(u)
    return np.where(np.abs(u - r) < SNAP, r, u)


def _nodes(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Cell velocities w = q |q| (M, n) and their cumulative sums (M+1, n), C-contiguous:
    the polyline of q has the vertices cum / M."""
    nq = np.sqrt(np.einsum("ij,ij->i", q, q))
    w = np.ascontiguousarray(q * nq[:, None])
    cum = np.zeros((q.shape[0] + 1, q.shape[1]))
    np.cumsum(w, axis=0, out=cum[1:])
    return w, cum


def _spline(q: np.ndarray, periodic: bool, d: np.ndarray | None = None
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(w, cum, d): the cubic spline through the vertices of the polyline of q (M, n).

    w, cum: as :func:`_nodes`; d (M+1, n): the spline's derivatives at the vertices, in the
    units of cum per cell (:func:`_tangents`; computed unless given).  The kernels evaluate
    the spline cell by cell (``_dp.positions``).
    """
    w, cum = _nodes(q)
    return w, cum, _tangents(q, periodic, cum) if d is None else d


def _tangents(q: np.ndarray, periodic: bool, cum: np.ndarray | None = None) -> np.ndarray:
    """The derivatives d (M+1, n) at the vertices of the cubic spline through q's polyline,
    in the units of cum (:func:`_nodes`) per cell.

    With w_k = cum_k+1 - cum_k, a C2 spline on unit cells has d_k-1 + 4 d_k + d_k+1 =
    3 (w_k-1 + w_k) at its inner vertices.  Open: not-a-knot ends (a continuous third
    derivative at vertices 1 and M-1), rows d_0 + 2 d_1 = (5 w_0 + w_1) / 2 and its mirror
    image; solved as a banded system.  Periodic: the curve continues by its own increment
    cum[M] each period, the equation holds cyclically (a circulant system, solved by FFT), and
    d[M] = d[0].  Curves of fewer than SPLINE_SOLVE_MIN cells: scipy's CubicSpline.
    """
    if cum is None:
        _, cum = _nodes(q)
    m = q.shape[0]
    w = np.diff(cum, axis=0)
    if m < SPLINE_SOLVE_MIN:
        return _tangents_scipy(cum, periodic)
    d = np.empty((m + 1, q.shape[1]))
    if periodic:
        rhs = 3.0 * (np.roll(w, 1, axis=0) + w)
        eig = 4.0 + 2.0 * np.cos(2.0 * np.pi * np.arange(m // 2 + 1) / m)
        d[:m] = scipy.fft.irfft(scipy.fft.rfft(rhs, axis=0) / eig[:, None], n=m, axis=0)
        d[m] = d[0]
        return d
    bands = np.zeros((3, m + 1))
    bands[0, 1:], bands[1], bands[2, :-1] = 1.0, 4.0, 1.0
    bands[0, 1] = bands[2, -2] = 2.0                       # not-a-knot end rows
    bands[1, 0] = bands[1, -1] = 1.0
    rhs = np.empty_like(d)
    rhs[1:m] = 3.0 * (w[:-1] + w[1:])
    rhs[0] = 0.5 * (5.0 * w[0] + w[1])
    rhs[m] = 0.5 * (w[m - 2] + 5.0 * w[m - 1])
    return np.ascontiguousarray(solve_banded((1, 1), bands, rhs, overwrite_b=True,
                                             check_finite=False))


def _tangents_scipy(cum: np.ndarray, periodic: bool) -> np.ndarray:
    """:func:`_tangents` by scipy's CubicSpline (for very short curves)."""
    m = cum.shape[0] - 1
    x = np.arange(m + 1, dtype=np.float64)
    if periodic:
        trend = cum[m] / m
        detrended = cum - x[:, None] * trend
        detrended[m] = detrended[0]
        d = CubicSpline(x, detrended, bc_type="periodic", axis=0)(x, 1) + trend
        d[m] = d[0]
    else:
        d = CubicSpline(x, cum, bc_type="not-a-knot", axis=0)(x, 1)
    return np.ascontiguousarray(d)


def _act_knots(q: np.ndarray, u: np.ndarray, periodic: bool, spline=None) -> np.ndarray:
    """SRV (K, n) of the spline of q (M, n) (:func:`_spline`) evaluated at knots u (K+1,) in
    cells of q.

    u is nondecreasing; open curves need 0 <= u <= M, periodic ones take any real u (mod M).
    A segment from one integer knot to the next (a whole cell) is the cell's chord: it gets
    sqrt(M'/M) q_cell exactly, so identity and integer shifts return q bit for bit.
    """
    from mocapgeo.manifold import _dp

    u = _snap(np.asarray(u, dtype=np.float64))
    w, cum, d = _spline(q, periodic) if spline is None else spline
    return _dp.act(np.ascontiguousarray(q), w, cum, d, u, periodic)


def warp(q: np.ndarray, phi: np.ndarray, closed: bool = False, shift: float = 0.0
         ) -> np.ndarray:
    """(q o gamma) sqrt(gamma'): SRV (K, n) of q (M, n) reparametrized by gamma.

    gamma = phi (K+1,) for open curves; for closed ones gamma(t) = shift + phi(t) (mod 1),
    shift in periods (any real number).  Not renormalized: the norm is kept up to the
    discretization error (the curve is q's :func:`_spline`, see the module docstring).
    """
    q = np.asarray(q, dtype=np.float64)
    phi = check_warp(phi)
    if not closed and shift != 0.0:
        raise ValueError("a start-point shift needs a closed curve")
    m = q.shape[0]
    return _act_knots(q, (phi + shift) * m, periodic=closed)


def shift(q: np.ndarray, s: float) -> np.ndarray:
    """Closed SRV (M, n) started s periods later: q(t + s); integer s*M is an exact roll."""
    q = np.asarray(q, dtype=np.float64)
    return warp(q, identity(q.shape[0]), closed=True, shift=s)


# -- dynamic programming ---------------------------------------------------------------------

def dp_warp(b: np.ndarray, g: np.ndarray, *, options: AlignOptions = AlignOptions()
            ) -> np.ndarray:
    """Warp phi (Mb+1,) maximizing the exact <b, (g o phi) sqrt(phi')> over DP paths.

    b: (Mb, n), g: (Mg, n) SRVs (any norm); moves have slopes dj/di with 1 <= di, dj <= D =
    ``options.max_step`` coprime, so Mg/Mb must lie in [1/D, D].  phi is piecewise linear
    through the path's nodes, sampled at i/Mb.
    """
    from mocapgeo.manifold import _dp

    b = np.asarray(b, dtype=np.float64)
    g = np.asarray(g, dtype=np.float64)
    return _dp_on_inner(_dp.inner_matrix(np.ascontiguousarray(b), np.ascontiguousarray(g.T)),
                        options.max_step)


def _dp_on_inner(s: np.ndarray, max_step: int) -> np.ndarray:
    """:func:`dp_warp` from the inner-product matrix S = b g^T (Mb, Mg)."""
    return _path_warp(*_dp_path(s, max_step), *s.shape)


def _dp_path(s: np.ndarray, max_step: int) -> tuple[np.ndarray, np.ndarray]:
    """The DP's optimal path on S = b g^T (Mb, Mg): its nodes (cells of b, cells of g).

    The transposed path is optimal on S^T (the other way), because the exact integral is
    invariant under phi -> phi^-1 and the move set and weights are symmetric.
    """
    from mocapgeo.manifold import _dp

    mb, mg = s.shape
    if not (mb <= max_step * mg and mg <= max_step * mb):
        raise ValueError(f"cannot warp {mg} cells onto {mb} with steps up to {max_step}")
    di, dj, start, ca, cc, length = _dp.move_table(max_step)
    per_move = np.sqrt(dj * mb / (di * mg)) / mb          # h sqrt(slope) per move
    weights = length * np.repeat(per_move, np.diff(start))
    _, ki, kj = _dp.dp_warp_kernel(np.ascontiguousarray(s), di, dj, start, ca, cc, weights)
    return ki, kj


def _path_warp(ki: np.ndarray, kj: np.ndarray, mb: int, mg: int) -> np.ndarray:
    """Warp phi (Mb+1,) through a DP path's nodes (ki cells of b, kj cells of g)."""
    phi = np.interp(np.arange(mb + 1), ki, kj) / mg
    phi[0], phi[-1] = 0.0, 1.0
    return phi


# -- refinement of the knots -----------------------------------------------------------------

def refine_knots(b: np.ndarray, g: np.ndarray, u: np.ndarray, periodic: bool, *,
                 options: AlignOptions = AlignOptions()) -> tuple[np.ndarray, float]:
    """Knots u (K+1,) (cells of g (M, n)) improved to raise cos(d(b, warped g)) for unit b (K, n).

    Gauss-Newton ascent with step halving, alternated with ``options.refine_sweeps``
    knot-by-knot cell searches, stopping when a step gains less than ``options.refine_tol``
    of 1 - cos (``_dp.refine``): never worse than the start.  Returns (knots, cos).  Periodic
    knots may sit anywhere on the line (start point free).
    """
    return _refine(b, _spline(np.asarray(g, dtype=np.float64), periodic), u, periodic, options,
                   options.refine_sweeps)


def _refine(b: np.ndarray, spline: tuple, u: np.ndarray, periodic: bool, options: AlignOptions,
            sweeps: int, tol: float | None = None) -> tuple[np.ndarray, float]:
    """:func:`refine_knots` on g's :func:`_spline` data, with `sweeps` sweeps and tol (default
    ``options.refine_tol``)."""
    from mocapgeo.manifold import _dp

    w, cum, d = spline
    return _dp.refine(np.ascontiguousarray(b), w, cum, d, np.asarray(u, dtype=np.float64),
                      periodic, options.refine_iterations,
                      options.refine_tol if tol is None else tol, options.refine_max_move,
                      MIN_SEGMENT, options.refine_min_scale, options.refine_max_scale, sweeps,
                      options.sweep_reach)


def warp_cos(b: np.ndarray, g: np.ndarray, u: np.ndarray, periodic: bool) -> float:
    """cos of the angle between unit b (K, n) and g (M, n) resampled at knots u (K+1,)."""
    return _cos(b, _spline(np.asarray(g, dtype=np.float64), periodic), u, periodic)


def _cos(b: np.ndarray, spline: tuple, u: np.ndarray, periodic: bool) -> float:
    """:func:`warp_cos` on g's :func:`_spline` data."""
    from mocapgeo.manifold import _dp

    w, cum, d = spline
    return _dp.warp_objective(np.ascontiguousarray(b), w, cum, d,
                              np.asarray(u, dtype=np.float64), periodic, False,
                              np.empty(len(u)), -np.inf)


# -- alignment and distances -----------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class Prepared:
    """Per-curve data reused by every pair: unit SRV q (M, n) (projected onto C^c when closed),
    for closed curves its real FFT along time (M//2+1, n), the unit SRV of the curve
    blurred by ``AlignOptions.refine_smoothing`` cells (M, n), and the spline :func:`_tangents` (M+1, n) of
    both (computed when not given).  Plain arrays: picklable, no global state."""

    q: np.ndarray
    closed: bool
    spectrum: np.ndarray | None
    smooth: np.ndarray
    tangents: np.ndarray | None = None
    smooth_tangents: np.ndarray | None = None

    def __post_init__(self):
        for name, curve in (("tangents", self.q), ("smooth_tangents", self.smooth)):
            if getattr(self, name) is None:
                d = _tangents(curve, self.closed)
                d.setflags(write=False)
                object.__setattr__(self, name, d)

    def __getstate__(self) -> dict:
        """Sent to worker processes without the spline cache (rebuilt there on first use)."""
        return {k: v for k, v in self.__dict__.items() if k != "_splines"}

    def splines(self) -> tuple[tuple, tuple]:
        """The :func:`_spline` data of q and of smooth (built once from the stored tangents)."""
        cached = self.__dict__.get("_splines")
        if cached is None:
            cached = (_spline(self.q, self.closed, self.tangents),
                      _spline(self.smooth, self.closed, self.smooth_tangents))
            for array in (*cached[0], *cached[1]):
                array.setflags(write=False)
            object.__setattr__(self, "_splines", cached)
        return cached


@dataclass(frozen=True, eq=False)
class Alignment:
    """g aligned to b: gamma(t) = shift + phi(t) (mod 1 when closed, shift = 0 when open).

    phi: (M+1,) warp samples; shift: start point in periods, in [0, 1); q: the aligned unit
    SRV (M, n) (on C^c when closed); cos: <b, q>; distance: arccos of it (radians).
    """

    phi: np.ndarray
    shift: float
    q: np.ndarray
    cos: float
    distance: float


def prepare(q: np.ndarray, closed: bool = False, *, options: AlignOptions = AlignOptions()
            ) -> Prepared:
    """Per-curve data of q (M, n) for :func:`pair_distance`, computed once per curve (the blur
    of ``options.refine_smoothing`` cells)."""
    q = np.asarray(q, dtype=np.float64)
    if q.ndim != 2 or q.shape[0] < 2:
        raise ValueError(f"an SRV is (M, n) with M >= 2, got shape {q.shape}")
    q = closed_curves.project(q) if closed else sphere.normalize(q)
    q = np.ascontiguousarray(q)
    q.setflags(write=False)
    spectrum = scipy.fft.rfft(q, axis=0) if closed else None
    return Prepared(q, closed, spectrum, _blurred(q, options.refine_smoothing, closed))


def _blurred(q: np.ndarray, sigma: float, closed: bool) -> np.ndarray:
    """Unit SRV (M, n) of the polyline of q (M, n) blurred by a Gaussian of sigma cells."""
    _, cum = _nodes(q)
    points = cum[:-1] if closed else cum
    blurred = gaussian_filter1d(points / q.shape[0], sigma, axis=0,
                                mode="wrap" if closed else "nearest")
    out = curves.srv(blurred, closed=closed)
    return sphere.normalize(out) if np.any(out) else out


def _start_candidates(pb: Prepared, pg: Prepared, count: int) -> np.ndarray:
    """The `count` best integer shifts m (peaks of sum_k b_k . g_{k+m}), best first."""
    m = pb.q.shape[0]
    corr = scipy.fft.irfft(np.sum(np.conj(pb.spectrum) * pg.spectrum, axis=1), n=m)
    peaks = np.nonzero((corr >= np.roll(corr, 1)) & (corr >= np.roll(corr, -1)))[0]
    if len(peaks) == 0:                                   # flat correlation
        peaks = np.arange(m)
    order = np.argsort(-corr[peaks], kind="stable")
    return peaks[order[:count]]


def _finish(b: np.ndarray, pg: Prepared, cos: float, u: np.ndarray) -> Alignment:
    """Alignment onto b (M, n) for knots u (M+1,) in cells of g (the last one u_0 + M when
    closed) whose warped curve, made unit, has the cosine cos with b.  Closed: the warped
    curve is projected onto C^c and its cosine taken again; no alignment is kept if that is
    better (never worse than none)."""
    g, closed = pg.q, pg.closed
    m = g.shape[0]
    q = _act_knots(g, u, closed, pg.splines()[0])
    if closed:
        q = closed_curves.project(q)
        cos = float(sphere.angle_cos(b, q))
        unaligned = float(sphere.angle_cos(b, g))
        if cos < unaligned:
            q, cos, u = g, unaligned, np.arange(m + 1, dtype=np.float64)
        s = u[0] / m
        shift_ = s - np.floor(s)
        phi = (u - u[0]) / m
    else:
        q = sphere.normalize(q)
        cos = float(np.clip(cos, -1.0, 1.0))              # the kernel's sum may round past 1
        shift_ = 0.0
        phi = u / m
    phi = np.clip(phi, 0.0, 1.0)
    phi[0], phi[-1] = 0.0, 1.0
    return Alignment(phi, float(shift_) % 1.0, q, cos, float(np.arccos(cos)))


def _check_pair(pb: Prepared, pg: Prepared) -> None:
    if pb.q.shape != pg.q.shape:
        raise ValueError(f"curves must share (M, n), got {pb.q.shape} and {pg.q.shape}")
    if pb.closed != pg.closed:
        raise ValueError("cannot align an open curve with a closed one")


def _inner(pb: Prepared, pg: Prepared) -> np.ndarray:
    """S = b g^T (M, M) of the pair's unit SRVs (the DP's input; S^T is the other way's)."""
    from mocapgeo.manifold import _dp

    return _dp.inner_matrix(np.ascontiguousarray(pb.q), np.ascontiguousarray(pg.q.T))


def _dp_knots(pb: Prepared, pg: Prepared, s: np.ndarray, options: AlignOptions
              ) -> list[np.ndarray]:
    """Knots (M+1,) in cells of g of the DP warp from each start shift (closed: the best
    correlation peaks; open: 0); s = b g^T (M, M).  g started at shift k has the inner matrix
    of s's columns rolled by k (bit for bit what :func:`dp_warp` would compute)."""
    m = pg.q.shape[0]
    return [int(k) + _dp_on_inner(np.roll(s, -int(k), axis=1), options.max_step) * m
            for k in _starts(pb, pg, options.start_candidates)]


def _promising(staged: list, margin: float) -> list:
    """The entries (cos, ...) of staged whose cos is within margin of the best, in order."""
    top = max(t[0] for t in staged)
    return [t for t in staged if t[0] >= top - margin]


def _blur_stage(pb: Prepared, splines: tuple[tuple, tuple], u: np.ndarray,
                options: AlignOptions, tol: float) -> np.ndarray:
    """Knots u refined on the blurred curves (Gauss-Newton only, to tol); splines: g's
    (:meth:`Prepared.splines`)."""
    return _refine(pb.smooth, splines[1], u, pb.closed, options, 0, tol)[0]


def _search(pb: Prepared, pg: Prepared, starts: list[np.ndarray], options: AlignOptions,
            blur_tol: float | None = None, sweeps: int | None = None
            ) -> tuple[float, np.ndarray]:
    """(cos, knots (M+1,) in cells of g) of the best alignment of g onto b found from the
    DP knots `starts`, or of none (the identity) if that is better.  cos is the cosine of
    b and g's spline resampled at the knots and made unit (not projected).  blur_tol and
    sweeps: for ``options.blur_tol`` and ``options.refine_sweeps``."""
    b, closed = pb.q, pb.closed
    splines = pg.splines()
    blur_tol = options.blur_tol if blur_tol is None else blur_tol
    sweeps = options.refine_sweeps if sweeps is None else sweeps
    if not options.refine_iterations:
        done = [(_cos(b, splines[0], u, closed), u) for u in starts]
    elif len(starts) == 1:                                # nothing to rank
        u, f = _refine(b, splines[0], _blur_stage(pb, splines, starts[0], options, blur_tol),
                       closed, options, sweeps)
        done = [(f, u)]
    else:
        # first on the blurred curves (a smoother landscape), from the promising DP warps only
        dps = _promising([(_cos(b, splines[0], u, closed), u) for u in starts],
                         options.start_margin)
        staged = [(_cos(b, splines[0], v, closed), v)
                  for v in (_blur_stage(pb, splines, u, options, blur_tol) for _, u in dps)]
        staged.sort(key=lambda t: -t[0])
        done = []
        for i, (f, u) in enumerate(staged):
            # then on the curves, with the sweeps: the best few, if near the best
            if i < options.refined_starts and f >= staged[0][0] - options.refine_margin:
                u, f = _refine(b, splines[0], u, closed, options, sweeps)
            done.append((f, u))
    best = (float(sphere.angle_cos(b, pg.q)), np.arange(pg.q.shape[0] + 1, dtype=np.float64))
    for f, u in done:
        if f > best[0]:
            best = (f, u)
    return best


def _starts(pb: Prepared, pg: Prepared, candidates: int) -> np.ndarray:
    """Start shifts (integer cells) to try: the correlation peaks when closed, else just 0."""
    if not pb.closed:
        return np.zeros(1, np.int64)
    return _start_candidates(pb, pg, candidates)


def _align(pb: Prepared, pg: Prepared, options: AlignOptions, inner: np.ndarray | None = None
           ) -> Alignment:
    """g aligned to b; inner: S = b g^T (M, M) if already computed (bit for bit the same)."""
    _check_pair(pb, pg)
    s = _inner(pb, pg) if inner is None else inner
    return _finish(pb.q, pg, *_search(pb, pg, _dp_knots(pb, pg, s, options), options))


def align(b: np.ndarray, g: np.ndarray, closed: bool = False, *,
          options: AlignOptions = AlignOptions()) -> Alignment:
    """Best reparametrization of g (M, n) onto b (M, n): warp (open) or shift + warp (closed).

    b and g are SRVs of any norm (normalized, and projected onto C^c when closed, first).
    Not symmetric: use :func:`distance` for a distance.
    """
    return _align(prepare(b, closed, options=options), prepare(g, closed, options=options),
                  options)


def _geodesic_length(b: np.ndarray, q: np.ndarray, closed: bool) -> float:
    return float(path_straighten(b, q, closed=closed).length)


def _precedes(pa: Prepared, pb: Prepared) -> bool:
    """The canonical order of a pair: pa's unit SRV's bytes before pb's (ties: True)."""
    return pa.q.tobytes() <= pb.q.tobytes()


def _inverse_knots(u: np.ndarray) -> np.ndarray:
    """Knots (M+1,) of the inverse warp: at each cell j of g, the position in cells of b that
    knots u (M+1,) (positions in g at the cells of b) map onto j.  Open curves."""
    return np.interp(np.arange(len(u), dtype=np.float64), u, np.arange(len(u), dtype=np.float64))


def _open_pair(pa: Prepared, pb: Prepared, options: AlignOptions
               ) -> tuple[tuple[float, np.ndarray], tuple[float, np.ndarray]]:
    """The two alignments of open curves pa, pb (canonical order, :func:`_precedes`):
    ((cos, knots) of pb onto pa, (cos, knots) of pa onto pb).

    pb is aligned to pa (DP, blurred stage to ``open_blur_tol``, refinement with
    ``open_sweeps`` sweeps); pa to pb starts from the inverse of that warp, the same optimum of
    the continuous problem, and is refined on the other discretization (knots at the cells of
    pb) with ``inverse_sweeps`` sweeps (:class:`AlignOptions`).
    The two discretizations end in different local optima often enough (up to 0.03 rad apart
    on subject-16 takes) that the smaller distance is the better estimate.  The DP runs once:
    the other way's path would be its transpose (:func:`_dp_path`).
    """
    m = pa.q.shape[0]
    ki, kj = _dp_path(_inner(pa, pb), options.max_step)
    first = _search(pa, pb, [_path_warp(ki, kj, m, m) * m], options, options.open_blur_tol,
                    options.open_sweeps)
    u = _inverse_knots(first[1])
    if options.refine_iterations:
        u, f = _refine(pb.q, pa.splines()[0], u, False, options, options.inverse_sweeps)
    else:
        f = _cos(pb.q, pa.splines()[0], u, False)
    unaligned = float(sphere.angle_cos(pb.q, pa.q))
    second = (f, u) if f > unaligned else (unaligned, np.arange(m + 1, dtype=np.float64))
    return first, second


def pair_distance(pa: Prepared, pb: Prepared, *, geodesic: bool = False,
                  options: AlignOptions = AlignOptions()) -> float:
    """Motion-space distance (radians) of two prepared curves; d(a, b) == d(b, a) exactly.

    Aligns b to a and a to b and keeps the smaller arc distance (both are achieved distances
    between a curve and a reparametrization of the other, so the smaller is the better
    estimate of the infimum): closed curves both ways in full, open ones as
    :func:`_open_pair` in their canonical order.  geodesic=True: the path-straightening length
    between the curve and the aligned other of the better direction (closed: both on an exact
    tie; open: the first of the canonical order).
    """
    _check_pair(pa, pb)
    if not pa.closed:
        if not _precedes(pa, pb):
            pa, pb = pb, pa
        (f1, u1), (f2, u2) = _open_pair(pa, pb, options)
        if not geodesic:
            return float(np.arccos(np.clip(max(f1, f2), -1.0, 1.0)))
        if f1 >= f2:
            return _geodesic_length(pa.q, _finish(pa.q, pb, f1, u1).q, False)
        return _geodesic_length(pb.q, _finish(pb.q, pa, f2, u2).q, False)
    s = _inner(pa, pb)                                    # S^T is the other way's, exactly
    ab = _align(pa, pb, options, s)
    ba = _align(pb, pa, options, s.T)
    if not geodesic:
        return min(ab.distance, ba.distance)
    if ab.distance < ba.distance:
        return _geodesic_length(pa.q, ab.q, True)
    if ba.distance < ab.distance:
        return _geodesic_length(pb.q, ba.q, True)
    return min(_geodesic_length(pa.q, ab.q, True), _geodesic_length(pb.q, ba.q, True))


def distance(a: np.ndarray, b: np.ndarray, closed: bool = False, *, geodesic: bool = False,
             options: AlignOptions = AlignOptions()) -> float:
    """Motion-space distance of SRVs a and b (M, n); see :func:`pair_distance`."""
    return pair_distance(prepare(a, closed, options=options), prepare(b, closed, options=options),
                         geodesic=geodesic, options=options)
