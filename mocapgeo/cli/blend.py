"""``mocapgeo blend`` and ``mocapgeo mean``: geodesic blends and means of motions."""

from __future__ import annotations

import importlib.util
import json
import os
import sys

import click

from mocapgeo import __version__
from mocapgeo.cli.common import (
    FiniteFloat,
    asf_option,
    examples,
    expand_inputs,
    force_option,
    is_folder,
    joint_map_option,
    kernels_notice,
    make_folders,
    motion_format,
    motion_format_option,
    refuse_inputs_as_outputs,
    reporter,
    verbosity_options,
)
from mocapgeo.cli.loopify import parse_frame
from mocapgeo.errors import MocapError

SPACE_CHOICES = ["auto", "open", "closed", "shape"]
#: "format" of the --report files of blend and mean (docs/formats.md)
BLEND_TAG, MEAN_TAG = "mocapgeo-blend-report", "mocapgeo-mean-report"
#: placeholder for the blend parameter in an -o pattern
S_FIELD = "{s}"


def _load(src: str, asf: str | None):
    """A motion file, or a BVH read from stdin for '-'."""
    if src == "-":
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
    from mocapgeo.blending.blend import auto_space

    chosen = auto_space([a, b])
    rep.detail(f"space: {chosen} ({'both inputs are cyclic' if chosen == 'shape' else 'not both inputs are cyclic'})")
    return chosen


def _loop_text(name: str, cut: dict) -> str:
    """'A frames 66..203 (1 cycle(s))', or '... played 2 times' for a repeated cycle."""
    w = cut["window"]
    times = f" played {cut['repeats']} times" if cut.get("repeats", 1) > 1 else ""
    return f"{name} frames {w[0]}..{w[1] - 1}{times} ({cut['cycles']} cycle(s))"


def _s_text(s: float) -> str:
    return f"{s:.2f}"


def output_paths(a_path: str, b_path: str, s_values, output: str | None, fmt: str
                 ) -> list[str]:
    """One path per s by the output rule of every command (mocapgeo.cli.common), with {s} the
    placeholder of several -s; the default name is A_B_s0.50.<fmt>, beside A."""
    stem = "_".join("stdin" if p == "-" else os.path.splitext(os.path.basename(p))[0]
                    for p in (a_path, b_path))
    names = [f"{stem}_s{_s_text(s)}.{fmt}" for s in s_values]
    if output is None:
        folder = "." if a_path == "-" else os.path.dirname(a_path)
        return [os.path.join(folder, n) for n in names]
    if S_FIELD in output:
        return [output.replace(S_FIELD, _s_text(s)) for s in s_values]
    if is_folder(output):
        return [os.path.join(output, n) for n in names]
    if len(s_values) > 1:
        raise click.UsageError(f"-o {output}: several -s values need an existing folder or a "
                               f"pattern holding {S_FIELD}, e.g. -o blend_{S_FIELD}.bvh")
    return [output]


def _window(text: str | None, fps: float, name: str, path: str):
    """'START:END' (frames, or seconds with 's') -> (start, end) frames, or None."""
    if text is None:
        return None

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
    from mocapgeo.view.html import json_ready

    return json.dumps(json_ready(data), indent=2) + "\n"


def _check_plot(path: str | None) -> None:
    if path and importlib.util.find_spec("matplotlib") is None:
        raise click.UsageError("--plot needs matplotlib (pip install 'mocapgeo[plot]')")


@click.command("blend", epilog=examples(
    "mocapgeo blend walk.bvh run.bvh -s 0.5            # -> walk_run_s0.50.bvh",
    "mocapgeo blend walk.bvh run.bvh -s 0.25 -s 0.75 -o jog_{s}.bvh",
    "mocapgeo blend 16_15.amc 16_35.amc -s 0.5 --plot strip.png --report blend.json"))
@click.argument("a_path", metavar="A")
@click.argument("b_path", metavar="B")
@click.option("-s", "s_values", type=FiniteFloat(), multiple=True, required=True,
              help="Blend parameter (0 = A, 1 = B); repeat for several blends.")
@click.option("--space", type=click.Choice(SPACE_CHOICES), default="auto", show_default=True,
              help="open: whole takes, start to end; closed: loops of whole cycles; shape: "
                   "loops, with B's start and timing matched to A's first; auto: shape if both "
                   "takes repeat (walks, runs), else open.")
@click.option("--linear", is_flag=True,
              help="Plain linear blend of the joint angles at equal normalized time (baseline).")
@click.option("-o", "--output", help="Output file ('-' = stdout); with several -s an "
              "existing folder or a pattern holding {s}.  Default: A_B_s0.50.bvh beside A.")
