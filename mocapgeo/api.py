"""The Python API: motions in memory or on disk, in and out of the geometry in one call each.

    load(path) -> Motion                     save(motion, path)
    loopify(motion) -> LoopResult            blend(a, b, s) -> BlendResult
    mean(motions) -> MeanResult              distance(a, b) -> float
    distance_matrix(motions) -> DistanceMatrix
    nearest(probe, motions, k=5) -> Neighbours (probe name, names, distances)
    cluster(motions or matrix) -> Clustering

Wherever a motion is asked for, a :class:`~mocapgeo.body.model.Motion` or a path to a motion
file (.bvh; .amc with its .asf beside it, or ``asf=``) will do, mixed freely.  Each function
computes what the command of the same name computes with the same options, bit for bit, and
runs BLAS on one thread while it works (:mod:`mocapgeo.threads` says why), restoring the
caller's setting after.  Options are keyword-only.  Bad input raises
:class:`mocapgeo.MocapError`.
"""

from __future__ import annotations

import functools
import numbers
import os
from collections.abc import Mapping, Sequence

from threadpoolctl import threadpool_limits

from mocapgeo import API, io
from mocapgeo.blending import blend as blending
from mocapgeo.blending.blend import BlendResult
from mocapgeo.blending.mean import MeanResult, mean_motion
from mocapgeo.body.model import Motion, Skeleton
from mocapgeo.body.roles import load_joint_map
from mocapgeo.errors import MocapError
from mocapgeo.io.labels import match_labels, read_labels
from mocapgeo.io.matrix import DistanceMatrix, read_matrix
from mocapgeo.library import cluster as clustering
from mocapgeo.library import distance as dist
from mocapgeo.library.cluster import Clustering
from mocapgeo.library.dataset import CurveSet
from mocapgeo.library.distance import Neighbours
from mocapgeo.library.motion_curves import DEFAULT_SAMPLES
from mocapgeo.loop.loopify import LoopResult
from mocapgeo.loop.loopify import loopify as loop_motion
from mocapgeo.threads import BLAS_THREADS

__all__ = list(API)

#: what the API takes wherever a motion is asked for
MotionLike = Motion | str | os.PathLike
#: the seams :func:`loopify` makes: 'c1' (closure and velocity) or 'c0' (closure only)
SEAMS = ("c1", "c0")
#: extensions :func:`cluster` reads as a distance matrix rather than as motions
MATRIX_EXTENSIONS = (".csv", ".json")


def _single_blas_thread(f):
    """Run ``f`` with the BLAS pools limited to ``BLAS_THREADS`` (restored after)."""
    @functools.wraps(f)
    def limited(*args, **kwargs):
        with threadpool_limits(BLAS_THREADS):
            return f(*args, **kwargs)
    return limited


def _is_path(x) -> bool:
    return isinstance(x, (str, os.PathLike))


def _motion(x: MotionLike, asf) -> Motion:
    """``x`` itself if a Motion, else the motion file at path ``x``."""
    if isinstance(x, Motion):
        return x
    if _is_path(x):
        return io.load(os.fspath(x), asf=asf)
    raise MocapError(f"expected a Motion or a motion file path, got a {type(x).__name__}")


def _inputs(motions, what: str) -> list:
    """A list of the motions or paths in ``motions`` (one Motion or path alone is refused:
    a str would otherwise be read as a sequence of one-letter paths)."""
    if isinstance(motions, Motion) or _is_path(motions):
        raise MocapError(f"{what} takes a sequence of motions or paths, not a single one")
    return [os.fspath(x) if isinstance(x, os.PathLike) else x for x in motions]


def _options(metric, samples, channels, root_weight, heading_weight, route_weight, features):
    return dist.options(metric, samples, channels, root_weight, heading_weight, route_weight,
                        features)


