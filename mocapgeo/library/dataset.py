"""A set of motions as curves: load, make each one's curve, per-metric data, the index file.

    CurveSet                                 names, file sha256s, content keys, curves (N, M+1, n)
    load_set(paths, options, ...) -> CurveSet
    metric_data(curves, metric, route_weight) -> (N, ...) or Routed
    Preparation(metric, route_weight).of(cs) the same of a CurveSet, each curve prepared once
    motion_set(motions, options) -> CurveSet  the same of Motions in memory
                                             per-metric arrays that the pair functions read
    save_index(cs, path) / load_index(path)  the ``mocapgeo index`` file (.npz, no pickle)

Each motion's curve is :func:`mocapgeo.library.motion_curves.motion_curve` of its
:class:`~mocapgeo.library.motion_curves.CurveOptions` (part of every cache key).  The route
columns are compared apart from the rest (:func:`metric_data`, :class:`Routed`): the distance
of two motions is sqrt(d(rest)^2 + (route_weight * d_route)^2), d_route the L2 distance of the
routes' SRVs (the elastic distance of the two paths, translation removed, no warp).  So where
a take starts, which way it faces and how tall the actor is do not matter, and the route does
not share the unit normalisation of the joint curves (which would trade the gait for the path).
"""

from __future__ import annotations

import hashlib
import io
import os
import zipfile
import zlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np

from mocapgeo import __version__
from mocapgeo.errors import MocapError
from mocapgeo.io import find_asf, load, load_skeleton, open_input
from mocapgeo.io.atomic import write_bytes
from mocapgeo.io.npz import open_npz
from mocapgeo.library.motion_curves import ROUTE_DIMS, CurveOptions, motion_curve
from mocapgeo.manifold import closed as closed_curves
from mocapgeo.manifold import curves as mc
from mocapgeo.manifold import reparam
from mocapgeo.manifold.curves import srv

#: largest closure residual |G(q)| accepted after projecting onto C^c
CLOSURE_TOL = 1e-8
#: tag and layout version of the index file; bump when its arrays change meaning
INDEX_TAG = "mocapgeo-index-4"
#: bytes read at a time when hashing a file
HASH_CHUNK = 1 << 20


@dataclass(frozen=True, eq=False)
class CurveSet:
    """N prepared motions, in the order of ``names``.

    names: unique display names (file stems, or relative paths when stems clash);
    paths: the files; sha256: hex digest of each file's bytes;
    keys: content key of each curve (file + skeleton digests + curve options), used by caches;
    curves: (N, M+1, n) float64 radians, read-only; options: the CurveOptions used;
    layouts: each curve's :func:`layout_key` ('' for the rig-free 'bones' features, which
    compare across skeletons; empty tuple: all '').
    """

    names: tuple[str, ...]
    paths: tuple[str, ...]
    sha256: tuple[str, ...]
    keys: tuple[str, ...]
    curves: np.ndarray
    options: CurveOptions
    layouts: tuple[str, ...] = ()

    def __post_init__(self):
        c = np.array(self.curves, dtype=np.float64, copy=True)
        n = len(self.names)
        if c.ndim != 3 or c.shape[0] != n:
            raise ValueError(f"curves must be ({n}, M+1, n), got {c.shape}")
        if not self.layouts:
            object.__setattr__(self, "layouts", ("",) * n)
        for f in ("names", "paths", "sha256", "keys", "layouts"):
            if len(getattr(self, f)) != n:
                raise ValueError(f"{f} must hold {n} entries")
            object.__setattr__(self, f, tuple(str(x) for x in getattr(self, f)))
        c.setflags(write=False)
        object.__setattr__(self, "curves", c)

    def __len__(self) -> int:
        return len(self.names)

    def subset(self, idx: Sequence[int]) -> CurveSet:
        """The entries at ``idx`` (in that order)."""
        idx = [int(i) for i in idx]
        return CurveSet(tuple(self.names[i] for i in idx), tuple(self.paths[i] for i in idx),
                        tuple(self.sha256[i] for i in idx), tuple(self.keys[i] for i in idx),
                        self.curves[idx] if idx else self.curves[:0], self.options,
                        tuple(self.layouts[i] for i in idx))

    @staticmethod
    def concat(sets: Sequence[CurveSet]) -> CurveSet:
        """One set of the entries of ``sets`` in order (same options and dimension).

        MixedLayouts if their skeleton-specific curves come from different skeleton layouts."""
        sets = [s for s in sets if len(s)]
        if not sets:
            raise ValueError("no curves")
        first = sets[0]
        kinds = {k for s in sets for k in s.layouts}
        if len(kinds) > 1:
            raise MixedLayouts(f"{first.paths[0]} and the other inputs have different skeletons")
        for s in sets[1:]:
            if s.options != first.options or s.curves.shape[1:] != first.curves.shape[1:]:
                raise MocapError(f"{s.paths[0]}: its curves ({s.curves.shape[2]} channels,"
                                 f" {s.options}) do not match {first.paths[0]}'s"
                                 f" ({first.curves.shape[2]} channels, {first.options})")
        return CurveSet(sum((s.names for s in sets), ()), sum((s.paths for s in sets), ()),
                        sum((s.sha256 for s in sets), ()), sum((s.keys for s in sets), ()),
                        np.concatenate([s.curves for s in sets]), first.options,
                        sum((s.layouts for s in sets), ()))