@motion_format_option
@asf_option
@joint_map_option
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
@force_option
@verbosity_options
def blend(a_path, b_path, s_values, space, linear, output, fmt, asf, skeleton_choice, fps,
          samples, window_a, window_b, cycles_text, no_foot_fit, report_path, plot_path,
          html_path, joint_map, force, quiet, verbose):
    """Blend motion A into motion B: -s 0 is A, -s 1 is B, -s 0.5 halfway (a walk and a run
    give a jog).

    One output per -s.  The two are matched in time first (step with step), the duration is
    blended, and the output has A's frame rate (or --fps).  The root's speed and turning are
    blended, then fitted so that feet on the ground do not slide.  Walks and runs blend into
    a loop (see --space).  A or B may be '-' (BVH on stdin).
    """
    rep = reporter(quiet, verbose)
    s_list = list(s_values)
    if a_path == "-" and b_path == "-":
        raise click.UsageError("only one of A and B can be read from stdin ('-')")
    if output == "-" and len(s_list) > 1:
        raise click.UsageError("-o - (stdout) takes one -s only")
    if output and not is_folder(output):
        fmt = motion_format(output, fmt)    # a file's or a pattern's extension
    fmt = (fmt or "bvh").lower()
    if output == "-" and report_path == "-":
        raise click.UsageError("--report - and -o - cannot both use stdout")
    _check_plot(plot_path)
    cycles = _cycles(cycles_text)
    dsts = output_paths(a_path, b_path, s_list, output, fmt)
    if len({os.path.normpath(d) for d in dsts}) != len(dsts):
        raise click.UsageError("two -s values give the same output file")
    refuse_inputs_as_outputs([("-o", d) for d in dsts] + [("--report", report_path),
                              ("--plot", plot_path), ("--html", html_path)], [a_path, b_path],
                             asf, force)
    make_folders(dsts + [report_path, plot_path, html_path])
    from mocapgeo.blending.blend import blend as run_blend
    from mocapgeo.body.roles import load_joint_map
    from mocapgeo.io import save

    fmts = [fmt] * len(dsts)
    roles = load_joint_map(joint_map)
    kernels_notice(rep)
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
                    cycles=cycles, joint_map=roles)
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

        write_text(report_path, _json(dict(report, format=BLEND_TAG, version=__version__)))
    if plot_path:
        from mocapgeo.plot.blend import plot_blend

        name_a, name_b = (os.path.basename(p) if p != "-" else "stdin" for p in (a_path, b_path))
        rows = [(f"A = {name_a} (s = 0)", ends[0])]
        rows += [(f"s = {_s_text(s)}", mo) for s, mo in zip(s_list, res.motions)]
        how = "linear blend" if linear else f"{chosen} blend"
        plot_blend(rows + [(f"B = {name_b} (s = 1)", ends[1])], plot_path,
                   title=f"{name_a} -> {name_b}: {how}")
    if html_path:
        from mocapgeo.view.html import write
        from mocapgeo.view.pages import blend_page

        names = tuple("stdin" if p == "-" else os.path.splitext(os.path.basename(p))[0]
                      for p in (a_path, b_path))
        write(blend_page(ends[0], res.motions, ends[1], s_list, names), html_path)
    return 0


@click.command("mean", epilog=examples(
    "mocapgeo mean walks/*.bvh -o typical_walk.bvh",
    "mocapgeo mean a.bvh b.bvh c.bvh -w 1 -w 1 -w 2 --report mean.json"))
@click.argument("inputs", nargs=-1, required=True)
@click.option("-w", "--weight", "weights", type=FiniteFloat(min=0), multiple=True,
              help="Weight of each input, in order (default: equal).")
@click.option("--space", type=click.Choice(SPACE_CHOICES), default="auto", show_default=True,
              help="open, closed or shape (as for blend); auto: shape if every take repeats "
                   "(walks, runs), else open.")
@click.option("-o", "--output",
              help="Output file ('-' = stdout) or an existing folder.  Default: "
                   "<first input>_mean.bvh beside the first input.")
@motion_format_option
@asf_option
@joint_map_option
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
@force_option
@verbosity_options
def mean(inputs, weights, space, output, fmt, asf, fps, samples, no_foot_fit, linear,
         report_path, html_path, joint_map, force, quiet, verbose):
    """The average of several motions (e.g. a typical walk from many takes), each matched
    in time to the others first; -w makes some count more.

    Inputs: files, folders or globs; inputs of other skeletons are retargeted onto the first's
    by body roles (docs/bodies.md).  The summary says how far each take is from the mean and
    whether the averaging settled (converged).
    """
    rep = reporter(quiet, verbose)
    if output == "-" and report_path == "-":
        raise click.UsageError("--report - and -o - cannot both use stdout")
    paths = expand_inputs(inputs)
    if weights and len(weights) != len(paths):
        raise click.UsageError(f"{len(weights)} weights for {len(paths)} inputs")
    from mocapgeo.blending.blend import auto_space
    from mocapgeo.blending.mean import mean_motion
    from mocapgeo.body.roles import load_joint_map
    from mocapgeo.io import save

    roles = load_joint_map(joint_map)
    if output and not is_folder(output):
        fmt = motion_format(output, fmt)
    f = (fmt or "bvh").lower()
    first = "stdin" if paths[0] == "-" else os.path.splitext(os.path.basename(paths[0]))[0]
    name = f"{first}_mean.{f}"
    if output is None:
        output = os.path.join("." if paths[0] == "-" else os.path.dirname(paths[0]), name)
    elif is_folder(output):
        output = os.path.join(output, name)
    refuse_inputs_as_outputs([("-o", output), ("--report", report_path), ("--html", html_path)],
                             paths, asf, force)
    make_folders([output, report_path, html_path])
    kernels_notice(rep)
    motions = [_load(p, asf) for p in paths]
    chosen = space
    if space == "auto":
        chosen = auto_space(motions)
        rep.detail(f"space: {chosen}")
    res = mean_motion(motions, weights or None, space=chosen, samples=samples,
                      frame_time=None if fps is None else 1.0 / fps,
                      fit_feet=not (no_foot_fit or linear),
                      method="linear" if linear else "karcher", joint_map=roles)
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

        write_text(report_path, _json(dict(r, output=output, format=MEAN_TAG,
                                           version=__version__)))
    if html_path:
        from mocapgeo.library.dataset import _display_names
        from mocapgeo.view.html import write
        from mocapgeo.view.pages import mean_page

        write(mean_page(motions, _display_names(paths), res.motion, r["distances"]), html_path)
    return 0