def load(path: MotionLike, *, asf: str | os.PathLike | Skeleton | None = None) -> Motion:
    """Read a motion file.

    Parameters
    ----------
    path : str or os.PathLike
        A .bvh file, or an .amc file (its skeleton: ``asf``, else ``<subject>.asf`` or the only
        .asf beside it).  A Motion is returned as it is.
    asf : str, os.PathLike or Skeleton, optional
        The skeleton of an .amc file.

    Returns
    -------
    Motion
        ``frames`` (F, C) float64 in the file's units (rotations in ``skeleton.angle_unit``,
        positions in its length unit), ``frame_time`` in seconds, ``source`` the path.
    """
    if isinstance(asf, os.PathLike):
        asf = os.fspath(asf)
    return _motion(path, asf)


def save(motion: MotionLike, path: str | os.PathLike, *, fmt: str | None = None,
         asf: str | os.PathLike | None = None) -> None:
    """Write a motion file atomically (a temporary file, then a rename).

    Parameters
    ----------
    motion : Motion, str or os.PathLike
        The motion (a path is read first, so ``save`` also converts).
    path : str or os.PathLike
        Where to write; '-' writes to standard output.
    fmt : {'bvh', 'amc'}, optional
        The format; default: from the extension of ``path``.
    asf : str or os.PathLike, optional
        The skeleton of an .amc ``motion`` path.
    """
    io.save(_motion(motion, asf), os.fspath(path), fmt)


@_single_blas_thread
def loopify(motion: MotionLike, *, start: int | None = None, end: int | None = None,
            cycles: int | None = None, in_place: bool = False, seam: str = "c1",
            asf: str | os.PathLike | None = None) -> LoopResult:
    """A seamless loop of a take: its curve projected onto the closed curves, with a C1 seam.

    Parameters
    ----------
    motion : Motion, str or os.PathLike
        The take (F frames).
    start, end : int, optional
        The loop window in frames: the first frame and the frame the loop returns to
        (exclusive).  Default: found by the window search (poses and velocities agree, whole
        gait cycles).
    cycles : int, optional
        Look for a window of this many gait cycles.
    in_place : bool
        Leave out the root's travel and turn.
    seam : {'c1', 'c0'}
        'c1' also smooths the velocity across the seam; 'c0' closes the curve only.
    asf : str or os.PathLike, optional
        The skeleton of an .amc path.

    Returns
    -------
    LoopResult
        ``motion``: the loop, end - start frames (frame 0 follows the last); ``report``: the
        seam before and after (pose gap in degrees, velocity gap in degrees per second),
        the window, the root's travel per cycle; ``before`` / ``after``: (M + 1, k) rotation
        channels in radians.
    """
    if seam not in SEAMS:
        raise MocapError(f"seam must be one of {', '.join(SEAMS)}, not {seam!r}")
    return loop_motion(_motion(motion, asf), start=start, end=end, cycles=cycles,
                       in_place=in_place, smooth_seam=seam == "c1")


