"""``mocapgeo view``: one self-contained HTML file that plays motions side by side in 3D."""

from __future__ import annotations

import click

from mocapgeo.cli.common import (
    asf_option,
    examples,
    expand_inputs,
    force_option,
    make_folders,
    refuse_inputs_as_outputs,
    reporter,
    verbosity_options,
)

#: the page written without -o
DEFAULT_OUTPUT = "view.html"


def sync_option(f):
    """``--sync real|normalized``: each take at its own fps, or all stretched to one period."""
    return click.option("--sync", type=click.Choice(["real", "normalized"]), default=None,
                        help="Clock: 'real' plays each take at its file's fps, 'normalized' "
                             "stretches every take to one period (default: the page's).")(f)


@click.command("view", epilog=examples(
    "mocapgeo view walk.bvh run.bvh                  # -> view.html, open it in a browser",
    "mocapgeo view takes/ -o takes.html --sync normalized --trails"))
@click.argument("inputs", nargs=-1, required=True)
@click.option("-o", "--output", default=DEFAULT_OUTPUT, show_default=True,
              help="The HTML file to write.")
@asf_option
@sync_option
@click.option("--trails", is_flag=True, help="Show the foot trails at first.")
@click.option("--title", help="Page title (default: the file names).")
@force_option
@verbosity_options
def view(inputs, output, asf, sync, trails, title, force, quiet, verbose):
    """Write one HTML file that plays motion files (ASF/AMC, BVH; files, folders, globs) side
    by side in 3D: orbit/zoom/pan camera, play, scrub, speed, loop, foot trails.

    The page needs no server and no network: open it from disk in any browser.
    """
    from mocapgeo.io import load
    from mocapgeo.library.dataset import _display_names
    from mocapgeo.view.html import write
    from mocapgeo.view.pages import view_page

    rep = reporter(quiet, verbose)
    paths = expand_inputs(inputs)
    refuse_inputs_as_outputs([("-o", output)], paths, asf, force)
    make_folders([output])
    motions = [load(p, asf) for p in paths]
    labels = _display_names(paths)
    page = view_page(motions, labels, sync=sync or "real", trails=trails, title=title or "")
    write(page, output)
    frames = sum(m.n_frames for m in motions)
    rep.note(f"{len(motions)} motion{'s' if len(motions) != 1 else ''}, {frames} frames "
             f"-> {output}")
    return 0
