"""numba kernels of the elastic alignment: the DP over warps, and the refinement of a warp.

DP: dynamic programming over warps on the inner-product matrix of two piecewise-constant SRVs.

The grid has nodes (i, j), 0 <= i <= Mb, 0 <= j <= Mg (i counts cells of b, j cells of g).
A path from (0, 0) to (Mb, Mg) made of moves (di, dj), 1 <= di, dj <= D, gcd(di, dj) = 1,
is a piecewise-linear warp phi.  Along a move the integral of b(t) . g(phi(t)) sqrt(phi'(t))
is exact for piecewise-constant SRVs: it is a fixed weighted sum of entries S[a, c] = b_a . g_c
over the cells (a, c) that the move's segment crosses, weighted by the t-length of the crossing.
Those weights depend only on the move's shape, so they are tabulated once per D.

Refinement: the warp's knots u (K+1,), in cells of g, are moved continuously to raise the
cosine between b and g's cubic spline resampled at u (the curve-level action of ``reparam``),
by Gauss-Newton steps and knot-by-knot cell searches.  The Gauss-Newton step needs only seven
dot products per segment (the gradient and the Gauss-Newton matrix are linear in them), all
taken in the same pass as the cosine.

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
#: numba fastmath flags of the kernels' dot products: reassociation lets LLVM vectorize the
#: reductions over the n coordinates (x0.77 a distance), contraction allows fused multiply-adds.
#: Deterministic on one machine; the last bits may differ between CPUs of different vector width
FAST = {"reassoc", "contract"}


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
def dp_warp_kernel(S, di, dj, start, ca, cc, w):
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


@njit(cache=True, fastmath=FAST)
def inner_matrix(b, gt):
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

@njit(cache=True, fastmath=FAST)
def positions(w, cum, d, u, periodic, pos, cell, der, want_der):
    """Points (minus c_0) of g's cubic spline at knots u (cells of g) into pos (K+1, n), cells
    into cell (K+1,), and with want_der the derivatives d pos / d u into der (K+1, n).

    w: (M, n) cell velocities g |g|; cum: (M+1, n) their cumulative sums (the spline's nodes
    times M); d: (M+1, n) the spline's derivatives at the nodes (per cell, times M; d[M] = d[0]
    when periodic).  On cell c at fraction t the spline is the chord plus the cubic
    t (1-t) ((1-t)(d_c - w_c) - t (d_c+1 - w_c)), which vanishes at t = 0 and 1: integer knots
    give the polyline's vertices bit for bit.
    """
    m, n = w.shape
    for k in range(u.shape[0]):
        lo = np.floor(u[k])
        per = 0.0
        if periodic:
            per = np.floor(lo / m)
            c = int(lo - per * m)
            t = u[k] - lo
        else:
            c = min(int(lo), m - 1)
            t = u[k] - c
        s = t * (1.0 - t)
        for i in range(n):
            wi = w[c, i]
            a = d[c, i] - wi
            b = d[c + 1, i] - wi
            x = (1.0 - t) * a - t * b
            if periodic:
                pos[k, i] = (per * cum[m, i] + cum[c, i] + t * wi + s * x) / m
            else:
                pos[k, i] = (cum[c, i] + t * wi + s * x) / m
            if want_der:
                der[k, i] = (wi + (1.0 - 2.0 * t) * x - s * (a + b)) / m
        cell[k] = c


@njit(cache=True)
def act(q, w, cum, d, u, periodic):
    """SRV (K, n) of g's spline at knots u (K+1,) (cells of g), g = q (M, n) with its
    spline data w, cum, d (see `positions`).  A segment from an integer knot to the next one
    is the cell's chord: sqrt(K/M) q_cell exactly; an empty segment is 0."""
    m, n = w.shape
    k = u.shape[0] - 1
    pos = np.empty((k + 1, n))
    cell = np.empty(k + 1, np.int64)
    positions(w, cum, d, u, periodic, pos, cell, pos[:0], False)
    out = np.zeros((k, n))
    whole = np.sqrt(k / m)
    for s in range(k):
        du = u[s + 1] - u[s]
        if du <= 0.0:
            continue
        if du == 1.0 and u[s] == np.floor(u[s]):
            for i in range(n):
                out[s, i] = whole * q[cell[s], i]
            continue
        l2 = 0.0
        for i in range(n):
            dx = pos[s + 1, i] - pos[s, i]
            l2 += dx * dx
        root = np.sqrt(np.sqrt(l2) * k)
        if root > 0.0:
            for i in range(n):
                out[s, i] = (pos[s + 1, i] - pos[s, i]) * k / root
    return out