class MixedLayouts(MocapError):
    """Skeleton-specific curves (Euler channels, rotation vectors) of different skeletons met."""


#: the features that compare motions of different skeletons
RIG_FREE = "bones"


def layout_key(skeleton) -> str:
    """Hex digest of a skeleton's layout (joint names, parents, Euler orders, channels): two
    skeletons have the same key iff :meth:`Skeleton.same_layout` holds."""
    text = repr((skeleton.names, [j.parent for j in skeleton.joints],
                 [j.euler for j in skeleton.joints],
                 [(c.joint, c.kind, c.axis) for c in skeleton.channels]))
    return hashlib.sha256(text.encode()).hexdigest()


def rig_free(options: CurveOptions) -> CurveOptions:
    """``options`` with the rig-free features, as a set mixing skeletons is compared."""
    return replace(options, features=RIG_FREE)


# -- hashing -----------------------------------------------------------------------------------

def file_sha256(path: str) -> str:
    """Hex sha256 of the file's bytes."""
    h = hashlib.sha256()
    try:
        with open_input(path) as fh:
            for chunk in iter(lambda: fh.read(HASH_CHUNK), b""):
                h.update(chunk)
    except OSError as e:
        raise MocapError(e.strerror or str(e), path) from None
    return h.hexdigest()


def motion_sha256(motion) -> str:
    """Hex sha256 of a Motion's content: its skeleton (joints, offsets, axes, Euler orders,
    channels, angle unit), frame time and frames; the name and ``source`` are left out.

    The digest of a motion in memory, as :func:`file_sha256` is of a file: two motions with
    the same content share it.
    """
    h = hashlib.sha256()
    sk = motion.skeleton
    h.update(f"{sk.angle_unit}|{sk.source_format}|{motion.frame_time!r}|".encode())
    for j in sk.joints:
        h.update(f"{j.name}|{j.parent}|{j.channels}|{j.euler}|".encode())
        h.update(np.ascontiguousarray(j.offset, dtype="<f8").tobytes())
        h.update(np.ascontiguousarray(j.axis, dtype="<f8").tobytes())
        end = b"-" if j.end_site is None else np.ascontiguousarray(j.end_site, "<f8").tobytes()
        h.update(end)
    h.update("|".join(f"{c.joint}{c.kind}{c.axis}" for c in sk.channels).encode())
    h.update(f"|{motion.frames.shape}|".encode())
    h.update(np.ascontiguousarray(motion.frames, dtype="<f8").tobytes())
    return h.hexdigest()