@_single_blas_thread
def blend(a: MotionLike, b: MotionLike, s: float | Sequence[float], *, space: str = "auto",
          method: str = "geodesic", samples: int | None = None, fps: float | None = None,
          skeleton: str | Skeleton | None = None,
          window_a: tuple[int, int] | None = None, window_b: tuple[int, int] | None = None,
          cycles: tuple[int, int] | None = None, fit_feet: bool | None = None,
          joint_map: str | os.PathLike | None = None,
          asf: str | os.PathLike | None = None) -> BlendResult:
    """Blend motion ``a`` into motion ``b`` along a geodesic of animation curves.

    Parameters
    ----------
    a, b : Motion, str or os.PathLike
        The two motions; a ``b`` of another rig is retargeted onto ``a``'s skeleton by body
        roles (docs/bodies.md).
    s : float or sequence of float
        Blend parameter(s): 0 gives ``a``, 1 gives ``b``; one output motion per value.
    space : {'auto', 'open', 'closed', 'shape'}
        'open': slerp on open curves; 'closed': geodesic on closed curves (loops); 'shape':
        ``b`` aligned to ``a`` over start point and warp, then 'closed'; 'auto': 'shape' if
        both takes are cyclic, else 'open'.
    method : {'geodesic', 'linear'}
        'linear' is the baseline: the joint angles mixed linearly at equal normalized time.
    samples : int, optional
        Segments M of the common curve grid (default: ``a``'s clip's frames).
    fps : float, optional
        Output frames per second (default: ``a``'s).
    skeleton : 'a', 'b' or Skeleton, optional
        The skeleton written (default ``a``'s; the same layout).
    window_a, window_b : (int, int), optional
        Frames (start, end) of each input; for closed and shape, end is the frame the loop
        returns to.  Default: the whole take, or the cycle found.
    cycles : (int, int), optional
        Gait cycles per loop of ``a`` and ``b`` (closed and shape; default: matched).
    fit_feet : bool, optional
        Fit the blended root path so that feet on the ground do not slide (default: yes,
        except for the 'linear' method).
    joint_map : str or os.PathLike, optional
        A ``joint<TAB>role`` TSV naming joints of either rig that the role finder does not
        know (``--joint-map``).
    asf : str or os.PathLike, optional
        The skeleton of .amc paths.

    Returns
    -------
    BlendResult
        ``motions``: one Motion per s, its duration interpolated between the inputs' (frame
        time 1 / ``fps``); ``report``: the clips, the geometry, the geodesic's length and per
        blend its frames, duration (seconds) and distance from ``a``.
    """
    ma, mb = _motion(a, asf), _motion(b, asf)
    s_values = [s] if isinstance(s, numbers.Real) else list(s)
    chosen = blending.auto_space([ma, mb]) if space == "auto" else space
    if skeleton == "b":
        skeleton = mb.skeleton
    elif skeleton in (None, "a"):
        skeleton = ma.skeleton
    return blending.blend(ma, mb, s_values, space=chosen, method=method, samples=samples,
                          frame_time=None if fps is None else 1.0 / fps, skeleton=skeleton,
                          windows=(window_a, window_b), fit_feet=fit_feet, cycles=cycles,
                          joint_map=load_joint_map(joint_map))


@_single_blas_thread
def mean(motions: Sequence[MotionLike], *, weights: Sequence[float] | None = None,
         space: str = "auto", samples: int | None = None, fps: float | None = None,
         fit_feet: bool | None = None, method: str = "karcher",
         joint_map: str | os.PathLike | None = None,
         asf: str | os.PathLike | None = None) -> MeanResult:
    """The weighted Karcher mean of several motions (e.g. a typical walk).

    Parameters
    ----------
    motions : sequence of Motion, str or os.PathLike
        N motions; those of other rigs than the first are retargeted onto its skeleton by
        body roles.
    weights : sequence of float, optional
        N weights, at least 0 (default: equal).
    space : {'auto', 'open', 'closed', 'shape'}
        As for :func:`blend`; 'auto': 'shape' if every take is cyclic, else 'open'.
    samples : int, optional
        Segments M of the common curve grid (default: the first clip's frames).
    fps : float, optional
        Output frames per second (default: the first motion's).
    fit_feet : bool, optional
        Fit the mean's root path to the feet (default: yes, except for the 'linear' method).
    method : {'karcher', 'linear'}
        'linear' is the baseline: the weighted average of the curves at the aligned times.
    joint_map : str or os.PathLike, optional
        As for :func:`blend`.
    asf : str or os.PathLike, optional
        The skeleton of .amc paths.

    Returns
    -------
    MeanResult
        ``motion``: the mean; ``report``: iterations, convergence, gradient, costs, and the
        mean's distance to each input.
    """
    ms = [_motion(m, asf) for m in _inputs(motions, "mean")]
    if weights is not None and len(weights) != len(ms):
        raise MocapError(f"{len(weights)} weights for {len(ms)} motions")
    chosen = blending.auto_space(ms) if space == "auto" else space
    return mean_motion(ms, list(weights) if weights else None, space=chosen, samples=samples,
                       frame_time=None if fps is None else 1.0 / fps,
                       fit_feet=(method != "linear") if fit_feet is None else fit_feet,
                       method=method, joint_map=load_joint_map(joint_map))