@njit(cache=True, fastmath=FAST)
def warp_objective(b, w, cum, d, u, periodic, want_step, step, floor):
    """cos of the angle between unit b (K, n) and g's spline resampled at knots u (K+1,).

    With want_step and a cos above floor (pass -inf for always; a trial step that does not
    beat floor is rejected anyway), also writes into step (K+1,) a Gauss-Newton ascent step:
    the exact gradient of the cosine solved against the tridiagonal (cyclic when periodic)
    Gauss-Newton matrix of 1/2 |q~ - b|^2.  Open curves keep both end knots fixed.
    """
    k, n = b.shape
    pos = np.empty((k + 1, n))
    cell = np.empty(k + 1, np.int64)
    der = np.empty((k + 1, n))
    positions(w, cum, d, u, periodic, pos, cell, der, True)
    hk = 1.0 / k
    lens = np.empty(k)
    # per segment s: b.Delta, and for the step Delta.der_s, Delta.der_s+1, b.der_s, b.der_s+1,
    # der_s.der_s+1; per knot |der|^2 (the step is linear in these sums)
    bdel = np.empty(k)
    sums = np.empty((k, 5))
    sq = np.empty(k + 1)
    p = 0.0
    total = 0.0
    for s in range(k):
        # all seven sums in one loop, with or without the step: the cosine is then bit for bit
        # the same either way (the reductions are vectorized, fastmath)
        l2 = 0.0
        bd = 0.0
        da = 0.0
        db = 0.0
        ba = 0.0
        bb = 0.0
        ab = 0.0
        for i in range(n):
            dx = pos[s + 1, i] - pos[s, i]
            l2 += dx * dx
            bd += b[s, i] * dx
            da += dx * der[s, i]
            db += dx * der[s + 1, i]
            ba += b[s, i] * der[s, i]
            bb += b[s, i] * der[s + 1, i]
            ab += der[s, i] * der[s + 1, i]
        sums[s, 0] = da
        sums[s, 1] = db
        sums[s, 2] = ba
        sums[s, 3] = bb
        sums[s, 4] = ab
        ln = np.sqrt(l2)
        lens[s] = ln
        bdel[s] = bd
        total += ln
        if ln > 0.0:
            p += hk * bd / np.sqrt(hk * ln)
    nrm = np.sqrt(total)
    if nrm == 0.0:
        return -1.0
    f = p / nrm
    if not want_step or f <= floor:
        return f
    for j in range(k + 1):
        acc = 0.0
        for i in range(n):
            acc += der[j, i] * der[j, i]
        sq[j] = acc
    grad = np.zeros(k + 1)
    diag = np.zeros(k + 1)
    off = np.zeros(k)
    for s in range(k):
        # with unit = Delta_s / |Delta_s|, ua = unit.der_s, ub = unit.der_s+1, bu = b_s.unit:
        # dF/dDelta_s = c1 b_s - c2 unit and d q~_s / d u = a_scale (der - ua unit / 2)
        ln = max(lens[s], TINY)
        r = np.sqrt(hk / ln)
        ua = sums[s, 0] / ln
        ub = sums[s, 1] / ln
        bu = bdel[s] / ln
        c1 = r / nrm
        c2 = 0.5 * (c1 * bu + p / (nrm * nrm * nrm))
        a2 = (r / hk) * (r / hk)
        grad[s + 1] += c1 * sums[s, 3] - c2 * ub
        grad[s] -= c1 * sums[s, 2] - c2 * ua
        diag[s + 1] += hk * a2 * (sq[s + 1] - 0.75 * ub * ub)
        diag[s] += hk * a2 * (sq[s] - 0.75 * ua * ua)
        off[s] = -hk * a2 * (sums[s, 4] - 0.75 * ua * ub)
    _tridiagonal_step(grad, diag, off, periodic, step)
    return f


@njit(cache=True)
def _thomas(sub, dia, sup, rhs):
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
def _tridiagonal_step(grad, diag, off, periodic, step):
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
def _legal(u, m, periodic, gap):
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


@njit(cache=True, fastmath=FAST)
def _segment(b, pa, pb, s, hk):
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
def sweep_table(w, cum, d, periodic):
    """g's spline points (M * SWEEP_POINTS, n) at the trial positions of `knot_sweep`:
    row c * SWEEP_POINTS + t is the point at c + (t + 1/2) / SWEEP_POINTS."""
    m, n = w.shape
    x = np.empty(m * SWEEP_POINTS)
    for c in range(m):
        for t in range(SWEEP_POINTS):
            x[c * SWEEP_POINTS + t] = c + (t + 0.5) / SWEEP_POINTS
    table = np.empty((m * SWEEP_POINTS, n))
    cell = np.empty(m * SWEEP_POINTS, np.int64)
    positions(w, cum, d, x, periodic, table, cell, table[:0], False)
    return table