def content_key(file_sha: str, skeleton_sha: str, options: CurveOptions) -> str:
    """The key of one curve: what it was made from and how (hex sha256, 64 characters)."""
    text = (f"{file_sha}|{skeleton_sha}|{options.samples}|{options.channels}|"
            f"{options.root_weight!r}|{options.heading_weight!r}|{options.route_weight!r}|"
            f"{options.features}|{options.joint_map!r}|{options.smooth!r}|{__version__}")
    return hashlib.sha256(text.encode()).hexdigest()


def _skeleton_file(path: str, asf: str | None) -> str | None:
    """The ASF file an AMC is read with (None for BVH)."""
    if not path.lower().endswith(".amc"):
        return None

    return asf or find_asf(path)


def _display_names(paths: Sequence[str]) -> list[str]:
    """File stems; where two stems clash, the paths relative to their common folder."""
    stems = [os.path.splitext(os.path.basename(p))[0] for p in paths]
    if len(set(stems)) == len(stems):
        return stems
    common = os.path.commonpath([os.path.abspath(p) for p in paths]) if paths else ""
    names = [os.path.relpath(os.path.abspath(p), common) if stems.count(s) > 1 else s
             for p, s in zip(paths, stems)]
    if len(set(names)) != len(names):
        names = [os.path.abspath(p) for p in paths]
    return names


def load_set(paths: Sequence[str], options: CurveOptions, asf: str | None = None,
             on_error: Callable[[MocapError], None] | None = None,
             reuse: CurveSet | None = None) -> CurveSet:
    """Read ``paths`` (.amc with their ASF, .bvh) into a CurveSet, in the order given.

    on_error: called with each file's MocapError, which is then left out; without it the first
    error is raised.  reuse: a CurveSet (an index) whose entries are taken as they are when
    their content key matches (no parsing).  Motions of different skeleton layouts are
    compared on their bodies: if they meet, the whole set is made with the rig-free features
    (:func:`rig_free`, 'bones'), whatever ``options.features`` says.
    """
    errors: list[MocapError] = []
    try:
        cs = _load_set(paths, options, asf, None if on_error is None else errors.append, reuse)
    except MixedLayouts:
        return load_set(paths, rig_free(options), asf, on_error, reuse)
    for e in errors:
        on_error(e)
    return cs


def _load_set(paths, options, asf, on_error, reuse) -> CurveSet:
    """:func:`load_set` without the switch: MixedLayouts when layouts differ (not 'bones')."""
    known = {} if reuse is None else {k: i for i, k in enumerate(reuse.keys)}
    skeletons: dict[str, tuple[str, object]] = {}
    kept, curves, shas, keys, layouts = [], [], [], [], []
    for p in paths:
        try:
            if not os.path.basename(p).isprintable():
                raise MocapError("its file name holds a control character (rename it)", p)
            sha = file_sha256(p)
            skel_path = _skeleton_file(p, asf)
            if skel_path is not None and skel_path not in skeletons:
                skeletons[skel_path] = (file_sha256(skel_path), load_skeleton(skel_path))
            skel_sha, skel = skeletons[skel_path] if skel_path else ("", None)
            key = content_key(sha, skel_sha, options)
            if key in known:
                curve, layout = reuse.curves[known[key]], reuse.layouts[known[key]]
            else:
                motion = load(p, asf=skel)
                curve = motion_curve(motion, options)
                layout = "" if options.features == RIG_FREE else layout_key(motion.skeleton)
            if layouts and layout != layouts[0]:
                raise MixedLayouts(f"its skeleton differs from {kept[0]}'s", p)
            if curves and curve.shape != curves[0].shape:
                raise MocapError(f"has {curve.shape[1]} angle channels, {kept[0]} has"
                                 f" {curves[0].shape[1]}; distances need one skeleton layout", p)
        except MixedLayouts:
            raise
        except MocapError as e:
            if on_error is None:
                raise
            on_error(e.with_path(p))
            continue
        kept.append(p)
        curves.append(curve)
        shas.append(sha)
        keys.append(key)
        layouts.append(layout)
    if not kept:
        raise MocapError("no motion could be read")
    return CurveSet(tuple(_display_names(kept)), tuple(kept), tuple(shas), tuple(keys),
                    np.stack(curves), options, tuple(layouts))