_DISTANCE_OPTIONS = """
    metric : {'shape', 'closed', 'open', 'l2'}
        'shape': motion space (closed curves, optimal over start point and warp); 'closed':
        geodesic on the closed curves; 'open': arc on the sphere of SRVs; 'l2': the linear
        baseline on the joints' Euler angles.
    samples : int
        Segments M of the curves on the rescaled time [0, 1].
    channels : {'joints', 'rotations'}, optional
        The joints' rotations, or the root's rotation too (default: 'joints').
    root_weight : float
        Factor on the root's rotation columns (with 'rotations').
    heading_weight, route_weight : float, optional
        Weights of the heading column and of the route term (default: the metric's).
    features : {'rotvec', 'euler'}, optional
        The joints as rotation vectors or as their Euler channels (default: the metric's).
    asf : str or os.PathLike, optional
        The skeleton of .amc paths (default: the .asf beside each)."""


def _documented(f):
    f.__doc__ = f.__doc__.replace("    {options}", _DISTANCE_OPTIONS.strip("\n"))
    return f


@_documented
@_single_blas_thread
def distance(a: MotionLike, b: MotionLike, *, metric: str = dist.DEFAULT_METRIC,
             samples: int = DEFAULT_SAMPLES, channels: str | None = None,
             root_weight: float = 1.0, heading_weight: float | None = None,
             route_weight: float | None = None, features: str | None = None,
             asf: str | os.PathLike | None = None) -> float:
    """The distance of two motions, the entry of ``mocapgeo distance``'s matrix.

    Parameters
    ----------
    a, b : Motion, str or os.PathLike
        Two motions with the same joints and channels.
    {options}

    Returns
    -------
    float
        The distance, symmetric: sqrt(d^2 + (route_weight d_route)^2), d the metric's
        (radians: an arc on the unit sphere of SRVs, or for 'l2' the L2 norm of the joint
        angles over the rescaled time) and d_route the elastic distance of the two paths on
        the ground (in sqrt(skeleton heights)).
    """
    opts = _options(metric, samples, channels, root_weight, heading_weight, route_weight,
                    features)
    asf = None if asf is None else os.fspath(asf)
    sets = [dist.gather([os.fspath(x) if _is_path(x) else x], opts.curve, asf=asf)
            for x in (a, b)]
    cs = CurveSet.concat(sets)
    failures = []
    [d] = dist.compute_pairs(cs, [(0, 1)], opts,
                             on_failure=lambda i, j, msg: failures.append(msg))
    if failures:
        raise MocapError(f"{cs.paths[0]} x {cs.paths[1]}: {failures[0]}")
    return float(d)


@_documented
@_single_blas_thread
def distance_matrix(motions: Sequence[MotionLike], *, metric: str = dist.DEFAULT_METRIC,
                    samples: int = DEFAULT_SAMPLES, channels: str | None = None,
                    root_weight: float = 1.0, heading_weight: float | None = None,
                    route_weight: float | None = None, features: str | None = None,
                    jobs: int = 1, cache: str | os.PathLike | None = None,
                    asf: str | os.PathLike | None = None) -> DistanceMatrix:
    """The distances of all pairs of motions, as ``mocapgeo distance`` writes them.

    Parameters
    ----------
    motions : sequence of Motion, str or os.PathLike
        N motions (also .npz indexes from ``mocapgeo index``); sorted by name (a Motion is
        named after the stem of its ``source``), the names must be unique.
    {options}
    jobs : int
        Worker processes.
    cache : str or os.PathLike, optional
        A folder keeping finished pairs; a rerun computes only new ones.

    Returns
    -------
    DistanceMatrix
        ``names`` (N,), ``matrix`` (N, N) float64, symmetric with a zero diagonal (units as
        :func:`distance`), ``metric``, ``options``, ``sha256`` (N,) content digests.
    """
    opts = _options(metric, samples, channels, root_weight, heading_weight, route_weight,
                    features)
    return dist.distance_matrix(_inputs(motions, "distance_matrix"), opts, jobs=jobs,
                                cache=None if cache is None else os.fspath(cache),
                                asf=None if asf is None else os.fspath(asf))


