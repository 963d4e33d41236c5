"""``mocapgeo blend`` and ``mocapgeo mean``: geodesic blends and Karcher means of motions."""

from __future__ import annotations

import os

import click

from mocapgeo.cli.common import (
    FiniteFloat,
    asf_option,
    motion_format_option,
    reporter,
    verbosity_options,
)
from mocapgeo.errors import MocapError

SPACE_CHOICES = ["auto", "open", "closed", "shape"]
#: placeholder for the blend parameter in an -o pattern
S_FIELD = "{s}"


def _load(src: str, asf: str | None):
    """A motion file, or a BVH read from stdin for '-'."""
    if src == "-":
        import sys

        from mocapgeo.io.bvh import read_bvh

        return read_bvh(sys.stdin.read().replace("\r\n", "\n"), "-")
    from mocapgeo.io import load

    return load(src, asf)


def _skeleton(choice: str | None, a, b):
    """The skeleton to write: 'a' (default), 'b', or a file's (ASF, or a BVH's skeleton)."""
    if choice in (None, "a"):
        return a.skeleton
    if choice == "b":
        return b.skeleton
    from mocapgeo.io import load, load_skeleton

    if choice.lower().endswith(".asf"):
        return load_skeleton(choice)
    return load(choice).skeleton


def _space(space: str, a, b, rep) -> str:
    """'auto': shape if both takes show a gait cycle (the loop window search finds a period),
    else open."""
    if space != "auto":
        return space
    from mocapgeo.blending.blend import is_cyclic

    chosen = "shape" if is_cyclic(a) and is_cyclic(b) else "open"
    rep.detail(f"space: {chosen} ({'both inputs are cyclic' if chosen == 'shape' else 'not both inputs are cyclic'})")
    return chosen


def _loop_text(name: str, cut: dict) -> str:
    """'A frames 66..203 (1 cycle(s))', or '... played 2 times' for a repeated cycle."""
    w = cut["window"]
    times = f" played {cut['repeats']} times" if cut.get("repeats", 1) > 1 else ""
    return f"{name} frames {w[0]}..{w[1] - 1}{times} ({cut['cycles']} cycle(s))"


def _s_text(s: float) -> str:
    return f"{s:.2f}"


def output_paths(a_path: str, b_path: str, s_values, output: str | None, fmt: str | None
                 ) -> list[str]:
    """One path per s: -o (with {s} for several), else A_B_s0.50.<fmt> beside A."""
    if output is None:
        stem = "_".join("stdin" if p == "-" else os.path.splitext(os.path.basename(p))[0]
                        for p in (a_path, b_path))
        folder = "." if a_path == "-" else os.path.dirname(a_path)
        ext = "." + (fmt or "bvh")
        return [os.path.join(folder, f"{stem}_s{_s_text(s)}{ext}") for s in s_values]
    if len(s_values) > 1 and S_FIELD not in output:
        raise click.UsageError(f"several -s values need an -o pattern with {S_FIELD}, "
                               f"e.g. -o blend_{S_FIELD}.bvh")
    return [output.replace(S_FIELD, _s_text(s)) for s in s_values]


def _window(text: str | None, fps: float, name: str, path: str):
    """'START:END' (frames, or seconds with 's') -> (start, end) frames, or None."""
    if text is None:
        return None
    from mocapgeo.cli.loopify import parse_frame

    parts = text.split(":")
    if len(parts) != 2:
        raise MocapError(f"--{name} {text!r}: give START:END (frames, or seconds like 0.5s:1.6s)",
                         path)
    start = parse_frame(parts[0], fps, name, path)
    end = parse_frame(parts[1], fps, name, path)
    if end <= start:
        raise MocapError(f"--{name} {text!r}: END must come after START", path)
    return start, end


def _cycles(text: str | None):
    """'KA:KB' -> (KA, KB) gait cycles per loop, or None (matched automatically)."""
    if text is None:
        return None
    try:
        ka, kb = (int(x) for x in text.split(":"))
        if ka < 1 or kb < 1:
            raise ValueError
    except ValueError:
        raise click.BadParameter(f"{text!r}: give KA:KB, e.g. 1:2", param_hint="--cycles") from None
    return ka, kb


def _json(data) -> str:
    """JSON text with non-finite numbers written as null (never NaN/inf)."""
    import json
    import math

    def clean(x):
        if isinstance(x, float):
            return x if math.isfinite(x) else None
        if isinstance(x, dict):
            return {str(k): clean(v) for k, v in x.items()}
        if isinstance(x, (list, tuple)):
            return [clean(v) for v in x]
        if hasattr(x, "tolist"):
            return clean(x.tolist())
        return x

    return json.dumps(clean(data), indent=2) + "\n"


def _check_plot(path: str | None) -> None:
    if path:
        import importlib.util

        if importlib.util.find_spec("matplotlib") is None:
            raise click.UsageError("--plot needs matplotlib (pip install 'mocapgeo[plot]')")