def motion_set(motions: Sequence, options: CurveOptions) -> CurveSet:
    """A CurveSet of Motions in memory, in the order given (as :func:`load_set` of files).

    Names are the stems of each motion's ``source`` (as for files), ``motion<i>`` for a motion
    without one; the digests are :func:`motion_sha256`.  Motions of different skeleton layouts
    are compared on their bodies, as :func:`load_set` does.
    """
    if not motions:
        raise MocapError("no motions given")
    try:
        return _motion_set(motions, options)
    except MixedLayouts:
        return _motion_set(motions, rig_free(options))


def _motion_set(motions: Sequence, options: CurveOptions) -> CurveSet:
    """:func:`motion_set` without the switch: MixedLayouts when layouts differ (not 'bones')."""
    sources, curves, shas, layouts = [], [], [], []
    for i, motion in enumerate(motions):
        source = motion.source or f"motion{i}"
        try:
            curve = motion_curve(motion, options)
            layout = "" if options.features == RIG_FREE else layout_key(motion.skeleton)
            if layouts and layout != layouts[0]:
                raise MixedLayouts(f"its skeleton differs from {sources[0]}'s", source)
        except MixedLayouts:
            raise
        except MocapError as e:
            raise e.with_path(source) from None
        sources.append(source)
        curves.append(curve)
        shas.append(motion_sha256(motion))
        layouts.append(layout)
    keys = [content_key(sha, "", options) for sha in shas]
    return CurveSet(tuple(_display_names(sources)), tuple(sources), tuple(shas), tuple(keys),
                    np.stack(curves), options, tuple(layouts))


# -- per-metric preparation --------------------------------------------------------------------

class CurveError(MocapError):
    """Curves that cannot be prepared for a metric: ``bad`` = [(index, reason), ...]."""

    def __init__(self, bad: Sequence[tuple[int, str]]):
        self.bad = list(bad)
        i, why = self.bad[0]
        more = f" (and {len(self.bad) - 1} more)" if len(self.bad) > 1 else ""
        super().__init__(f"curve {i}: {why}{more}")


@dataclass(frozen=True, eq=False)
class Routed:
    """Prepared curves whose last ``ROUTE_DIMS`` columns are a route, kept apart.

    main: the per-metric data of the other columns (as :func:`metric_data` gives without a route);
    route: (N, M, ROUTE_DIMS) SRVs of the routes (not normalised); weight: route_weight.
    """

    main: object
    route: np.ndarray
    weight: float

    def __len__(self) -> int:
        return len(self.route)


def route_distance(qa: np.ndarray, qb: np.ndarray) -> float:
    """L2 distance on [0, 1] of two (M, ROUTE_DIMS) route SRVs: the elastic distance of the
    two paths (translation removed, no warp), in sqrt(skeleton heights)."""
    d2 = np.sum((np.asarray(qa) - np.asarray(qb)) ** 2, axis=1)
    return float(np.sqrt(np.mean(d2)))


