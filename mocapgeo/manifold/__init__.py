"""Manifold core: SRV curves (``curves``), the sphere of open curves (``sphere``), the manifold
of closed curves (``closed``), geodesics by path-straightening (``geodesic``), Karcher means
(``mean``) and reparametrization (``reparam``).

Conventions shared by every module (docs/geometry.md §2-§4): an SRV ``q`` is an (M, n)
float64 array, piecewise constant on M segments of [0, 1] with h = 1/M; the L2 inner product is
<p, q> = h sum_k p_k . q_k.  Functions accept a stack (..., M, n) where stated.
Every function is pure: inputs are never modified.
"""