@click.command("blend")
@click.argument("a_path", metavar="A")
@click.argument("b_path", metavar="B")
@click.option("-s", "s_values", type=FiniteFloat(), multiple=True, required=True,
              help="Blend parameter (0 = A, 1 = B); repeat for several blends.")
@click.option("--space", type=click.Choice(SPACE_CHOICES), default="auto", show_default=True,
              help="open: slerp on open curves; closed: geodesic on closed curves (loops); "
                   "shape: align B to A (start point, warp), then closed; auto: shape if "
                   "both takes are cyclic, else open.")
@click.option("--linear", is_flag=True,
              help="Plain linear blend of the joint angles at equal normalized time (baseline).")
@click.option("-o", "--output", help="Output file ('-' = stdout); with several -s a pattern "
              "holding {s}. Default: A_B_s0.50.bvh beside A.")
@motion_format_option
@asf_option
@click.option("--skeleton", "skeleton_choice",
              help="Skeleton written: a (default), b, or an .asf/.bvh file with the same joints.")
@click.option("--fps", type=FiniteFloat(min=0, min_open=True),
              help="Output frame rate (default: A's).")
@click.option("-M", "--samples", type=click.IntRange(min=4),
              help="Samples of the common curve grid (default: A's clip's frames).")
@click.option("--window-a", help="Frames of A: START:END (a loop window for closed/shape: END "
              "is the frame the loop returns to). Default: whole take / found cycle.")
@click.option("--window-b", help="Frames of B, as --window-a.")
@click.option("--cycles", "cycles_text", metavar="KA:KB",
              help="Gait cycles per loop of A and B for closed/shape (default: 1:1, 1:2 or "
                   "2:1, whichever loops are nearest in motion space).")
@click.option("--no-foot-fit", is_flag=True,
              help="Keep the blended root path as is (no correction against foot sliding; "
                   "--linear blends are never corrected).")
@click.option("--report", "report_path", help="Write a JSON report ('-' = stdout).")
@click.option("--plot", "plot_path", help="Write a PNG of stick-figure strips: A, blends, B.")
@click.option("--html", "html_path", help="Write a page playing A, the blends and B in step.")
@verbosity_options
def blend(a_path, b_path, s_values, space, linear, output, fmt, asf, skeleton_choice, fps,
          samples, window_a, window_b, cycles_text, no_foot_fit, report_path, plot_path,
          html_path, quiet, verbose):
    """Blend motion A into motion B along a geodesic of animation curves (paper Sec. 4.2).

    A or B may be '-' (stdin: BVH, or AMC with --asf).
    One output per -s.  Durations are interpolated and the output is resampled to A's frame
    time (or --fps); the root's speed and turning are blended and integrated, then fitted so
    feet on the ground do not slide.  closed and shape blends are loops of one gait cycle.
    """
    rep = reporter(quiet, verbose)
    s_list = list(s_values)
    if a_path == "-" and b_path == "-":
        raise click.UsageError("only one of A and B can be read from stdin ('-')")
    if output == "-" and len(s_list) > 1:
        raise click.UsageError("-o - (stdout) takes one -s only")
    if output == "-" and report_path == "-":
        raise click.UsageError("--report - and -o - cannot both use stdout")
    _check_plot(plot_path)
    cycles = _cycles(cycles_text)
    dsts = output_paths(a_path, b_path, s_list, output, fmt)
    from mocapgeo.blending.blend import blend as run_blend
    from mocapgeo.io import format_of, save

    fmts = [format_of(d, fmt) if d != "-" or fmt else "bvh" for d in dsts]
    a = _load(a_path, asf)
    b = _load(b_path, asf)
    chosen = _space(space, a, b, rep)
    windows = (_window(window_a, a.fps, "window-a", a_path),
               _window(window_b, b.fps, "window-b", b_path))
    skel = _skeleton(skeleton_choice, a, b)
    s_run = s_list + ([0.0, 1.0] if plot_path or html_path else [])
    res = run_blend(a, b, s_run, space=chosen, method="linear" if linear else "geodesic",
                    samples=samples, frame_time=None if fps is None else 1.0 / fps,
                    skeleton=skel, windows=windows, fit_feet=False if no_foot_fit else None,
                    cycles=cycles)
    report = res.report.to_dict()
    ends = res.motions[len(s_list):]
    res.motions[len(s_list):] = []
    report["blends"][len(s_list):] = []
    for mo, dst, f, entry in zip(res.motions, dsts, fmts, report["blends"]):
        save(mo, dst, f)
        entry["output"] = dst
        what = "RMS pose distance" if linear else "geodesic distance"
        drift = (f", {entry['cycle_displacement']:.2f} units and "
                 f"{entry['cycle_heading_change_deg']:+.1f} deg per cycle"
                 if "cycle_displacement" in entry else "")
        rep.note(f"s = {_s_text(entry['s'])}: {entry['frames']} frames, "
                 f"{entry['duration']:.3f} s{drift}, {what} from A "
                 f"{entry['distance_from_a']:.4f} -> {dst}")
    geo = report["geometry"]
    rep.note(f"{a_path} -> {b_path}: {chosen} space, {geo.get('method')}, "
             f"length {report['length']:.4f}")
    cut = report.get("cut", {})
    if "a" in cut:
        rep.detail("loops: " + ", ".join(_loop_text(k, cut[k.lower()]) for k in "AB"))
    if "alignment" in geo:
        al = geo["alignment"]
        rep.detail(f"alignment: start shift {al['shift']:+.3f} periods, distance "
                   f"{al['distance_before']:.4f} -> {al['distance_after']:.4f}")
    report["space"] = chosen
    if report_path:
        from mocapgeo.io.atomic import write_text

        write_text(report_path, _json(report))
    if plot_path:
        from mocapgeo.plot.blend import plot_blend

        rows = [("A (s = 0)", ends[0])]
        rows += [(f"s = {_s_text(s)}", mo) for s, mo in zip(s_list, res.motions)]
        plot_blend(rows + [("B (s = 1)", ends[1])], plot_path)
    if html_path:
        from mocapgeo.view.html import write
        from mocapgeo.view.pages import blend_page

        names = tuple("stdin" if p == "-" else os.path.splitext(os.path.basename(p))[0]
                      for p in (a_path, b_path))
        write(blend_page(ends[0], res.motions, ends[1], s_list, names), html_path)
    return 0