def metric_data(curves: np.ndarray, metric: str, route_weight: float = 0.0):
    """Per-metric data of (N, M+1, n) curves, indexable by curve: what the pair functions read.

    l2: the curves themselves (N, M+1, n); open: unit SRVs (N, M, n); closed: unit SRVs
    projected onto the closed curves C^c (N, M, n); shape: a list of N
    :class:`mocapgeo.manifold.reparam.Prepared` (projected SRV and its spectrum).
    route_weight > 0 (the curves' options): the last ``ROUTE_DIMS`` columns are a route; the
    result is then a :class:`Routed` of the above for the other columns and the routes' SRVs.
    Each curve is prepared on its own (the result never depends on the set it is in).
    Raises :class:`CurveError` listing every curve that cannot be prepared (no motion, NaN).
    """
    curves = np.asarray(curves, dtype=np.float64)
    if curves.ndim == 3:
        broken = ~np.isfinite(curves).all(axis=(1, 2))
        if broken.any():
            raise CurveError([(int(i), "its curve holds NaN or inf")
                              for i in np.flatnonzero(broken)])
    if route_weight > 0:
        if curves.ndim != 3 or curves.shape[2] <= ROUTE_DIMS:
            raise MocapError(f"curves of shape {curves.shape} hold no route columns")

        routes = np.stack([srv(c) for c in curves[:, :, -ROUTE_DIMS:]])
        return Routed(metric_data(curves[:, :, :-ROUTE_DIMS], metric), routes, float(route_weight))
    if metric == "l2":
        return curves.copy()

    out, bad = [], []
    for i, c in enumerate(curves):
        try:
            q, _ = mc.unit_and_length(mc.srv(c))
            if metric in ("closed", "shape"):
                q, info = closed_curves.project(q, info=True)
                if not info["residual"] <= CLOSURE_TOL:
                    raise ValueError(f"projection onto closed curves did not converge"
                                     f" (|G| = {info['residual']:.3g})")
            if metric == "shape":
                q = reparam.prepare(q, closed=True)
        except (ValueError, ArithmeticError, np.linalg.LinAlgError) as e:
            bad.append((i, str(e) or type(e).__name__))
            continue
        out.append(q)
    if bad:
        raise CurveError(bad)
    return out if metric == "shape" else np.stack(out)


class Preparation:
    """The :func:`metric_data` of curves by content key: each curve is prepared once, however
    many sets it is asked for in (a search asks for the probe and each batch of candidates).

    of(cs) -> the prepared data of CurveSet ``cs``, in its order, equal to
    ``metric_data(cs.curves, metric, route_weight)``: the curves whose key is new are prepared
    (one metric_data call), the others are the values kept from before.  Raises CurveError
    with indices into ``cs``.  made: how many curves it has prepared so far.  require(metric,
    route_weight): MocapError unless it prepares for those.
    """

    def __init__(self, metric: str, route_weight: float = 0.0):
        self.metric = metric
        self.route_weight = float(route_weight)
        self.made = 0
        self._main: dict[str, object] = {}
        self._route: dict[str, np.ndarray] = {}

    def require(self, metric: str, route_weight: float) -> Preparation:
        if (self.metric, self.route_weight) != (metric, float(route_weight)):
            raise MocapError(f"a preparation for {self.metric} with route weight "
                             f"{self.route_weight:g} cannot prepare {metric} curves with route "
                             f"weight {route_weight:g}")
        return self

    def of(self, cs: CurveSet):
        new = {}
        for i, key in enumerate(cs.keys):
            if key not in self._main:
                new.setdefault(key, i)
        if new:
            rows = list(new.values())
            try:
                fresh = metric_data(cs.curves[rows], self.metric, self.route_weight)
            except CurveError as e:
                raise CurveError([(rows[r], why) for r, why in e.bad]) from None
            routed = isinstance(fresh, Routed)
            main = fresh.main if routed else fresh
            for r, key in enumerate(new):
                self._main[key] = main[r]
                if routed:
                    self._route[key] = fresh.route[r]
            self.made += len(rows)
        if not len(cs):
            return metric_data(cs.curves, self.metric, self.route_weight)
        main = [self._main[key] for key in cs.keys]
        if self.metric != "shape":
            main = np.stack(main)
        if self.route_weight > 0:
            return Routed(main, np.stack([self._route[key] for key in cs.keys]),
                          self.route_weight)
        return main


