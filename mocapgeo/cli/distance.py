"""``mocapgeo distance`` (matrix of all pairs, or ``--query`` nearest neighbours) and
``mocapgeo index`` (prepared curves of a database, stored once in an .npz)."""

from __future__ import annotations

import os
import time

import click

from mocapgeo import __version__
from mocapgeo.cli.common import (
    FiniteFloat,
    Progress,
    examples,
    expand_inputs,
    force_option,
    jobs_option,
    joint_map_option,
    keep_going_option,
    kernels_notice,
    make_folders,
    n_jobs,
    refuse_inputs_as_outputs,
    reporter,
    verbosity_options,
)
from mocapgeo.errors import MocapError

METRIC_CHOICES = ("l2", "open", "closed", "shape")
#: default --heading-weight and --route-weight of the SRV metrics (mocapgeo.library.motion_curves'
#: DEFAULT_HEADING_WEIGHT and DEFAULT_ROUTE_WEIGHT; repeated here so that --help imports no
#: numpy; a test checks they agree)
HEADING_DEFAULT = 5.0
ROUTE_DEFAULT = 0.25
#: default --smooth of the SRV metrics (mocapgeo.library.motion_curves.DEFAULT_SMOOTH, likewise)
SMOOTH_DEFAULT = 0.03


def curve_options(f):
    """``--samples M``, ``--channels``, ``--features``, the weights, ``--smooth`` and ``--asf``
    (distance, index, cluster)."""
    f = click.option("--smooth", type=FiniteFloat(min=0, max=0.5), default=None,
                     help="Low-pass every curve before comparing: the Gaussian's standard "
                     "deviation as a fraction of the motion's own period (2 pi RMS angle / RMS "
                     "angular speed), at least the anti-alias filter of --samples; 0 = none "
                     f"[default: 0 for l2, {SMOOTH_DEFAULT:g} for the others and for index].")(f)
    f = joint_map_option(f)
    f = click.option("--features", type=click.Choice(["euler", "rotvec", "bones"]),
                     default=None,
                     help="Joint features: the Euler channels as the file has them, each "
                     "joint's local rotation as a rotation vector (the same for any ASF axis "
                     "or Euler order), or the bones' world directions found by role (the same "
                     "for any rig: compares files of different skeletons) [default: euler for "
                     "l2, rotvec for the others and for index, bones when the inputs mix "
                     "skeletons].")(f)
    f = click.option("--route-weight", type=FiniteFloat(min=0), default=None,
                     help="How much the root's path on the ground (in skeleton heights, from "
                     "its first frame, facing forward) counts beside the poses; 0 = not at all "
                     f"[default: 0 for l2, {ROUTE_DEFAULT:g} for the others and for index].")(f)
    f = click.option("--heading-weight", type=FiniteFloat(min=0), default=None,
                     help="How much the direction the body faces (turning about the vertical) "
                     "counts, as one more channel; 0 = not at all [default: 0 for l2, "
                     f"{HEADING_DEFAULT:g} for the others and for index].")(f)
    f = click.option("--root-weight", type=FiniteFloat(min=0, min_open=True), default=1.0,
                     show_default=True, help="With --channels rotations: weight of the root's"
                     " rotation against one joint's (turns and veers count more).")(f)
    f = click.option("--channels", type=click.Choice(["joints", "rotations"]), default=None,
                     help="Angle channels: joint rotations, or with the root's Euler rotation "
                     "channels too [default: joints].")(f)
    f = click.option("--samples", "-M", "samples", type=click.IntRange(min=8), default=100,
                     show_default=True, help="Time steps each take is resampled to before "
                     "comparing (more: finer, slower).")(f)
    f = click.option("--asf", type=click.Path(dir_okay=False),
                     help="Skeleton for AMC files (default: the .asf beside each).")(f)
    return f


def distance_options(f):
    """The options of ``distance`` that decide the values: metric, curves, cache, jobs."""
    f = curve_options(f)
    f = click.option("--metric", type=click.Choice(METRIC_CHOICES), default="shape",
                     show_default=True, help="How motions are compared. l2: pose by pose at "
                     "the same moment of each take; open: whole takes, timing differences "
                     "aligned; closed: as loops; shape: as loops, whatever frame they start on "
                     "and however their timing varies.")(f)
    f = click.option("--cache", "cache_dir", type=click.Path(file_okay=False),
                     help="Keep finished pairs in this folder; reruns compute only new pairs.")(f)
    return jobs_option(f)


def _scheduler_address(ctx, param, value):
    """``--scheduler``: 'local' or a Dask address (a malformed one is a usage error)."""
    if value is None:
        return None
    from mocapgeo.library.dask_backend import check_address

    try:
        return check_address(value)
    except MocapError as e:
        raise click.BadParameter(str(e)) from None


@click.command("distance", epilog=examples(
    "mocapgeo distance takes/ -o d.csv -j 0           # every pair, on every core",
    "mocapgeo distance takes/ --query new_walk.bvh -k 5",
    "mocapgeo distance library.npz --cache pairs/ -o d.json"))
@click.argument("inputs", nargs=-1, required=True)
@distance_options
@click.option("-o", "--output", default="-", show_default=True,
              help="Output file (.csv or .json); '-' = stdout.")
@click.option("--format", "fmt", type=click.Choice(["csv", "json", "npz"]),
              help="Output format (default: from the extension; stdout: csv). npz: the upper "
              "triangle as binary numbers, for large libraries (docs/scale.md).")
@click.option("--float32", "float32", is_flag=True,
              help="npz: store the distances as float32 (half the size, 7 digits).")