@_documented
@_single_blas_thread
def nearest(probe: MotionLike, motions: Sequence[MotionLike], *, k: int = 5,
            metric: str = dist.DEFAULT_METRIC, samples: int = DEFAULT_SAMPLES,
            channels: str | None = None, root_weight: float = 1.0,
            heading_weight: float | None = None, route_weight: float | None = None,
            features: str | None = None, jobs: int = 1,
            cache: str | os.PathLike | None = None, asf: str | os.PathLike | None = None
            ) -> Neighbours:
    """The ``k`` motions nearest to ``probe``, without the whole matrix.

    Parameters
    ----------
    probe : Motion, str or os.PathLike
        The motion to find neighbours of.
    motions : sequence of Motion, str or os.PathLike
        The database (also .npz indexes); entries with the probe's own content are left out.
    k : int
        How many neighbours.
    {options}
    jobs : int
        Worker processes.
    cache : str or os.PathLike, optional
        A folder keeping finished pairs.

    Returns
    -------
    Neighbours
        ``.probe``: the probe's name; ``.names``: the k names (a tuple); ``.distances``: their
        (k,) distances (units as :func:`distance`), nearest first (ties by name).
    """
    opts = _options(metric, samples, channels, root_weight, heading_weight, route_weight,
                    features)
    if not (isinstance(probe, Motion) or _is_path(probe)):
        raise MocapError(f"expected a Motion or a motion file path as the probe, got a "
                         f"{type(probe).__name__}")
    return dist.nearest(os.fspath(probe) if _is_path(probe) else probe,
                        _inputs(motions, "nearest"), k, opts, jobs=jobs,
                        cache=None if cache is None else os.fspath(cache),
                        asf=None if asf is None else os.fspath(asf))


@_documented
@_single_blas_thread
def cluster(inputs: DistanceMatrix | str | os.PathLike | Sequence[MotionLike], *,
            method: str = "average", k: int | None = None, threshold: float | None = None,
            labels: Mapping[str, str] | str | os.PathLike | None = None,
            metric: str = dist.DEFAULT_METRIC, samples: int = DEFAULT_SAMPLES,
            channels: str | None = None, root_weight: float = 1.0,
            heading_weight: float | None = None, route_weight: float | None = None,
            features: str | None = None, jobs: int = 1, cache: str | os.PathLike | None = None,
            asf: str | os.PathLike | None = None) -> Clustering:
    """Hierarchical clustering of motions, or of a distance matrix.

    Parameters
    ----------
    inputs : DistanceMatrix, str, os.PathLike or sequence of Motion, str or os.PathLike
        A DistanceMatrix, the path of one (.csv or .json from ``mocapgeo distance``), or the
        motions (their :func:`distance_matrix` with the options below).
    method : {'average', 'complete', 'single', 'ward'}
        The linkage.
    k : int, optional
        Cut the tree into k clusters.
    threshold : float, optional
        Cut the tree at this height (distance units); give k or threshold, not both.  With
        neither: as many clusters as labels, else the widest gap in the merge heights.
    labels : mapping of name to label, or str or os.PathLike, optional
        True labels (or a TSV file ``name<TAB>label``): the clusters are then scored.
    {options}
    jobs : int
        Worker processes for the matrix.
    cache : str or os.PathLike, optional
        A folder keeping finished pairs.

    Returns
    -------
    Clustering
        ``names`` (N,), ``clusters`` (N,) numbers 1..k, ``Z`` (N - 1, 4) scipy linkage,
        ``cophenetic`` correlation, ``scores`` (ARI, NMI, purity, 1-NN accuracy) with labels.
    """
    if isinstance(inputs, DistanceMatrix):
        dm, source = inputs, None
    elif _is_path(inputs) and os.path.splitext(os.fspath(inputs))[1].lower() in MATRIX_EXTENSIONS:
        source = os.fspath(inputs)
        dm = read_matrix(source)
    else:
        dm = distance_matrix(inputs, metric=metric, samples=samples, channels=channels,
                             root_weight=root_weight, heading_weight=heading_weight,
                             route_weight=route_weight, features=features, jobs=jobs,
                             cache=cache, asf=asf)
        source = None
    label_list = None
    if labels is not None:
        where = None
        if _is_path(labels):
            where = os.fspath(labels)
            labels = read_labels(io.read_text(where), where)
        label_list = match_labels(dm.names, labels, where)
    try:
        return clustering.cluster_matrix(dm.matrix, dm.names, method, k=k, threshold=threshold,
                                         labels=label_list)
    except ValueError as e:
        raise MocapError(str(e), source) from None
