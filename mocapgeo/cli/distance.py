"""``mocapgeo distance`` (matrix of all pairs, or ``--query`` nearest neighbours) and
``mocapgeo index`` (prepared curves of a database, stored once in an .npz)."""

from __future__ import annotations

import click

from mocapgeo.cli.common import (
    FiniteFloat,
    Progress,
    jobs_option,
    keep_going_option,
    reporter,
    verbosity_options,
)

METRIC_CHOICES = ("l2", "open", "closed", "shape")
#: default --heading-weight and --route-weight of the SRV metrics (mocapgeo.library.motion_curves'
#: DEFAULT_HEADING_WEIGHT and DEFAULT_ROUTE_WEIGHT; repeated here so that --help imports no
#: numpy; a test checks they agree)
HEADING_DEFAULT = 5.0
ROUTE_DEFAULT = 0.25


def curve_options(f):
    """``--samples M``, ``--channels``, ``--features``, the weights and ``--asf`` (distance,
    index, cluster)."""
    f = click.option("--features", type=click.Choice(["euler", "rotvec"]), default=None,
                     help="Joint features: the Euler channels as the file has them, or each "
                     "joint's local rotation as a rotation vector (the same for any ASF axis "
                     "or Euler order) [default: euler for l2, rotvec for the others and for index].")(f)
    f = click.option("--route-weight", type=FiniteFloat(min=0), default=None,
                     help="Weight of the root's route (its path on the ground from the first "
                     "frame, facing forward, in skeleton heights), compared beside the angle "
                     "curves: d = sqrt(d_angles^2 + (W d_route)^2); 0 = none [default: 0 for "
                     f"l2, {ROUTE_DEFAULT:g} for the others and for index].")(f)
    f = click.option("--heading-weight", type=FiniteFloat(min=0), default=None,
                     help="Weight of the root's heading (yaw about the vertical, from forward "
                     "kinematics) added as one more channel; 0 = none [default: 0 for l2, "
                     f"{HEADING_DEFAULT:g} for the others and for index].")(f)
    f = click.option("--root-weight", type=FiniteFloat(min=0, min_open=True), default=1.0,
                     show_default=True, help="With --channels rotations: weight of the root's"
                     " rotation against one joint's (turns and veers count more).")(f)
    f = click.option("--channels", type=click.Choice(["joints", "rotations"]), default=None,
                     help="Angle channels: joint rotations, or with the root's Euler rotation "
                     "channels too [default: joints].")(f)
    f = click.option("--samples", "-M", "samples", type=click.IntRange(min=8), default=100,
                     show_default=True, help="Segments of the time-rescaled curves.")(f)
    f = click.option("--asf", type=click.Path(dir_okay=False),
                     help="Skeleton for AMC files (default: the .asf beside each).")(f)
    return f


def distance_options(f):
    """The options of ``distance`` that decide the values: metric, curves, cache, jobs."""
    f = curve_options(f)
    f = click.option("--metric", type=click.Choice(METRIC_CHOICES), default="shape",
                     show_default=True, help="l2 (linear), open (sphere), closed (C^c "
                     "geodesic), shape (motion space: start point and warp factored out).")(f)
    f = click.option("--cache", "cache_dir", type=click.Path(file_okay=False),
                     help="Keep finished pairs in this folder; reruns compute only new pairs.")(f)
    return jobs_option(f)


def _scheduler_address(ctx, param, value):
    """``--scheduler``: 'local' or a Dask address (a malformed one is a usage error)."""
    if value is None:
        return None
    from mocapgeo.errors import MocapError
    from mocapgeo.library.dask_backend import check_address

    try:
        return check_address(value)
    except MocapError as e:
        raise click.BadParameter(str(e)) from None


@click.command("distance")
@click.argument("inputs", nargs=-1, required=True)
@distance_options
@click.option("-o", "--output", default="-", show_default=True,
              help="Output file (.csv or .json); '-' = stdout.")
@click.option("--format", "fmt", type=click.Choice(["csv", "json"]),
              help="Output format (default: from the extension; stdout: csv).")
@click.option("--query", type=click.Path(dir_okay=False),
              help="Probe motion: list its K nearest motions instead of the matrix.")
@click.option("-k", "k", type=click.IntRange(min=1), default=5, show_default=True,
              help="Neighbours to list with --query.")
@click.option("--scheduler", metavar="tcp://HOST:PORT|local", callback=_scheduler_address,
              help="Run the pairs on this Dask scheduler; 'local' starts a LocalCluster of -j "
              "workers (needs the 'distributed' extra).")
