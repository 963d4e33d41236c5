"""Frozen session-1 copy of mocapgeo/manifold/_dp.py (baseline of bench/core.py; keep).

numba kernels of the elastic alignment: the DP over warps, and the refinement of a warp.

DP: dynamic programming over warps on the inner-product matrix of two piecewise-constant SRVs.

The grid has nodes (i, j), 0 <= i <= Mb, 0 <= j <= Mg (i counts cells of b, j cells of g).
A path from (0, 0) to (Mb, Mg) made of moves (di, dj), 1 <= di, dj <= D, gcd(di, dj) = 1,
is a piecewise-linear warp phi.  Along a move the integral of b(t) . g(phi(t)) sqrt(phi'(t))
is exact for piecewise-constant SRVs: it is a fixed weighted sum of entries S[a, c] = b_a . g_c
over the cells (a, c) that the move's segment crosses, weighted by the t-length of the crossing.
Those weights depend only on the move's shape, so they are tabulated once per D.

Refinement: the warp's knots u (K+1,), in cells of g, are moved continuously to raise the
cosine between b and g's polyline resampled at u (the curve-level action of ``reparam``), by
Gauss-Newton steps and knot-by-knot cell searches.

numba is imported here only; import this module lazily (it compiles on first use, cached).
"""

from __future__ import annotations

from functools import lru_cache
from math import gcd

import numpy as np
from numba import njit

#: floor of a segment length in the refinement's derivatives (zero-speed cells)
TINY = 1e-300
#: ridge added to the Gauss-Newton matrix, relative to its mean diagonal
RIDGE = 1e-8
#: trial positions per cell of a knot in `knot_sweep`
SWEEP_POINTS = 4


@lru_cache(maxsize=8)
def move_table(max_step: int) -> tuple[np.ndarray, ...]:
    """Moves and the cells their segments cross, for steps 1..max_step with coprime (di, dj).

    Returns read-only arrays (di, dj, start, cell_a, cell_c, length):
    move m crosses the cells start[m]:start[m+1], cell (cell_a, cell_c) relative to the move's
    start node, for a length `length` measured along the b axis in cell units (they sum to di).
    """
    dis, djs, starts, cas, ccs, lens = [], [], [0], [], [], []
    for di in range(1, max_step + 1):
        for dj in range(1, max_step + 1):
            if gcd(di, dj) != 1:
                continue
            # break points along x (b cells): integer x and the x where y = x dj/di is integer
            xs = np.union1d(np.arange(di + 1, dtype=float), np.arange(dj + 1) * (di / dj))
            mids = 0.5 * (xs[:-1] + xs[1:])
            dis.append(di)
            djs.append(dj)
            cas.extend(np.floor(mids).astype(np.int64))
            ccs.extend(np.floor(mids * dj / di).astype(np.int64))
            lens.extend(np.diff(xs))
            starts.append(len(lens))
    out = (np.array(dis, np.int64), np.array(djs, np.int64), np.array(starts, np.int64),
           np.array(cas, np.int64), np.array(ccs, np.int64), np.array(lens, float))
    for a in out:
        a.setflags(write=False)
    return out