@click.command("mean")
@click.argument("inputs", nargs=-1, required=True)
@click.option("-w", "--weight", "weights", type=FiniteFloat(min=0), multiple=True,
              help="Weight of each input, in order (default: equal).")
@click.option("--space", type=click.Choice(SPACE_CHOICES), default="auto", show_default=True,
              help="open, closed or shape (as for blend); auto: shape if every take is "
                   "cyclic, else open.")
@click.option("-o", "--output", required=True, help="Output file ('-' = stdout).")
@motion_format_option
@asf_option
@click.option("--fps", type=FiniteFloat(min=0, min_open=True),
              help="Output frame rate (default: the first input's).")
@click.option("-M", "--samples", type=click.IntRange(min=4),
              help="Samples of the common curve grid (default: the first clip's frames).")
@click.option("--no-foot-fit", is_flag=True, help="Keep the mean root path as is.")
@click.option("--linear", is_flag=True,
              help="Baseline: the weighted average of the curves at the aligned times and "
              "clock the mean finds, root not foot-fitted (as blend --linear).")
@click.option("--report", "report_path", help="Write a JSON report ('-' = stdout).")
@click.option("--html", "html_path", help="Write a page playing the mean and the inputs in step.")
@verbosity_options
def mean(inputs, weights, space, output, fmt, asf, fps, samples, no_foot_fit, linear,
         report_path, html_path, quiet, verbose):
    """Weighted Karcher mean of several motions (e.g. a typical walk), with its convergence.

    Inputs: files, folders or globs.  All need the same joints and channels.
    """
    from mocapgeo.cli.common import expand_inputs

    rep = reporter(quiet, verbose)
    if output == "-" and report_path == "-":
        raise click.UsageError("--report - and -o - cannot both use stdout")
    paths = expand_inputs(inputs)
    if weights and len(weights) != len(paths):
        raise click.UsageError(f"{len(weights)} weights for {len(paths)} inputs")
    from mocapgeo.blending.blend import is_cyclic
    from mocapgeo.blending.mean import mean_motion
    from mocapgeo.io import format_of, save

    f = format_of(output, fmt) if output != "-" or fmt else "bvh"
    motions = [_load(p, asf) for p in paths]
    chosen = space
    if space == "auto":
        chosen = "shape" if all(is_cyclic(m) for m in motions) else "open"
        rep.detail(f"space: {chosen}")
    res = mean_motion(motions, weights or None, space=chosen, samples=samples,
                      frame_time=None if fps is None else 1.0 / fps,
                      fit_feet=not (no_foot_fit or linear),
                      method="linear" if linear else "karcher")
    save(res.motion, output, f)
    r = res.report.to_dict()
    what = f"{chosen} space{', linear' if linear else ''}"
    rep.note(f"mean of {len(paths)} motion{'s' if len(paths) != 1 else ''} ({what}): "
             f"{r['iterations']} iterations, "
             f"{'converged' if r['converged'] else 'NOT converged'}, gradient "
             f"{r['gradient']:.2e}, cost {r['costs'][0]:.5f} -> {r['costs'][-1]:.5f}; "
             f"{r['frames']} frames -> {output}")
    for p, d in zip(paths, r["distances"]):
        rep.detail(f"  {p}: distance to the mean {d:.4f}")
    if report_path:
        from mocapgeo.io.atomic import write_text

        write_text(report_path, _json(dict(r, output=output)))
    if html_path:
        from mocapgeo.library.dataset import _display_names
        from mocapgeo.view.html import write
        from mocapgeo.view.pages import mean_page

        write(mean_page(motions, _display_names(paths), res.motion, r["distances"]), html_path)
    return 0
