"""The manifold C^c of unit-length closed curves in SRV form (paper eq. 6, Alg. 1;
docs/geometry.md §4).

A closed SRV q (M, n) has M segments around the circle; it is closed when the residual
G(q) = h sum_k q_k |q_k| (the curve's end minus its start) is zero, and unit when |q| = 1.
Functions take (M, n) or a stack (B, M, n) (one projection per stacked curve, all at once).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from mocapgeo.manifold import sphere

#: default target of the Newton projection: |G(q)| (Euclidean norm in R^n)
TOL = 1e-12
#: Newton iterations before giving up (each is one n x n solve per curve)
MAX_ITER = 60
#: smallest step fraction tried by the backtracking line search of one Newton iteration
MIN_STEP = 2.0 ** -30


def _seg_norms(q: np.ndarray) -> np.ndarray:
    """|q_k| per segment: (..., M)."""
    return np.sqrt(np.einsum("...kn,...kn->...k", q, q))


def residual(q: np.ndarray) -> np.ndarray:
    """G(q) = h sum_k q_k |q_k|: (n,) for (M, n), (B, n) for a stack."""
    q = np.asarray(q, dtype=np.float64)
    return np.matmul(_seg_norms(q)[..., None, :], q)[..., 0, :] / q.shape[-2]


def _gram(q: np.ndarray) -> np.ndarray:
    """J_ij = <b_i, b_j> = delta_ij |q|^2 + 3 h sum_k q_ki q_kj: (..., n, n)."""
    m, n = q.shape[-2:]
    qq = np.matmul(np.swapaxes(q, -1, -2), q) / m
    return 3.0 * qq + np.trace(qq, axis1=-2, axis2=-1)[..., None, None] * np.eye(n)


def _combine(q: np.ndarray, nq: np.ndarray, beta: np.ndarray) -> np.ndarray:
    """sum_i beta_i b_i = (q_k . beta / |q_k|) q_k + |q_k| beta, without forming b: (..., M, n)."""
    safe = np.where(nq > 0, nq, 1.0)
    coef = np.matmul(q, beta[..., None])[..., 0] / safe
    return coef[..., None] * q + nq[..., None] * beta[..., None, :]


def _basis_inner(q: np.ndarray, nq: np.ndarray, w: np.ndarray) -> np.ndarray:
    """(<b_i, w>)_i = h sum_k [(q_k . w_k / |q_k|) q_ki + |q_k| w_ki]: (..., n)."""
    safe = np.where(nq > 0, nq, 1.0)
    qw = np.einsum("...kn,...kn->...k", q, w) / safe
    return (np.matmul(qw[..., None, :], q) + np.matmul(nq[..., None, :], w))[..., 0, :] \
        / q.shape[-2]


def normal_basis(q: np.ndarray) -> np.ndarray:
    """The n vectors b_i(k) = (q_ki / |q_k|) q_k + |q_k| e_i spanning N_q (with q itself).

    q: (M, n) -> (n, M, n); b_i is the gradient of G_i.  Memory n*M*n: for large curves use
    :func:`project` / :func:`project_tangent`, which never form it.
    """
    q = np.asarray(q, dtype=np.float64)
    n = q.shape[-1]
    nq = _seg_norms(q)
    return np.stack([_combine(q, nq, e) for e in np.eye(n)])


def project(q: np.ndarray, tol: float = TOL, max_iter: int = MAX_ITER,
            info: bool = False):
    """Nearest-in-the-Newton-sense unit closed SRV to ``q`` (paper Algorithm 1, §4 of
    docs/geometry.md).

    q: (M, n) or (B, M, n), any norm (it is normalized first).  Each Newton step moves along
    the normal basis, beta = -J^-1 G(q), then renormalizes; the step is halved until |G|
    falls, so curves far from closed (whole non-periodic takes) converge too; near the
    solution the full step is taken and convergence is quadratic.
    Returns the projected array (same shape); with ``info=True`` also a dict with
    'iterations' (max over the stack) and 'residual' (max |G| after; above ``tol`` only if
    ``max_iter`` ran out or no step could lower |G| — callers that need closure check it).
    A curve already closed to ``tol`` is returned unchanged apart from normalization.
    """
    q = sphere.normalize(np.asarray(q, dtype=np.float64))
    single = q.ndim == 2
    qs = q[None] if single else q.reshape((-1,) + q.shape[-2:]).copy()
    r = residual(qs)
    rn = np.linalg.norm(r, axis=-1)
    stuck = np.zeros(len(qs), dtype=bool)      # no step down to MIN_STEP lowered |G|
    it = 0
    while it < max_iter:
        active = np.nonzero((rn > tol) & ~stuck)[0]
        if len(active) == 0:
            break
        it += 1
        qa = qs[active]
        nq = _seg_norms(qa)
        beta = -np.linalg.solve(_gram(qa), r[active][..., None])[..., 0]
        step = _combine(qa, nq, beta)
        t = 1.0
        todo = np.arange(len(active))           # curves of this iteration still halving
        while len(todo):
            cand = sphere.normalize(qa[todo] + t * step[todo])
            rc = residual(cand)
            rnc = np.linalg.norm(rc, axis=-1)
            ok = rnc < rn[active[todo]]
            done = active[todo[ok]]
            qs[done], r[done], rn[done] = cand[ok], rc[ok], rnc[ok]
            todo = todo[~ok]
            t *= 0.5
            if t < MIN_STEP:
                stuck[active[todo]] = True
                break
    out = qs[0] if single else qs.reshape(q.shape)
    if info:
        return out, {"iterations": it, "residual": float(rn.max(initial=0.0))}
    return out


class TangentSpaces:
    """T_q C^c at each of a stack of unit closed SRVs qs (B, M, n), factorized once.

    Holds the Cholesky factors of the (n+1) x (n+1) Gram matrices of {q, b_1..b_n} at every
    q, so that each further projection costs O(M n + n^2).  ``qs`` is copied (read-only).
    """

    def __init__(self, qs: np.ndarray):
        qs = np.array(qs, dtype=np.float64, copy=True)
        if qs.ndim != 3:
            raise ValueError(f"qs must be (B, M, n), got {qs.shape}")
        qs.setflags(write=False)
        n = qs.shape[-1]
        self.qs = qs
        self._nq = _seg_norms(qs)
        g = residual(qs)
        gram = np.empty(qs.shape[:1] + (n + 1, n + 1))
        gram[:, 0, 0] = sphere.inner(qs, qs)
        gram[:, 0, 1:] = 2.0 * g
        gram[:, 1:, 0] = 2.0 * g
        gram[:, 1:, 1:] = _gram(qs)
        try:
            self._chol = np.linalg.cholesky(gram)
            self._pinv = None
        except np.linalg.LinAlgError:            # degenerate basis (e.g. a curve that stops)
            self._chol = None
            self._pinv = np.linalg.pinv(gram, hermitian=True)

    def _solve(self, rhs: np.ndarray, j: int) -> np.ndarray:
        if self._chol is None:
            return self._pinv[j] @ rhs
        return scipy.linalg.cho_solve((self._chol[j], True), rhs, check_finite=False)

    def normal(self, w: np.ndarray, j: int | None = None) -> np.ndarray:
        """Component of w in N_q: w (B, M, n) at every q, or (M, n) at qs[j]."""
        w = np.asarray(w, dtype=np.float64)
        if j is None:
            return np.stack([self.normal(wj, i) for i, wj in enumerate(w)])
        q, nq = self.qs[j], self._nq[j]
        rhs = np.empty(q.shape[-1] + 1)
        rhs[0] = sphere.inner(q, w)
        rhs[1:] = _basis_inner(q, nq, w)
        coef = self._solve(rhs, j)
        return coef[0] * q + _combine(q, nq, coef[1:])

    def tangent(self, w: np.ndarray, j: int | None = None) -> np.ndarray:
        """Component of w in T_q C^c: w (B, M, n) at every q, or (M, n) at qs[j]."""
        w = np.asarray(w, dtype=np.float64)
        return w - self.normal(w, j)


def project_tangent(q: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Component of ``w`` in T_q C^c: w minus its projection on span{q, b_1..b_n}.

    q: unit closed SRV (M, n) or (B, M, n); w: same shape.  Solves the (n+1) x (n+1) Gram
    system [[|q|^2, 2G^T], [2G, J]] (as <q, b_i> = 2 G_i(q)).
    """
    q = np.asarray(q, dtype=np.float64)
    w = np.asarray(w, dtype=np.float64)
    if q.ndim == 2:
        return TangentSpaces(q[None]).tangent(w, 0)
    return TangentSpaces(q.reshape((-1,) + q.shape[-2:])).tangent(
        w.reshape((-1,) + w.shape[-2:])).reshape(w.shape)
