"""The unit sphere of L2 = the space C^o of unit-length open curves in SRV form
(docs/geometry.md §3).

All functions take SRVs of shape (M, n), or stacks (..., M, n) where stated, with h = 1/M.
Angles/distances are in radians of the sphere (arc length).
"""

from __future__ import annotations

import numpy as np

#: below this angle (radians) log/exp/slerp use their first-order limits (no 0/0)
SMALL_ANGLE = 1e-12


def inner(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """L2 inner product h sum_k a_k . b_k over the last two axes of (..., M, n) arrays.

    Symmetric bit for bit: inner(a, b) == inner(b, a).
    """
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    m = a.shape[-2]
    return np.sum(a * b, axis=(-2, -1)) / m


def norm(a: np.ndarray) -> np.ndarray:
    """L2 norm sqrt(<a, a>) over the last two axes."""
    return np.sqrt(np.maximum(inner(a, a), 0.0))


def normalize(a: np.ndarray) -> np.ndarray:
    """a / |a| (each element of a stack separately); raises ValueError for a zero vector."""
    n = norm(a)
    if np.any(n == 0):
        raise ValueError("cannot normalize a zero SRV (the curve does not move)")
    return np.asarray(a, dtype=np.float64) / np.asarray(n)[..., None, None]


def angle_cos(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """cos of the angle between unit vectors a and b, clipped to [-1, 1]."""
    return np.clip(inner(a, b), -1.0, 1.0)


def distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Arc distance (radians, in [0, pi]) of unit SRVs; exactly symmetric.

    Computed as 2 atan2(|a - b|, |a + b|) (= arccos <a, b> for unit vectors), which keeps full
    relative accuracy near 0 and pi, where arccos loses half the digits.
    """
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    return 2.0 * np.arctan2(norm(a - b), norm(a + b))


def log(b: np.ndarray, g: np.ndarray) -> np.ndarray:
    """Tangent vector at unit ``b`` pointing to unit ``g`` with norm d(b, g): (M, n) or (..., M, n).

    theta/sin(theta) (g - cos(theta) b); 0 when g == b.  Antipodal points (theta = pi) have no
    unique log; the formula then returns a large, ill-defined vector — avoid them.
    """
    b = np.asarray(b, dtype=np.float64)
    g = np.asarray(g, dtype=np.float64)
    c = angle_cos(b, g)
    theta = distance(b, g)
    v = g - np.asarray(c)[..., None, None] * b
    # remove round-off along b so the result is tangent
    v = v - np.asarray(inner(v, b))[..., None, None] * b
    nv = norm(v)
    scale = np.where(nv > SMALL_ANGLE, theta / np.where(nv > SMALL_ANGLE, nv, 1.0), 1.0)
    return v * np.asarray(scale)[..., None, None]


def exp(b: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Point reached from unit ``b`` along tangent ``v`` for arc length |v|: cos|v| b + sin|v| v/|v|.

    The result is renormalized (unit to round-off).
    """
    b = np.asarray(b, dtype=np.float64)
    v = np.asarray(v, dtype=np.float64)
    t = norm(v)
    safe = np.where(t > SMALL_ANGLE, t, 1.0)
    sinc = np.where(t > SMALL_ANGLE, np.sin(t) / safe, 1.0)
    out = np.cos(t)[..., None, None] * b + np.asarray(sinc)[..., None, None] * v
    return normalize(out)


def slerp(b: np.ndarray, g: np.ndarray, s) -> np.ndarray:
    """Great-circle geodesic from unit ``b`` (s = 0) to unit ``g`` (s = 1), docs/geometry.md §3.

    b, g: (M, n).  s: scalar -> (M, n); array of shape (S,) -> (S, M, n).  s may lie outside
    [0, 1] (extrapolation).  End points are returned exactly for s = 0 and s = 1.
    Antipodal end points (no unique great circle) raise ValueError.
    """
    b = np.asarray(b, dtype=np.float64)
    g = np.asarray(g, dtype=np.float64)
    s_arr = np.asarray(s, dtype=np.float64)
    ss = np.atleast_1d(s_arr)
    theta = float(distance(b, g))
    if theta < SMALL_ANGLE:
        out = (1.0 - ss)[:, None, None] * b + ss[:, None, None] * g
    else:
        st = np.sin(theta)
        if st < SMALL_ANGLE:
            raise ValueError("slerp between antipodal SRVs is not unique")
        out = (np.sin((1.0 - ss) * theta)[:, None, None] * b
               + np.sin(ss * theta)[:, None, None] * g) / st
    out[ss == 0.0] = b
    out[ss == 1.0] = g
    return out[0] if s_arr.ndim == 0 else out


def project_tangent(q: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Component of ``w`` tangent to the sphere at unit ``q``: w - <w, q> q.  (..., M, n)."""
    q = np.asarray(q, dtype=np.float64)
    w = np.asarray(w, dtype=np.float64)
    return w - np.asarray(inner(w, q))[..., None, None] * q


def transport(v: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Parallel transport of tangent ``v`` at unit ``a`` to unit ``b`` along their great circle.

    v - <v, b> / (1 + <a, b>) (a + b); undefined for antipodal a, b.
    """
    v = np.asarray(v, dtype=np.float64)
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    c = inner(a, b)
    return v - (np.asarray(inner(v, b)) / (1.0 + np.asarray(c)))[..., None, None] * (a + b)