@click.option("--query", type=click.Path(dir_okay=False),
              help="Probe motion: list its K nearest motions instead of the matrix.")
@click.option("-k", "k", type=click.IntRange(min=1), default=5, show_default=True,
              help="Neighbours to list with --query.")
@click.option("--scheduler", metavar="tcp://HOST:PORT|local", callback=_scheduler_address,
              help="Run the pairs on this Dask scheduler; 'local' starts a LocalCluster of -j "
              "workers (needs the 'distributed' extra).")
@keep_going_option
@force_option
@verbosity_options
def distance(inputs, metric, samples, channels, root_weight, heading_weight, route_weight,
             features, joint_map, smooth, asf, cache_dir, jobs, output, fmt, float32, query, k,
             scheduler, keep_going, force, quiet, verbose):
    """Distance matrix of motions (files, folders, globs, .npz indexes), sorted by name.

    Each unordered pair is computed once; the matrix is symmetric with a zero diagonal and
    the same for any -j and any input order.  A pair that fails is reported and no matrix is
    written (exit 1).  With --query FILE: the K nearest motions to FILE.
    """
    from mocapgeo.body.roles import load_joint_map
    from mocapgeo.io import matrix as matrix_io
    from mocapgeo.library import distance as dist

    if not query and click.get_current_context().get_parameter_source("k").name != "DEFAULT":
        raise click.UsageError("-k counts the neighbours of --query FILE; without --query the "
                               "whole matrix is written")
    rep = reporter(quiet, verbose)
    paths = expand_inputs(inputs, extensions=(".amc", ".bvh", ".npz"))
    opts = dist.options(metric, samples, channels, root_weight, heading_weight, route_weight,
                        features, load_joint_map(joint_map).pairs, smooth=smooth)
    try:
        out_fmt = matrix_io.matrix_format(output, fmt)
    except MocapError as e:
        raise click.UsageError(f"-o {output}: {e.message}") from None
    if out_fmt not in matrix_io.TEXT_FORMATS and (query or output == "-"):
        raise click.UsageError("npz holds a whole matrix and is written to a file: use "
                               "-o NAME.npz without --query")
    if float32 and out_fmt != "npz":
        raise click.UsageError("--float32 is an option of the npz format")
    refuse_inputs_as_outputs([("-o", output)], paths + ([query] if query else []), asf, force)
    make_folders([output])
    if metric != "l2":
        kernels_notice(rep)
    on_error = rep.error if keep_going else None
    workers = n_jobs(jobs)
    t0 = time.perf_counter()
    with Progress(rep, f"{metric} pairs") as bar:
        if query:
            near = dist.nearest(
                query, paths, k, opts, jobs=workers, cache=cache_dir, progress=bar,
                on_failure=rep.error, asf=asf, on_error=on_error, scheduler=scheduler,
                note=rep.detail)
            text = matrix_io.dumps_neighbours(near.probe, near.names, near.distances,
                                              out_fmt, metric=metric, options=opts.as_dict(),
                                              version=__version__)
        else:
            dm = dist.distance_matrix(paths, opts, jobs=workers, cache=cache_dir, progress=bar,
                                      on_failure=rep.error, asf=asf, on_error=on_error,
                                      scheduler=scheduler)
            text = None
    from mocapgeo.io.atomic import write_text

    if text is None:
        matrix_io.write_matrix(dm, output, out_fmt, "float32" if float32 else "float64")
    else:
        write_text(output, text)
    what = f"{len(near.names)} neighbours of {near.probe}" if query else \
        f"{len(dm.names)} x {len(dm.names)} {metric} matrix"
    where = f"{workers} worker(s)" if scheduler in (None, "local") else f"Dask at {scheduler}"
    rep.detail(f"{what} in {time.perf_counter() - t0:.2f} s with {where}")
    rep.summary(f"{what} in {time.perf_counter() - t0:.1f} s -> "
                f"{'stdout' if output == '-' else output}")
    if rep.failures:
        rep.note(f"mocapgeo: {len(rep.failures)} input(s) failed and were left out")
        return 1
    return 0


@click.command("index", epilog=examples(
    "mocapgeo index library/ -o library.npz          # rerun after adding takes: only new ones are read",
    "mocapgeo distance library.npz --query new_walk.bvh"))
@click.argument("inputs", nargs=-1, required=True)
@curve_options
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False),
              help="Index file (.npz). An existing one is updated: unchanged files are reused.")
@keep_going_option
@verbosity_options
def index(inputs, samples, channels, root_weight, heading_weight, route_weight, features,
          joint_map, smooth, asf, output, keep_going, quiet, verbose):
    """Prepare a motion library once into an .npz index, for fast `distance` and `--query`.

    `mocapgeo distance library.npz ...` then skips reading and resampling the takes.  Each
    entry is keyed by the file's contents (sha256, with its skeleton) and the options, so a
    rerun reads only the files that are new or changed.
    """
    from mocapgeo.body.roles import load_joint_map
    from mocapgeo.library import dataset
    from mocapgeo.library import motion_curves as mcurves

    t0 = time.perf_counter()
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
                                else route_weight, features or mcurves.DEFAULT_FEATURES,
                                load_joint_map(joint_map).pairs,
                                mcurves.DEFAULT_SMOOTH if smooth is None else smooth)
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
    rep.note(f"indexed {len(cs)} motions ({reused} reused, {len(cs) - reused} read) in "
             f"{time.perf_counter() - t0:.1f} s -> {output}")
    if rep.failures:
        return 1
    return 0
