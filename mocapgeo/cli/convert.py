"""``mocapgeo convert``: ASF/AMC and BVH to BVH (or AMC), one file or a batch, atomically."""

from __future__ import annotations

import os

import click

from mocapgeo.cli.common import (
    asf_option,
    examples,
    expand_inputs,
    force_option,
    is_folder,
    jobs_option,
    keep_going_option,
    make_folders,
    motion_format,
    motion_format_option,
    n_jobs,
    output_paths,
    refuse_inputs_as_outputs,
    reporter,
    run_batch,
    show_mocap_warnings,
    verbosity_options,
)
from mocapgeo.errors import MocapError


def load_input(path: str, asf: str | None = None):
    """A Motion from ``path`` ('-' = stdin: BVH, or AMC with ``asf``); ``asf`` = ASF skeleton."""
    from mocapgeo.io import load, load_skeleton

    return load(path, asf=_skeleton(asf, load_skeleton) if asf else None)


_SKELETONS: dict = {}


def _skeleton(asf: str, loader):
    if asf not in _SKELETONS:
        _SKELETONS[asf] = loader(asf)
    return _SKELETONS[asf]


def _stem(src: str) -> str:
    return "stdin" if src == "-" else os.path.splitext(os.path.basename(src))[0]


def _convert_one(src: str, dst: str, fmt: str, asf: str | None) -> None:
    from mocapgeo.io import dumps
    from mocapgeo.io.atomic import write_text

    text = dumps(load_input(src, asf), fmt)
    write_text(dst, text)


def _convert_job(args) -> str | None:
    """Worker of ``-j``: None on success, else the one-line error."""
    src = args[0]
    try:
        _convert_one(*args)
    except MocapError as e:
        return str(e.with_path(src))
    return None


@click.command(context_settings={"help_option_names": ["-h", "--help"]}, epilog=examples(
    "mocapgeo convert 16_15.amc                  # -> 16_15.bvh beside it",
    "mocapgeo convert mocap/ -o bvh/ -j 0        # a whole folder, on every core",
    "mocapgeo convert take.bvh -o clean/{stem}.bvh"))
@click.argument("inputs", nargs=-1, required=True)
@click.option("-o", "--output",
              help="Output file ('-' = stdout); for several inputs an existing folder or a "
                   "pattern such as out/{stem}.bvh.  Default: <input>.bvh beside each input.")
@motion_format_option
@asf_option
@jobs_option
@keep_going_option
@force_option
@verbosity_options
def convert(inputs, output, fmt, asf, jobs, keep_going, force, quiet, verbose):
    """Convert motion files (.amc with its .asf, .bvh; '-' = BVH on stdin) to BVH or AMC.

    The BVH written is the plain form every BVH reader agrees on: root OFFSET 0 0 0 with 3
    position channels, 3 rotation channels per joint, an End Site on every leaf.  The joints
    land exactly where the ASF/AMC puts them.  A failed input leaves no file behind; with
    -j N > 1 every input is tried (as with --keep-going).
    """
    rep = reporter(quiet, verbose)
    paths = expand_inputs(inputs)
    if output and not is_folder(output):
        fmt = motion_format(output, fmt)    # a file's or a pattern's extension
    fmt = (fmt or "bvh").lower()
    dsts = output_paths(paths, output, lambda src: _stem(src) + "." + fmt)
    refuse_inputs_as_outputs([("-o", d) for d in dsts], paths, asf, force)
    make_folders(dsts)
    jobs_list = [(p, d, fmt, asf) for p, d in zip(paths, dsts)]
    where = {p: d for p, d, _, _ in jobs_list}
    done: list[str] = []

    def work(path: str) -> None:
        _convert_one(path, where[path], fmt, asf)
        done.append(path)
        if where[path] != "-":
            rep.detail(f"{path} -> {where[path]}")

    workers = min(n_jobs(jobs), len(paths))
    if workers <= 1:
        status = run_batch(paths, work, rep, keep_going)
    else:
        from mocapgeo.library.workers import stop_pool, worker_pool

        pool = worker_pool(workers, show_mocap_warnings, fork=True)
        try:
            for (path, dst, _, _), err in zip(jobs_list, pool.map(_convert_job, jobs_list)):
                if err is None:
                    done.append(path)
                    rep.detail(f"{path} -> {dst}")
                else:
                    rep.error(err)
        except BaseException:
            stop_pool(pool)           # interrupted: the files in flight are not waited for
            raise
        pool.shutdown(wait=True)
        status = 1 if rep.failures else 0
    if output != "-":
        rep.note(f"mocapgeo: converted {len(done)} of {len(paths)} file(s) to {fmt.upper()}")
    return status
