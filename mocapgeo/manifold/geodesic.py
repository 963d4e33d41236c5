"""Geodesics between unit SRVs by path-straightening (docs/geometry.md §5; SKJJ 2011 Sec. 4.3).

A path is held at K+1 points alpha_j = alpha(j/K), an array (K+1, M, n).  Starting from the
slerp between the end points (each point projected onto C^c), each iteration computes the
Palais-metric gradient of the path energy, w_j = u_j - tau_j u~_j (u: covariant integral of
d alpha/d tau; u~: u(1) transported backwards), and steps alpha_j <- P(alpha_j - eps w_j)
(P: projection onto C^c).  eps starts at the previous accepted value times 2 (at most
``MAX_STEP``) and is halved until the energy does not rise, so the energy history is
non-increasing by construction.  End points are never touched; every interior point is
projected to |G| <= 1e-12.

Stop rule: the integrated gradient |w| = sqrt(1/K sum_j |w_j|^2) <= tol * L, or the relative
energy decrease of an accepted step < ``rtol``, or no step size lowers the energy
(see :class:`Geodesic`.stop).  d alpha/d tau at alpha_j is the backward difference
-K log_{alpha_j}(alpha_{j-1}) on the sphere, projected onto T C^c.  The discrete gradient is
crude for coarse paths (K < 8 over long distances): use K >= 8 (default 12).

With closed=False the same routine runs on the sphere C^o (tangent space = orthogonal
complement of q, projection = normalization); its geodesic is the slerp.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mocapgeo.manifold import closed as closed_curves
from mocapgeo.manifold import sphere

#: default number of path segments K (path points K + 1)
DEFAULT_K = 12
#: default stop threshold on |w| relative to the path length
DEFAULT_TOL = 1e-5
#: default iteration budget
DEFAULT_MAX_ITER = 200
#: largest gradient step (eps = 1 straightens a path in one step in flat space)
MAX_STEP = 1.0
#: smallest step tried before declaring that the energy cannot be lowered
MIN_STEP = 2.0 ** -3
#: default stop when an accepted step lowers the energy by less than this fraction (the
#: length is then within about this fraction of the scheme's limit)
DEFAULT_RTOL = 1e-6
#: |G| above which an end point is refused as not closed
END_TOL = 1e-9


@dataclass(frozen=True, eq=False)
class Geodesic:
    """Result of :func:`path_straighten`.

    path: (K+1, M, n) points alpha(tau_j), tau_j = j/K, path[0] = q0 and path[K] = q1 exactly;
    length: L = sum_j d_sphere(path[j], path[j+1]) (radians), the geodesic distance;
    energies: (iterations+1,) discrete path energy (:func:`path_energy`), non-increasing;
    iterations: gradient steps taken; gradient: final integrated |w|;
    stop: why it stopped: 'gradient' (|w| <= tol L), 'energy' (relative decrease below
    ``rtol``), 'stalled' (no step down to ``MIN_STEP`` lowers the energy: the discrete
    scheme's limit, typical after 1-3 steps on motion curves) or 'max_iter';
    converged: stop != 'max_iter'.
    """

    path: np.ndarray
    length: float
    energies: np.ndarray
    iterations: int
    converged: bool
    gradient: float
    stop: str

    def velocity0(self) -> np.ndarray:
        """Initial velocity (M, n) at path[0], tangent, with norm L: the log map at q0."""
        return _initial_velocity(self.path, self.length)


def _steps(path: np.ndarray) -> np.ndarray:
    """Arc lengths d(path[j], path[j+1]): (K,)."""
    return sphere.distance(path[:-1], path[1:])


def path_length(path: np.ndarray) -> float:
    """Length sum_j d(path[j], path[j+1]) of a (K+1, M, n) path of unit SRVs (radians)."""
    return float(np.sum(_steps(np.asarray(path, dtype=np.float64))))


def path_energy(path: np.ndarray) -> float:
    """Discrete energy (K/2) sum_j d(path[j], path[j+1])^2 of a (K+1, M, n) path.

    It is >= L^2 / 2, with equality for a path at constant speed.
    """
    path = np.asarray(path, dtype=np.float64)
    k = len(path) - 1
    return float(0.5 * k * np.sum(_steps(path) ** 2))


class _Space:
    """Projection and tangent spaces of C^c (closed) or C^o (open) for a stack of points."""

    def __init__(self, closed: bool):
        self.closed = closed

    def project(self, qs: np.ndarray) -> np.ndarray:
        if self.closed:
            return closed_curves.project(qs)
        return sphere.normalize(qs)

    def tangents(self, qs: np.ndarray):
        if self.closed:
            return closed_curves.TangentSpaces(qs)
        return _SphereTangents(qs)


class _SphereTangents:
    """Same interface as :class:`mocapgeo.manifold.closed.TangentSpaces` for the sphere."""

    def __init__(self, qs: np.ndarray):
        self.qs = qs

    def tangent(self, w: np.ndarray, j: int | None = None) -> np.ndarray:
        return sphere.project_tangent(self.qs if j is None else self.qs[j], w)


def _transport(u: np.ndarray, tangents, j: int) -> np.ndarray:
    """u moved to the tangent space at point j, keeping its norm (docs/geometry.md §5 step 2)."""
    nu = sphere.norm(u)
    if nu == 0:
        return u
    v = tangents.tangent(u, j)
    nv = sphere.norm(v)
    return v * (nu / nv) if nv > 0 else v


def _gradient(path: np.ndarray, space: _Space) -> np.ndarray:
    """Palais gradient w (K+1, M, n) of the energy at ``path``; w[0] = w[K] = 0."""
    k = len(path) - 1
    tangents = space.tangents(path)
    diff = np.zeros_like(path)
    diff[1:] = -k * sphere.log(path[1:], path[:-1])          # backward difference on the sphere
    dalpha = tangents.tangent(diff)
    u = np.zeros_like(path)
    for j in range(1, k + 1):
        u[j] = _transport(u[j - 1], tangents, j) + dalpha[j] / k
    back = np.zeros_like(path)                  # back[0] is not needed: w[0] = 0
    back[k] = u[k]
    for j in range(k - 1, 0, -1):
        back[j] = _transport(back[j + 1], tangents, j)
    tau = np.arange(k + 1) / k
    w = u - tau[:, None, None] * back
    w[0] = 0.0
    w[k] = 0.0
    return w


def _check_end(q: np.ndarray, name: str, closed: bool) -> np.ndarray:
    q = np.asarray(q, dtype=np.float64)
    if q.ndim != 2:
        raise ValueError(f"{name} must be (M, n), got {q.shape}")
    if abs(float(sphere.norm(q)) - 1.0) > END_TOL:
        raise ValueError(f"{name} is not a unit SRV (|q| = {float(sphere.norm(q))})")
    if closed and np.linalg.norm(closed_curves.residual(q)) > END_TOL:
        raise ValueError(f"{name} is not closed (|G| = {np.linalg.norm(closed_curves.residual(q)):.3g}); "
                         "project it first")
    return q


def initial_path(q0: np.ndarray, q1: np.ndarray, k: int = DEFAULT_K,
                 closed: bool = True) -> np.ndarray:
    """Slerp from q0 to q1 at K+1 points, interior points projected onto C^c: (K+1, M, n)."""
    path = sphere.slerp(q0, q1, np.arange(k + 1) / k)
    if closed and k > 1:
        path[1:-1] = closed_curves.project(path[1:-1])
    path[0], path[-1] = q0, q1
    return path


def path_straighten(q0: np.ndarray, q1: np.ndarray, closed: bool = True, k: int = DEFAULT_K,
                    tol: float = DEFAULT_TOL, max_iter: int = DEFAULT_MAX_ITER,
                    path: np.ndarray | None = None, rtol: float = DEFAULT_RTOL) -> Geodesic:
    """Geodesic from unit SRV q0 to q1 (both (M, n)) on C^c (closed=True) or C^o.

    q0, q1 must be unit (and closed, for C^c: project them first); they are the exact end
    points of the result.  k: path segments; path: optional (K+1, M, n) starting path
    (default :func:`initial_path`), its end points are replaced by q0, q1; tol: stop when
    |w| <= tol * L; rtol: stop when a step lowers the energy by less than rtol * E.
    See the module docstring for the step and stop rules.
    """
    q0 = _check_end(q0, "q0", closed)
    q1 = _check_end(q1, "q1", closed)
    if q0.shape != q1.shape:
        raise ValueError(f"end points differ in shape: {q0.shape} vs {q1.shape}")
    if k < 1:
        raise ValueError(f"k must be >= 1, got {k}")
    space = _Space(closed)
    if path is None:
        alpha = initial_path(q0, q1, k, closed)
    else:
        alpha = np.array(path, dtype=np.float64, copy=True)
        if alpha.shape != (k + 1,) + q0.shape:
            raise ValueError(f"path must be {(k + 1,) + q0.shape}, got {alpha.shape}")
        alpha[1:-1] = space.project(alpha[1:-1]) if k > 1 else alpha[1:-1]
    alpha[0], alpha[-1] = q0, q1
    energy = path_energy(alpha)
    energies = [energy]
    eps = MAX_STEP
    grad = 0.0
    it = 0
    stop = "max_iter"
    while it < max_iter:
        if k < 2:
            stop = "gradient"
            break
        w = _gradient(alpha, space)
        grad = float(np.sqrt(np.sum(sphere.inner(w, w)) / k))
        if grad <= tol * max(path_length(alpha), tol):
            stop = "gradient"
            break
        eps = min(2.0 * eps, MAX_STEP)
        accepted = None
        while eps >= MIN_STEP:
            trial = alpha.copy()
            trial[1:-1] = space.project(alpha[1:-1] - eps * w[1:-1])
            e_trial = path_energy(trial)
            if e_trial <= energy:
                accepted = trial, e_trial
                break
            eps *= 0.5
        if accepted is None:
            stop = "stalled"
            break
        it += 1
        alpha, e_new = accepted
        decrease = energy - e_new
        energy = e_new
        energies.append(energy)
        if decrease <= rtol * energy:
            stop = "energy"
            break
    return Geodesic(alpha, path_length(alpha), np.asarray(energies), it, stop != "max_iter",
                    grad, stop)


def distance(q0: np.ndarray, q1: np.ndarray, closed: bool = True, **options) -> float:
    """Geodesic distance (radians) between unit SRVs, exactly symmetric: d(a, b) == d(b, a).

    The pair is put in a canonical order (by their bytes) before :func:`path_straighten`
    (options go to it), so both argument orders run the same computation.
    """
    a = np.ascontiguousarray(q0, dtype=np.float64)
    b = np.ascontiguousarray(q1, dtype=np.float64)
    if a.tobytes() > b.tobytes():
        a, b = b, a
    return path_straighten(a, b, closed=closed, **options).length


def _initial_velocity(path: np.ndarray, length: float) -> np.ndarray:
    """Tangent at path[0] along the first path step, scaled to norm ``length``: (M, n)."""
    v = sphere.log(path[0], path[1])
    nv = float(sphere.norm(v))
    return v * (length / nv) if nv > 0 else v