@njit(cache=True)
def dp_warp_kernel(S, di, dj, start, ca, cc, w):  # pragma: no cover - compiled
    """Maximize the sum over a path's moves of sum_cells w * S[a, c].

    S: (Mb, Mg) float64 C-contiguous; move arrays from `move_table`, w = per-cell weights
    (length times the move's h sqrt(slope)).  Returns (best value, knots_i, knots_j) with the
    path's nodes from (0, 0) to (Mb, Mg) in order.
    """
    mb, mg = S.shape
    n_moves = di.shape[0]
    dmax = 1
    for m in range(n_moves):
        dmax = max(dmax, di[m], dj[m])
    E = np.full((mb + 1, mg + 1), -np.inf)
    arg = np.full((mb + 1, mg + 1), -1, np.int64)
    E[0, 0] = 0.0
    tmp = np.empty(mg + 1)
    for i in range(1, mb + 1):
        # nodes reachable from (0, 0) and reaching (mb, mg) with slopes in [1/dmax, dmax]
        jlo = max(1, (i + dmax - 1) // dmax, mg - dmax * (mb - i))
        jhi = min(dmax * i, mg - (mb - i + dmax - 1) // dmax)
        Ei = E[i]
        Ai = arg[i]
        for m in range(n_moves):
            a = di[m]
            b = dj[m]
            lo = max(jlo, b)
            n_j = jhi - lo + 1
            if a > i or n_j <= 0:
                continue
            i0 = i - a
            # slices with non-negative loop indices let LLVM vectorize the loops below
            t = tmp[:n_j]
            src = E[i0, lo - b: lo - b + n_j]
            for jj in range(n_j):
                t[jj] = src[jj]
            for k in range(start[m], start[m + 1]):
                wk = w[k]
                o = lo + cc[k] - b
                row = S[i0 + ca[k], o: o + n_j]
                for jj in range(n_j):
                    t[jj] += wk * row[jj]
            ev = Ei[lo: lo + n_j]
            av = Ai[lo: lo + n_j]
            for jj in range(n_j):
                if t[jj] > ev[jj]:
                    ev[jj] = t[jj]
                    av[jj] = m
    # backtrack
    n_knots = 1
    i = mb
    j = mg
    while i > 0:
        m = arg[i, j]
        i -= di[m]
        j -= dj[m]
        n_knots += 1
    ki = np.empty(n_knots, np.int64)
    kj = np.empty(n_knots, np.int64)
    i = mb
    j = mg
    p = n_knots - 1
    ki[p] = i
    kj[p] = j
    while i > 0:
        m = arg[i, j]
        i -= di[m]
        j -= dj[m]
        p -= 1
        ki[p] = i
        kj[p] = j
    return E[mb, mg], ki, kj


@njit(cache=True)
def inner_matrix(b, gt):  # pragma: no cover - compiled
    """S = b g^T (Mb, Mg) from b (Mb, n) and gt = g^T (n, Mg), both C-contiguous.

    A plain loop rather than BLAS: one thread, and the same rounding on every machine.
    """
    mb, n = b.shape
    mg = gt.shape[1]
    s = np.zeros((mb, mg))
    for i in range(mb):
        si = s[i]
        for k in range(n):
            x = b[i, k]
            gk = gt[k]
            for j in range(mg):
                si[j] += x * gk[j]
    return s


# -- refinement of a warp's knots on the exact curve-level action ------------------------------

@njit(cache=True)
def positions(w, cum, u, periodic, pos, cell):  # pragma: no cover - compiled
    """Points (minus c_0) of g's polyline at knots u (cells of g) into pos (K+1, n), cells into
    cell (K+1,).  w: (M, n) cell velocities g |g|; cum: (M+1, n) their cumulative sums."""
    m, n = w.shape
    for k in range(u.shape[0]):
        lo = np.floor(u[k])
        if periodic:
            per = np.floor(lo / m)
            c = int(lo - per * m)
            frac = u[k] - lo
            for i in range(n):
                pos[k, i] = (per * cum[m, i] + cum[c, i] + frac * w[c, i]) / m
        else:
            c = min(int(lo), m - 1)
            frac = u[k] - c
            for i in range(n):
                pos[k, i] = (cum[c, i] + frac * w[c, i]) / m
        cell[k] = c


@njit(cache=True)
def warp_objective(b, w, cum, u, periodic, want_step, step, floor):  # pragma: no cover
    """cos of the angle between unit b (K, n) and g's polyline resampled at knots u (K+1,).

    With want_step and a cos above floor (pass -inf for always; a trial step that does not
    beat floor is rejected anyway), also writes into step (K+1,) a Gauss-Newton ascent step:
    the exact gradient of the cosine solved against the tridiagonal (cyclic when periodic)
    Gauss-Newton matrix of 1/2 |q~ - b|^2.  Open curves keep both end knots fixed.
    """
    k, n = b.shape
    m = w.shape[0]
    pos = np.empty((k + 1, n))
    cell = np.empty(k + 1, np.int64)
    positions(w, cum, u, periodic, pos, cell)
    hk = 1.0 / k
    lens = np.empty(k)
    p = 0.0
    total = 0.0
    for s in range(k):
        l2 = 0.0
        bd = 0.0
        for i in range(n):
            d = pos[s + 1, i] - pos[s, i]
            l2 += d * d
            bd += b[s, i] * d
        ln = np.sqrt(l2)
        lens[s] = ln
        total += ln
        if ln > 0.0:
            p += hk * bd / np.sqrt(hk * ln)
    nrm = np.sqrt(total)
    if nrm == 0.0:
        return -1.0
    f = p / nrm
    if not want_step or f <= floor:
        return f
    grad = np.zeros(k + 1)
    diag = np.zeros(k + 1)
    off = np.zeros(k)
    unit = np.empty(n)
    for s in range(k):
        ln = max(lens[s], TINY)
        r = np.sqrt(hk / ln)
        bu = 0.0
        for i in range(n):
            unit[i] = (pos[s + 1, i] - pos[s, i]) / ln
            bu += b[s, i] * unit[i]
        ca = cell[s]
        cb = cell[s + 1]
        ua = 0.0
        ub = 0.0
        for i in range(n):
            ua += unit[i] * w[ca, i]
            ub += unit[i] * w[cb, i]
        ua /= m
        ub /= m
        ga = 0.0
        gb = 0.0
        aa = 0.0
        bb = 0.0
        ab = 0.0
        c1 = r / nrm
        c2 = 0.5 * (c1 * bu + p / (nrm * nrm * nrm))
        a_scale = r / hk
        for i in range(n):
            gi = c1 * b[s, i] - c2 * unit[i]              # dF / dDelta_s
            wa = w[ca, i] / m
            wb = w[cb, i] / m
            ga += gi * wa
            gb += gi * wb
            xa = (wa - 0.5 * ua * unit[i]) * a_scale      # d q~_s / d u_s   (negated)
            xb = (wb - 0.5 * ub * unit[i]) * a_scale      # d q~_s / d u_s+1
            aa += xa * xa
            bb += xb * xb
            ab -= xa * xb
        grad[s + 1] += gb
        grad[s] -= ga
        diag[s + 1] += hk * bb
        diag[s] += hk * aa
        off[s] = hk * ab
    _tridiagonal_step(grad, diag, off, periodic, step)
    return f


@njit(cache=True)
def _thomas(sub, dia, sup, rhs):  # pragma: no cover - compiled
    """Solve a tridiagonal system (sub[i] at (i, i-1), sup[i] at (i, i+1))."""
    nv = dia.shape[0]
    c = np.empty(nv)
    x = np.empty(nv)
    beta = dia[0]
    x[0] = rhs[0] / beta
    for i in range(1, nv):
        c[i - 1] = sup[i - 1] / beta
        beta = dia[i] - sub[i] * c[i - 1]
        x[i] = (rhs[i] - sub[i] * x[i - 1]) / beta
    for i in range(nv - 2, -1, -1):
        x[i] -= c[i] * x[i + 1]
    return x


@njit(cache=True)
def _tridiagonal_step(grad, diag, off, periodic, step):  # pragma: no cover - compiled
    """step = H^-1 grad for the knots' tridiagonal H (diag, off[j] couples j and j+1).

    Open: knots 0 and K are fixed.  Periodic: knot K is knot 0 (cyclic system, solved by
    Sherman-Morrison).  A ridge of RIDGE times the mean diagonal keeps H invertible.
    """
    k = diag.shape[0] - 1
    step[:] = 0.0
    if periodic:
        nv = k
        d = diag[:k].copy()
        d[0] += diag[k]
        g = grad[:k].copy()
        g[0] += grad[k]
    else:
        nv = k - 1
        if nv < 1:
            return
        d = diag[1:k].copy()
        g = grad[1:k].copy()
    ridge = RIDGE * (np.mean(d) + TINY)
    for i in range(nv):
        d[i] += ridge
    sub = np.zeros(nv)
    sup = np.zeros(nv)
    first = 0 if periodic else 1
    for i in range(nv - 1):
        sup[i] = off[i + first]
        sub[i + 1] = off[i + first]
    if periodic and nv > 2:
        corner = off[k - 1]
        gamma = -d[0]
        dd = d.copy()
        dd[0] -= gamma
        dd[nv - 1] -= corner * corner / gamma
        y = _thomas(sub, dd, sup, g)
        uv = np.zeros(nv)
        uv[0] = gamma
        uv[nv - 1] = corner
        z = _thomas(sub, dd, sup, uv)
        vy = y[0] + corner / gamma * y[nv - 1]
        vz = z[0] + corner / gamma * z[nv - 1]
        x = y - z * (vy / (1.0 + vz))
    else:
        x = _thomas(sub, d, sup, g)
    for i in range(nv):
        step[i + first] = x[i]
    if periodic:
        step[k] = step[0]


@njit(cache=True)
def _legal(u, m, periodic, gap):  # pragma: no cover - compiled
    """Knots made increasing by at least gap; ends 0 and m (open) or u_K = u_0 + m (periodic)."""
    k = u.shape[0] - 1
    v = u.copy()
    first = v[0] if periodic else 0.0
    v[0] = first
    v[k] = first + m
    for j in range(1, k):
        v[j] = min(max(v[j], first), first + m)
    for j in range(1, k):
        v[j] = max(v[j], v[j - 1] + gap)
    for j in range(k - 1, 0, -1):
        v[j] = min(v[j], v[j + 1] - gap)
    return v


@njit(cache=True)
def _segment(b, pa, pb, s, hk):  # pragma: no cover - compiled
    """(h b_s . q~_s, |Delta_s|) of the segment from point pa to point pb (both (n,))."""
    l2 = 0.0
    bd = 0.0
    for i in range(pa.shape[0]):
        d = pb[i] - pa[i]
        l2 += d * d
        bd += b[s, i] * d
    ln = np.sqrt(l2)
    if ln == 0.0:
        return 0.0, 0.0
    return hk * bd / np.sqrt(hk * ln), ln


@njit(cache=True)
def knot_sweep(b, w, cum, u, periodic, gap, reach):  # pragma: no cover - compiled
    """One pass over the knots, moving each to the best of SWEEP_POINTS trial positions per
    cell, in the cells within `reach` of the knot's own and between its neighbours, and of its
    mirror image across the nearest cell boundary.

    Gauss-Newton steps cannot carry a knot across a cell where g barely moves (the gradient
    vanishes there) nor across the kink at a cell boundary; this tries the nearby cells,
    scoring the exact cosine.  Returns (knots, cos), cos never
    below the start.
    """
    k = u.shape[0] - 1
    m, n = w.shape
    hk = 1.0 / k
    v = u.copy()
    pos = np.empty((k + 1, n))
    cell = np.empty(k + 1, np.int64)
    positions(w, cum, v, periodic, pos, cell)
    contrib = np.empty(k)
    lens = np.empty(k)
    for s in range(k):
        contrib[s], lens[s] = _segment(b, pos[s], pos[s + 1], s, hk)
    p = contrib.sum()
    total = lens.sum()
    cand_pos = np.empty((2, n))
    two = np.empty(2)
    cells2 = np.empty(2, np.int64)
    first = 0 if periodic else 1
    for j in range(first, k):
        prev_s = j - 1 if j > 0 else k - 1
        left = v[j - 1] if j > 0 else v[k - 1] - m
        right = v[j + 1]
        lo = left + gap
        hi = right - gap
        if hi <= lo:
            continue
        best_f = p / np.sqrt(total) if total > 0 else -1.0
        best_x = v[j]
        here = int(np.floor(v[j]))
        c0 = max(int(np.floor(lo)), here - reach)
        c1 = min(int(np.floor(hi)), here + reach)
        pl = pos[j - 1] if j > 0 else pos[k - 1]
        n_trials = (c1 - c0 + 1) * SWEEP_POINTS
        for t in range(n_trials + 1):
            if t < n_trials:
                x = c0 + (t + 0.5) / SWEEP_POINTS
            else:                                         # the mirror image across the kink
                x = 2.0 * np.round(v[j]) - v[j]
            if x <= lo or x >= hi:
                continue
            two[0] = x
            two[1] = x + m
            positions(w, cum, two, periodic, cand_pos, cells2)
            if j > 0:
                a1, l1 = _segment(b, pl, cand_pos[0], prev_s, hk)
            else:
                a1, l1 = _segment(b, pl, cand_pos[1], prev_s, hk)
            a2, l2 = _segment(b, cand_pos[0], pos[j + 1], j, hk)
            pn = p - contrib[prev_s] - contrib[j] + a1 + a2
            tn = total - lens[prev_s] - lens[j] + l1 + l2
            if tn > 0 and pn / np.sqrt(tn) > best_f + 1e-15:
                best_f = pn / np.sqrt(tn)
                best_x = x
        if best_x != v[j]:
            v[j] = best_x
            if periodic and j == 0:
                v[k] = best_x + m
            two[0] = best_x
            two[1] = best_x + m
            positions(w, cum, two, periodic, cand_pos, cells2)
            pos[j] = cand_pos[0]
            if periodic and j == 0:
                pos[k] = cand_pos[1]
            contrib[prev_s], lens[prev_s] = _segment(b, pos[prev_s], pos[prev_s + 1], prev_s, hk)
            contrib[j], lens[j] = _segment(b, pos[j], pos[j + 1], j, hk)
            p = contrib.sum()
            total = lens.sum()
    return v, (p / np.sqrt(total) if total > 0 else -1.0)


@njit(cache=True)
def _gauss_newton(b, w, cum, u, periodic, iterations, tol, max_move, gap,
                  min_scale):  # pragma: no cover - compiled
    """Gauss-Newton ascent of `warp_objective` from knots u; see `refine`."""
    m = w.shape[0]
    k = u.shape[0] - 1
    step = np.zeros(k + 1)
    trial = np.zeros(k + 1)        # the step at the accepted trial knots, computed with its cos
    f = warp_objective(b, w, cum, u, periodic, True, step, -np.inf)
    scale = 1.0
    for _ in range(iterations):
        big = np.max(np.abs(step))
        limit = scale
        if big > 0.0 and max_move / big < limit:
            limit = max_move / big
        improved = False
        fc = f
        cand = u
        while limit >= min_scale:
            cand = _legal(u + limit * step, m, periodic, gap)
            fc = warp_objective(b, w, cum, cand, periodic, True, trial, f)
            if fc > f:
                improved = True
                break
            limit *= 0.5
        if not improved:
            break
        gain = fc - f
        u = cand
        f = fc
        step, trial = trial, step
        scale = min(1.0, 2.0 * limit)
        if gain <= tol * (1.0 - f):
            break
    return u, f


@njit(cache=True)
def refine(b, w, cum, u, periodic, iterations, tol, max_move, gap, min_scale,
           sweeps, reach):  # pragma: no cover - compiled
    """Gauss-Newton ascent of `warp_objective` over the knots, alternated with up to `sweeps`
    passes of `knot_sweep`; never ends below the start.

    A step is the Gauss-Newton step times a scale (at most 1, each knot moving at most
    max_move cells), halved until the cosine rises; a run stops when the scale would fall
    below min_scale or the gain below tol times what is left, 1 - cos.
    Returns (knots (K+1,), cos).
    """
    m = w.shape[0]
    u = _legal(u, m, periodic, gap)
    u, f = _gauss_newton(b, w, cum, u, periodic, iterations, tol, max_move, gap, min_scale)
    for _ in range(sweeps):
        v, fv = knot_sweep(b, w, cum, u, periodic, gap, reach)
        if fv <= f + tol * (1.0 - f):
            break
        u, f = _gauss_newton(b, w, cum, v, periodic, iterations, tol, max_move, gap,
                             min_scale)
    return u, f