@keep_going_option
@verbosity_options
def distance(inputs, metric, samples, channels, root_weight, heading_weight, route_weight,
             features, asf, cache_dir, jobs, output, fmt, query, k, scheduler, keep_going, quiet,
             verbose):
    """Distance matrix of motions (files, folders, globs, .npz indexes), sorted by name.

    Each unordered pair is computed once; the matrix is symmetric with a zero diagonal and
    the same for any -j and any input order.  A pair that fails is reported and no matrix is
    written (exit 1).  With --query FILE: the K nearest motions to FILE.
    """
    import time

    from mocapgeo import __version__
    from mocapgeo.cli.common import expand_inputs, n_jobs
    from mocapgeo.io import matrix as matrix_io
    from mocapgeo.library import distance as dist

    if not query and click.get_current_context().get_parameter_source("k").name != "DEFAULT":
        raise click.UsageError("-k counts the neighbours of --query FILE; without --query the "
                               "whole matrix is written")
    rep = reporter(quiet, verbose)
    paths = expand_inputs(inputs, extensions=(".amc", ".bvh", ".npz"))
    opts = dist.options(metric, samples, channels, root_weight, heading_weight, route_weight,
                        features)
    out_fmt = matrix_io.matrix_format(output, fmt)
    on_error = rep.error if keep_going else None
    workers = n_jobs(jobs)
    t0 = time.perf_counter()
    with Progress(rep, f"{metric} pairs") as bar:
        if query:
            probe, names, values = dist.nearest(
                query, paths, k, opts, jobs=workers, cache=cache_dir, progress=bar,
                on_failure=rep.error, asf=asf, on_error=on_error, scheduler=scheduler,
                note=rep.detail)
            text = matrix_io.dumps_neighbours(probe, names, values, out_fmt, metric=metric,
                                              options=opts.as_dict(), version=__version__)
        else:
            dm = dist.distance_matrix(paths, opts, jobs=workers, cache=cache_dir, progress=bar,
                                      on_failure=rep.error, asf=asf, on_error=on_error,
                                      scheduler=scheduler)
            text = matrix_io.dumps_matrix(dm, out_fmt)
    from mocapgeo.io.atomic import write_text

    write_text(output, text)
    what = f"{len(names)} neighbours of {probe}" if query else \
        f"{len(dm.names)} x {len(dm.names)} {metric} matrix"
    where = f"{workers} worker(s)" if scheduler in (None, "local") else f"Dask at {scheduler}"
    rep.detail(f"{what} in {time.perf_counter() - t0:.2f} s with {where}")
    if rep.failures:
        rep.note(f"mocapgeo: {len(rep.failures)} input(s) failed and were left out")
        return 1
    return 0


@click.command("index")
@click.argument("inputs", nargs=-1, required=True)
@curve_options
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False),
              help="Index file (.npz). An existing one is updated: unchanged files are reused.")
@keep_going_option
@verbosity_options
def index(inputs, samples, channels, root_weight, heading_weight, route_weight, features, asf,
          output, keep_going, quiet, verbose):
    """Precompute the curves of a motion database into an .npz index.

    `mocapgeo distance db.npz ...` and `--query` then skip parsing and resampling.  Entries
    are keyed by the sha256 of each file (and its skeleton) and the curve options: rerunning
    recomputes only files that changed or are new.
    """
    import os

    from mocapgeo.cli.common import expand_inputs
    from mocapgeo.errors import MocapError
    from mocapgeo.library import dataset
    from mocapgeo.library import motion_curves as mcurves

    rep = reporter(quiet, verbose)
    if not output.lower().endswith(".npz"):
        raise click.BadParameter("the index must be an .npz file", param_hint="-o/--output")
    paths = [p for p in expand_inputs(inputs) if p != "-"]
    if not paths:
        raise MocapError("no motion files given")
    opts = mcurves.CurveOptions(samples, channels or mcurves.DEFAULT_CHANNELS, root_weight,
                                mcurves.DEFAULT_HEADING_WEIGHT if heading_weight is None
                                else heading_weight,
                                mcurves.DEFAULT_ROUTE_WEIGHT if route_weight is None
                                else route_weight, features or mcurves.DEFAULT_FEATURES)
    old = None
    if os.path.exists(output):
        try:
            old = dataset.load_index(output)
        except MocapError as e:
            rep.note(f"mocapgeo: {e}; building it anew")
    cs = dataset.load_set(paths, opts, asf=asf, on_error=rep.error if keep_going else None,
                          reuse=old)
    from mocapgeo.library import search

    from mocapgeo.library.distance import prepared_set

    stored = search.load_shape_norms(output) if old is not None else {}
    try:
        norms = search.norms_for(cs, stored)
    except dataset.CurveError:        # a take with no shape curve: named, then left out
        cs, _ = prepared_set(cs, "shape", rep.error if keep_going else None)
        norms = search.norms_for(cs, stored)
    dataset.save_index(cs, output, shape_norms=norms)
    reused = 0 if old is None else len(set(old.keys) & set(cs.keys))
    rep.note(f"indexed {len(cs)} motions ({reused} reused, {len(cs) - reused} read) -> {output}")
    if rep.failures:
        return 1
    return 0