# -- the index file ----------------------------------------------------------------------------

def save_index(cs: CurveSet, path: str, shape_norms: np.ndarray | None = None) -> None:
    """Write ``cs`` to an .npz (atomic, no pickle): names, paths, hashes, keys, curves, options;
    shape_norms (N, n): the shape search's bounds (:mod:`mocapgeo.library.search`), if given."""
    buf = io.BytesIO()
    np.savez_compressed(
        buf, tag=np.array(INDEX_TAG), names=np.array(cs.names, dtype=str),
        paths=np.array(cs.paths, dtype=str), sha256=np.array(cs.sha256, dtype=str),
        keys=np.array(cs.keys, dtype=str), curves=cs.curves,
        samples=np.array(cs.options.samples), channels=np.array(cs.options.channels),
        root_weight=np.array(cs.options.root_weight),
        heading_weight=np.array(cs.options.heading_weight),
        route_weight=np.array(cs.options.route_weight), features=np.array(cs.options.features),
        joint_map=np.array(cs.options.joint_map, dtype=str).reshape(-1, 2),
        layouts=np.array(cs.layouts, dtype=str),
        smooth=np.array(cs.options.smooth),
        **({} if shape_norms is None else {"shape_norms": np.asarray(shape_norms, np.float64)}))
    write_bytes(path, buf.getvalue())


def load_index(path: str) -> CurveSet:
    """Read an index written by :func:`save_index` (MocapError if it is not one).

    Refused: a file that is not regular, arrays beyond the bounds of
    :func:`mocapgeo.io.npz.open_npz` (a decompression bomb; a large library is no bomb: the
    bound grows with the file), and curves whose shape disagrees with the names or the sample
    count the index says it holds.
    """
    try:
        with open_npz(path) as z:
            if "tag" not in z.files or str(z["tag"]) != INDEX_TAG:
                raise MocapError(f"not a mocapgeo index (expected {INDEX_TAG}; rebuild it"
                                 " with 'mocapgeo index')", path)
            options = CurveOptions(int(z["samples"]), str(z["channels"]),
                                   float(z["root_weight"]), float(z["heading_weight"]),
                                   float(z["route_weight"]), str(z["features"]),
                                   tuple(tuple(p) for p in z["joint_map"].tolist())
                                   if "joint_map" in z.files else (),
                                   float(z["smooth"]))
            names, curves = tuple(z["names"].tolist()), z["curves"]
            if not all(isinstance(n, str) and n.isprintable() and n for n in names):
                raise MocapError("its motion names must be non-empty, without control"
                                 " characters; rebuild it", path)
            if (curves.ndim != 3 or curves.shape[0] != len(names)
                    or curves.shape[1] != options.samples + 1):
                raise MocapError(f"its curves have shape {curves.shape}, not ({len(names)},"
                                 f" {options.samples + 1}, n) for {len(names)} motions of"
                                 f" --samples {options.samples}; rebuild it", path)
            return CurveSet(names, tuple(z["paths"].tolist()),
                            tuple(z["sha256"].tolist()), tuple(z["keys"].tolist()),
                            curves, options, tuple(z["layouts"].tolist()))
    except MocapError:
        raise
    except ValueError as e:
        if "pickle" in str(e):                  # numpy refusing object arrays
            raise MocapError("not a mocapgeo index: it holds pickled Python objects, which are "
                             "never loaded", path) from None
        raise MocapError(f"cannot read the index: {e}", path) from None
    except (OSError, KeyError, EOFError, TypeError, zipfile.BadZipFile, zlib.error) as e:
        raise MocapError(f"cannot read the index: {e}", path) from None


def is_index(path: str) -> bool:
    return str(path).lower().endswith(".npz")