@njit(cache=True, fastmath=FAST)
def knot_sweep(b, w, cum, d, u, periodic, gap, reach, table):
    """One pass over the knots, moving each to the best of SWEEP_POINTS trial positions per
    cell, in the cells within `reach` of the knot's own and between its neighbours, and of its
    mirror image across the nearest cell boundary.  table: the trial points, `sweep_table`.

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
    nothing = np.empty((0, n))
    positions(w, cum, d, v, periodic, pos, cell, nothing, False)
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
            if t < n_trials:                              # a tabulated point
                c = c0 + t // SWEEP_POINTS
                per = 0.0
                if periodic:
                    per = np.floor(c / m)
                    c -= int(per) * m
                row = c * SWEEP_POINTS + t % SWEEP_POINTS
                if per == 0.0 and j > 0:
                    pt = table[row]
                else:
                    for i in range(n):
                        cand_pos[0, i] = table[row, i] + per * cum[m, i] / m
                    if j == 0:                            # knot 0 of a loop is also knot K
                        for i in range(n):
                            cand_pos[1, i] = cand_pos[0, i] + cum[m, i] / m
                    pt = cand_pos[0]
            else:
                two[0] = x
                two[1] = x + m
                npts = 1 if j > 0 else 2
                positions(w, cum, d, two[:npts], periodic, cand_pos[:npts], cells2[:npts],
                          nothing, False)
                pt = cand_pos[0]
            if j > 0:
                a1, l1 = _segment(b, pl, pt, prev_s, hk)
            else:
                a1, l1 = _segment(b, pl, cand_pos[1], prev_s, hk)
            a2, l2 = _segment(b, pt, pos[j + 1], j, hk)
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
            positions(w, cum, d, two, periodic, cand_pos, cells2, nothing, False)
            pos[j] = cand_pos[0]
            if periodic and j == 0:
                pos[k] = cand_pos[1]
            contrib[prev_s], lens[prev_s] = _segment(b, pos[prev_s], pos[prev_s + 1], prev_s, hk)
            contrib[j], lens[j] = _segment(b, pos[j], pos[j + 1], j, hk)
            p = contrib.sum()
            total = lens.sum()
    return v, (p / np.sqrt(total) if total > 0 else -1.0)


@njit(cache=True)
def _gauss_newton(b, w, cum, d, u, periodic, iterations, tol, max_move, gap,
                  min_scale, max_scale):
    """Gauss-Newton ascent of `warp_objective` from knots u; see `refine`."""
    m = w.shape[0]
    k = u.shape[0] - 1
    step = np.zeros(k + 1)
    trial = np.zeros(k + 1)        # the step at the accepted trial knots, computed with its cos
    f = warp_objective(b, w, cum, d, u, periodic, True, step, -np.inf)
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
            fc = warp_objective(b, w, cum, d, cand, periodic, True, trial, f)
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
        scale = min(max_scale, 2.0 * limit)
        if gain <= tol * (1.0 - f):
            break
    return u, f


@njit(cache=True)
def refine(b, w, cum, d, u, periodic, iterations, tol, max_move, gap, min_scale,
           max_scale, sweeps, reach):
    """Gauss-Newton ascent of `warp_objective` over the knots, alternated with up to `sweeps`
    passes of `knot_sweep`; never ends below the start.

    A step is the Gauss-Newton step times a scale (at most max_scale, each knot moving at most
    max_move cells), halved until the cosine rises; a run stops when the scale would fall
    below min_scale or the gain below tol times what is left, 1 - cos.
    Returns (knots (K+1,), cos).
    """
    m = w.shape[0]
    u = _legal(u, m, periodic, gap)
    u, f = _gauss_newton(b, w, cum, d, u, periodic, iterations, tol, max_move, gap, min_scale,
                         max_scale)
    table = sweep_table(w, cum, d, periodic) if sweeps > 0 else w[:0]
    for _ in range(sweeps):
        v, fv = knot_sweep(b, w, cum, d, u, periodic, gap, reach, table)
        if fv <= f + tol * (1.0 - f):
            break
        u, f = _gauss_newton(b, w, cum, d, v, periodic, iterations, tol, max_move, gap,
                             min_scale, max_scale)
    return u, f
