"""The weighted Karcher mean of several motions (the paper's "future work", Sec. 4.2).

Each input becomes a clip as for a blend (:func:`mocapgeo.blending.blend.cut_clips` rules: whole
takes for ``open``; for ``closed`` and ``shape`` a C1 loop of one cycle of the first take and
of one or two cycles of each other take, whichever is nearer to the first), all on the first
clip's grid.  As in a blend, each curve is split into its movement (Gaussian low-pass of
``BlendOptions.detail_smoothing_s``) and its detail (:func:`mocapgeo.blending.blend.split_detail` says
why): the geometry sees the movements only.  The mean movement is the core's
:func:`mocapgeo.manifold.mean.karcher_mean` (open, closed) or
:func:`~mocapgeo.manifold.mean.aligned_mean` (shape: alternating alignment and averaging).
Back to a motion: the weighted mean length and start point invert the mean SRV, and the
weighted mean of the inputs' details is added, each input read at its aligned times; the
duration is the weighted mean duration.  In shape space each input is aligned to the mean
as a blend aligns B to A (start point and smoothed warp, ``blend.smooth_alignment``; in every
round of the mean too, so the mean averages curves without the DP warp's speed jumps), its
detail and root path are read at its aligned times, and the mean plays at the weighted mean
of the inputs' clocks (as a blend does for two).  ``linear`` (the baseline) averages the
curves themselves at the same aligned times and clock.  Settings: a
:class:`~mocapgeo.blending.blend.BlendOptions` (:data:`MEAN_OPTIONS` by default).
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace

import numpy as np

from mocapgeo.blending import blend as bl
from mocapgeo.blending import rootblend
from mocapgeo.body.model import Motion
from mocapgeo.body.roles import JointMap
from mocapgeo.errors import MocapError
from mocapgeo.manifold import closed as closed_curves
from mocapgeo.manifold import curves, reparam
from mocapgeo.manifold import mean as km

#: a blend's settings, but (cycles of the first take, cycles of another) tried when
#: matching cycle counts: one cycle of the first take, one or two of each other
MEAN_OPTIONS = replace(bl.BlendOptions(), cycle_pairs=((1, 1), (1, 2)))
#: the mean of the movements on the manifold, or the baseline: the weighted average of the
#: curves at the same aligned times and clock
METHODS = ("karcher", "linear")


@dataclass(frozen=True)
class MeanReport:
    """How a mean was made and how it converged.

    space, samples: the space and the curve segments M; inputs: the sources; weights: (N,)
    normalized; cuts: per input, the loop window, cycles and repeats (empty for open clips);
    method: one of :data:`METHODS`; detail_smoothing_s: the movement/detail split used
    (seconds); iterations, converged, gradient, costs: the Karcher iteration (costs: the
    weighted sum of squared distances, radians^2, per iteration); distances: (N,) of the
    mean to the inputs' movements (radians); frames, duration (seconds): the output; root:
    for a loop, the per-cycle drift (:func:`~mocapgeo.blending.blend.cycle_report`).
    """

    space: str
    samples: int
    inputs: list
    weights: list[float]
    cuts: list[dict]
    method: str
    detail_smoothing_s: float
    iterations: int
    converged: bool
    gradient: float
    costs: list[float]
    distances: list[float]
    frames: int
    duration: float
    root: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        """JSON-ready dict: the fields in order, ``root``'s items at the top level."""
        out = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "root"}
        out.update(self.root)
        return out


@dataclass(frozen=True, eq=False)
class MeanResult:
    """The mean motion and its :class:`MeanReport`."""

    motion: Motion
    report: MeanReport


def _weights(weights, n: int) -> np.ndarray:
    w = np.ones(n) if weights is None else np.asarray(weights, dtype=np.float64)
    if w.shape != (n,):
        raise MocapError(f"{len(w)} weights for {n} motions: give one weight per motion")
    if not np.all(np.isfinite(w)) or np.any(w < 0) or w.sum() <= 0:
        raise MocapError("weights must be non-negative numbers, not all zero")
    return w / w.sum()


def clips_for(motions: list[Motion], space: str, *, joint_map: JointMap | None = None,
              options: bl.BlendOptions = MEAN_OPTIONS) -> tuple[list[bl.Clip], list[dict]]:
    """One clip per motion (see the module docstring), and how each was cut; motions of
    other rigs than the first are retargeted onto its skeleton (``joint_map``: joints named
    by role)."""
    clips, cuts = [], []
    cache: dict = {}
    for i, mo in enumerate(motions):
        mo = bl.conform(motions[0], mo, joint_map)
        if space == "open":
            clips.append(bl.make_clip(mo, options=options))
            cuts.append({})
            continue
        # one cycle of the first take; each other take as many cycles as match it best
        cyc = (bl.find_cycle(mo) if i == 0 else
               bl.matched_cycles(motions[0], mo, cache=cache, options=options)[1])
        if cyc is None:
            raise MocapError(f"no gait cycle found, so no loop to average in {space!r} space "
                             "(average in space 'open')", mo.source or None)
        clips.append(bl.make_clip(cyc.loop, 0, cyc.n_frames, closed=True, options=options))
        cuts.append({"window": [int(cyc.window.start), int(cyc.window.end)],
                     "cycles": cyc.cycles, "repeats": cyc.repeats})
    if len({c.root is None for c in clips}) > 1:
        raise MocapError("cannot average: some roots lack 3 rotation and 3 position channels")
    return clips, cuts


