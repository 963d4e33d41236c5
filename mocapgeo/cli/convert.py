"""``mocapgeo convert``: ASF/AMC and BVH to BVH (or AMC), one file or a batch, atomically."""

from __future__ import annotations

import click

from mocapgeo.cli.common import (
    asf_option,
    expand_inputs,
    jobs_option,
    keep_going_option,
    motion_format_option,
    n_jobs,
    reporter,
    run_batch,
    verbosity_options,
)

#: placeholders an output pattern may use, e.g. ``-o out/{stem}.bvh``
PLACEHOLDERS = ("{stem}", "{name}")
#: output format when neither --format nor an extension says
DEFAULT_FORMAT = "bvh"


def load_input(path: str, asf: str | None = None):
    """A Motion from ``path`` ('-' = stdin: BVH, or AMC with ``asf``); ``asf`` = ASF skeleton."""
    from mocapgeo.io import load, load_skeleton

    return load(path, asf=_skeleton(asf, load_skeleton) if asf else None)


_SKELETONS: dict = {}


def _skeleton(asf: str, loader):
    if asf not in _SKELETONS:
        _SKELETONS[asf] = loader(asf)
    return _SKELETONS[asf]


def output_path(src: str, out: str, fmt: str, several: bool) -> str:
    """Where ``src`` goes: ``out`` itself, ``out/<stem>.<fmt>`` for a folder, or the pattern
    ``out`` with ``{stem}`` (file name without extension) / ``{name}`` (with it) filled in."""
    import os

    base = "stdin" if src == "-" else os.path.basename(src)
    stem = os.path.splitext(base)[0]
    if any(p in out for p in PLACEHOLDERS):
        return out.replace("{stem}", stem).replace("{name}", base)
    if out == "-" or not (several or os.path.isdir(out) or out.endswith(os.sep)):
        return out
    return os.path.join(out, f"{stem}.{fmt}")


def _convert_one(src: str, dst: str, fmt: str, asf: str | None) -> None:
    from mocapgeo.io import dumps
    from mocapgeo.io.atomic import write_text

    text = dumps(load_input(src, asf), fmt)
    write_text(dst, text)


def _convert_job(args) -> str | None:
    """Worker of ``-j``: None on success, else the one-line error."""
    from mocapgeo.errors import MocapError

    src = args[0]
    try:
        _convert_one(*args)
    except MocapError as e:
        return str(e.with_path(src))
    return None


@click.command(context_settings={"help_option_names": ["-h", "--help"]})
@click.argument("inputs", nargs=-1, required=True)
@click.option("-o", "--output", required=True,
              help="Output file, '-' (stdout), a folder, or a pattern with {stem} / {name}.")
@motion_format_option
@asf_option
@jobs_option
@keep_going_option
@verbosity_options
def convert(inputs, output, fmt, asf, jobs, keep_going, quiet, verbose):
    """Convert motion files (.amc with its .asf, .bvh; '-' = stdin: BVH, or AMC with --asf) to BVH or AMC.

    BVH output is the normalised form every BVH reader agrees on (root OFFSET 0 0 0 with
    3 position channels, 3 rotation channels per joint, an End Site on every leaf); ASF/AMC
    input is converted exactly (same joint world positions). Each output is written
    atomically: a failed input leaves no file behind. With -j N > 1 every input is tried
    (as with --keep-going).
    """
    import os

    from mocapgeo.errors import MocapError
    from mocapgeo.io import format_of

    rep = reporter(quiet, verbose)
    paths = expand_inputs(inputs)
    several = len(paths) > 1
    pattern = any(p in output for p in PLACEHOLDERS)
    folder = os.path.isdir(output) or output.endswith(os.sep)
    if several and not (pattern or folder):
        raise click.UsageError(f"{len(paths)} inputs need -o to be a folder or a pattern with "
                               "{stem}, not a single file")
    if several and output == "-":
        raise click.UsageError("-o - (stdout) takes a single input")
    if fmt is None:
        if output == "-" or (folder and not pattern):
            fmt = DEFAULT_FORMAT
        else:
            try:
                fmt = format_of(output)
            except MocapError as e:
                raise click.UsageError(str(e)) from None
    fmt = fmt.lower()
    jobs_list = [(p, output_path(p, output, fmt, several), fmt, asf) for p in paths]
    targets = [os.path.normpath(d) for _, d, _, _ in jobs_list if d != "-"]
    if len(set(targets)) != len(targets):
        raise click.UsageError("several inputs would be written to the same output file; "
                               "use a pattern with {name}")
    if folder and not pattern:
        try:
            os.makedirs(output, exist_ok=True)
        except OSError as e:
            raise MocapError(f"cannot create the folder: {e.strerror}", output) from None
    if pattern:
        for d in sorted({os.path.dirname(t) for t in targets} - {""}):
            try:
                os.makedirs(d, exist_ok=True)
            except OSError as e:
                raise MocapError(f"cannot create the folder: {e.strerror}", d) from None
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
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(workers) as pool:
            for (path, dst, _, _), err in zip(jobs_list, pool.map(_convert_job, jobs_list)):
                if err is None:
                    done.append(path)
                    rep.detail(f"{path} -> {dst}")
                else:
                    rep.error(err)
        status = 1 if rep.failures else 0
    if output != "-":
        rep.note(f"mocapgeo: converted {len(done)} of {len(paths)} file(s) to {fmt.upper()}")
    return status
