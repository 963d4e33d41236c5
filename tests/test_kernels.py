"""The compiled kernels compute what their Python source says.

:func:`workload` runs the alignment (dynamic programming, spline refinement, knot sweeps), the
closed-curve projection, path-straightening and the Karcher mean on small curves.  The test
runs it here and in a second interpreter with the other ``NUMBA_DISABLE_JIT`` setting, and the
two must agree.  With ``NUMBA_DISABLE_JIT=1`` in this process the kernels run as Python, so a
coverage run counts their lines (``make coverage``).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np

from mocapgeo.manifold import closed as closed_curves
from mocapgeo.manifold import geodesic, mean, reparam
from mocapgeo.manifold.curves import srv, unit_and_length

#: relative agreement of the two runs (the kernels use fastmath: sums may be reordered)
RTOL = 1e-7
#: the aligned mean repeats align-and-average, so a rounding that flips one near-tie of the
#: dynamic programming in one round moves the rounds after it a little: its distances to the
#: inputs are compared
RTOL_ITERATED = 1e-3
#: segments and channels of the test curves
M, N = 24, 3


def _curves(seed: int, closed: bool) -> tuple[np.ndarray, np.ndarray]:
    """Two unit SRVs (M, N): a smooth loop and a warped, shifted, perturbed copy of it."""
    rng = np.random.default_rng(seed)
    t = np.arange(M + (0 if closed else 1)) / M
    coef = rng.standard_normal((3, N))

    def curve(tt):
        return np.stack([np.sin(2 * np.pi * (k + 1) * tt[:, None] + coef[k]) / (k + 1)
                         for k in range(3)]).sum(axis=0)
    warped = t + 0.08 * np.sin(2 * np.pi * t) / (2 * np.pi) + (0.1 if closed else 0.0)
    a = curve(t) + 0.3 * t[:, None] * (not closed)
    b = curve(warped) + 0.3 * t[:, None] * (not closed) + 0.01 * rng.standard_normal(a.shape)
    return (unit_and_length(srv(a, closed=closed))[0], unit_and_length(srv(b, closed=closed))[0])


def workload() -> dict:
    """Numbers that depend on every kernel, as plain lists."""
    out = {}
    for closed in (False, True):
        qa, qb = _curves(3, closed)
        al = reparam.align(qa, qb, closed=closed)
        out[f"align_{closed}"] = [al.distance, al.shift, *al.phi]
        pa, pb = reparam.prepare(qa, closed=closed), reparam.prepare(qb, closed=closed)
        out[f"pair_{closed}"] = [reparam.pair_distance(pa, pb),
                                 reparam.pair_distance(pa, pb, geodesic=True)]
        out[f"dp_{closed}"] = np.asarray(reparam.dp_warp(qa, qb)).ravel().tolist()
    qa, qb = _curves(5, True)
    pa, pb = closed_curves.project(qa), closed_curves.project(qb)
    out["project"] = pa.ravel().tolist()
    geo = geodesic.path_straighten(pa, pb, closed=True, k=6)
    out["geodesic"] = [geo.length, *geo.energies]
    km = mean.karcher_mean(np.stack([pa, pb, closed_curves.project(_curves(7, True)[0])]),
                           closed=True)
    out["mean"] = km.mean.ravel().tolist()
    am = mean.aligned_mean(np.stack([_curves(s, False)[k] for s, k in ((3, 0), (3, 1), (9, 0))]))
    out["aligned_mean"] = am.distances.tolist()
    return out


def _as_floats(d: dict) -> dict:
    return {k: np.asarray(v, dtype=np.float64) for k, v in d.items()}


def test_compiled_and_python_kernels_agree():
    here = _as_floats(workload())
    other_jit = "0" if os.environ.get("NUMBA_DISABLE_JIT") == "1" else "1"
    env = dict(os.environ, NUMBA_DISABLE_JIT=other_jit)
    code = ("import json, sys; sys.path.insert(0, 'tests'); import test_kernels as t; "
            "print(json.dumps(t.workload()))")
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    r = subprocess.run([sys.executable, "-c", code], cwd=root, env=env, capture_output=True,
                       text=True, check=False, timeout=1800)
    assert r.returncode == 0, r.stderr
    there = _as_floats(json.loads(r.stdout))
    assert here.keys() == there.keys()
    for k in here:
        tol = RTOL_ITERATED if k == "aligned_mean" else RTOL
        np.testing.assert_allclose(here[k], there[k], rtol=tol, atol=tol, err_msg=k)