def mean_motion(motions: list[Motion], weights=None, *, space: str = "open",
                samples: int | None = None, frame_time: float | None = None,
                fit_feet: bool = True, method: str = "karcher",
                joint_map: JointMap | None = None, options: bl.BlendOptions = MEAN_OPTIONS
                ) -> MeanResult:
    """Weighted Karcher mean of ``motions`` in ``space`` ('open', 'closed', 'shape').

    weights: (N,) non-negative (default equal); samples: segments M of the common grid
    (default: the first clip's own); frame_time: seconds per output frame (default: the
    first input's); fit_feet: correct the root path so feet on the ground do not slide (as
    for blends); method: 'karcher', or 'linear', the baseline: the weighted average of the
    curves (joint angles, tilt, height) at the aligned times the geodesic mean finds, with
    the same clock; options: the settings (``detail_smoothing_s`` = 0: the geometry on the
    raw curves, no detail split); joint_map: joints named by role, for retargeting inputs of
    other rigs onto the first's skeleton.  The report's distances are those of the mean to
    the inputs' movements.
    """
    if space not in bl.SPACES:
        raise ValueError(f"space must be one of {bl.SPACES}, not {space!r}")
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, not {method!r}")
    linear = method == "linear"
    if not motions:
        raise MocapError("no motions to average")
    w = _weights(weights, len(motions))
    clips, cuts = clips_for(motions, space, joint_map=joint_map, options=options)
    ref = clips[0]
    closed = ref.closed
    m = samples or (ref.n_frames if closed else ref.n_frames - 1)
    c0 = bl.resample_clip(ref, m)
    n_angles = c0.shape[1] - (1 if ref.root is not None else 0)
    cs = [c0] + [bl.match_turns(bl.resample_clip(c, m), c0, n_angles) for c in clips[1:]]
    smoothing = options.detail_smoothing_s
    parts = [bl.split_detail(c, closed, smoothing * m / clip.duration)
             for c, clip in zip(cs, clips)]
    srvs = [bl.clip_srv(smooth, closed, clip) for (smooth, _), clip in zip(parts, clips)]
    qs = np.stack([s.q for s in srvs])
    if closed:
        qs = closed_curves.project(qs)
    if space == "shape":
        res = km.aligned_mean(qs, w, closed=True,
                              align=lambda mu, q: _aligned_q(mu, q, options))
    else:
        res = km.karcher_mean(qs, w, closed=closed)
    mu = res.mean
    shifts = np.zeros(len(clips))
    phis = [reparam.identity(m)] * len(clips)
    if space == "shape":
        for i, q in enumerate(qs):
            phis[i], shifts[i], _ = bl.smooth_alignment(mu, q, options=options)
    grid = np.linspace(0.0, 1.0, m + 1)

    def aligned(c, phi, sh):
        """Curve c (on the grid) read at the aligned times of the mean's samples."""
        if space != "shape":
            return c
        return curves.evaluate(c, sh + phi[:-1], True, bl.RESAMPLE_KIND)

    if linear:
        curve = sum(wi * aligned(c, phi, sh) for wi, c, phi, sh in zip(w, cs, phis, shifts))
    else:
        starts = [curves.evaluate(smooth, [sh], closed, bl.RESAMPLE_KIND)[0] if closed
                  else smooth[0] for (smooth, _), sh in zip(parts, shifts)]
        length = float(sum(wi * s.length for wi, s in zip(w, srvs)))
        start = sum(wi * st for wi, st in zip(w, starts))
        curve = curves.SRVCurve(mu, length, start, closed).curve()
        if smoothing > 0:
            curve = curve + sum(wi * aligned(d, phi, sh)
                                for wi, (_, d), phi, sh in zip(w, parts, phis, shifts))
    duration = float(sum(wi * c.duration for wi, c in zip(w, clips)))
    ft = ref.motion.frame_time if frame_time is None else float(frame_time)
    n = bl.output_frames(duration, ft, closed)
    tau = curves.sample_times(n, closed) if n > 1 else np.zeros(1)
    clock = sum(wi * phi for wi, phi in zip(w, phis))
    u = tau if space != "shape" else np.interp(tau, clock, grid)
    times = [_clip_time(phi, sh) for phi, sh in zip(phis, shifts)]
    motion, root = bl.assemble(curve, u, clips, w, times, ft, ref.motion.skeleton, "mean")
    if fit_feet and ref.root is not None:
        # as for a blend: fade the fit out as the mean nears a single input
        strength = float(np.clip((1.0 - w.max()) / options.fit_ramp, 0.0, 1.0))
        motion = rootblend.fit_to_feet(motion, strength)
    dists = [float(d) for d in res.distances]
    report = MeanReport(space, m, [c.motion.source for c in clips], [float(x) for x in w],
                        cuts, method, smoothing, int(res.iterations), bool(res.converged),
                        float(res.gradient), [float(c) for c in res.costs], dists, n, duration,
                        root)
    return MeanResult(motion, report)


def _aligned_q(mu: np.ndarray, q: np.ndarray, options: bl.BlendOptions) -> np.ndarray:
    """q reparametrized by ``blend.smooth_alignment`` onto mu, unit and closed: the Karcher
    mean averages smoothly warped curves (the raw DP warp's kinks would be speed jumps)."""
    phi, sh, _ = bl.smooth_alignment(mu, q, options=options)
    return closed_curves.project(reparam.warp(q, phi, closed=True, shift=sh))


def _clip_time(phi: np.ndarray, shift: float):
    grid = np.linspace(0.0, 1.0, len(phi))
    return lambda u: shift + np.interp(u, grid, phi)
