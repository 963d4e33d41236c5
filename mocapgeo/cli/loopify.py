"""``mocapgeo loopify``: seamless loops of captured takes (closed-curve projection, C1 seam)."""

from __future__ import annotations

import importlib.util
import json
import os
import time

import click

from mocapgeo import __version__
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
    show_mocap_warnings,
    verbosity_options,
)
from mocapgeo.errors import MocapError

#: suffix of the default output name: run.amc -> run_loop.bvh
SUFFIX = "_loop"


def parse_frame(text: str | None, fps: float, what: str, path: str) -> int | None:
    """'120' -> frame 120; '1.5s' -> the frame nearest 1.5 seconds; None stays None."""
    if text is None:
        return None
    t = text.strip().lower()
    try:
        if t.endswith("s"):
            value = float(t[:-1])
            if not value >= 0 or value == float("inf"):
                raise ValueError
            return round(value * fps)
        value = int(t)
        if value < 0:
            raise ValueError
        return value
    except ValueError:
        raise MocapError(f"--{what} {text!r}: give a frame number (120) or seconds (1.5s)",
                         path) from None


def _default_name(ext: str):
    """``run.amc`` -> ``run_loop<ext>``."""
    def name(src: str) -> str:
        stem = "stdin" if src == "-" else os.path.splitext(os.path.basename(src))[0]
        return stem + SUFFIX + ext
    return name


def _load(src: str, asf: str | None):
    from mocapgeo.io import load

    return load(src, asf)


def process(src: str, opts: dict) -> dict:
    """Loop one input, write its outputs; returns the report (raises MocapError)."""
    from mocapgeo.io import save
    from mocapgeo.loop.loopify import loopify

    motion = _load(src, opts["asf"])
    dst, fmt = opts["dst"], opts["fmt"]
    start = parse_frame(opts["start"], motion.fps, "start", src)
    end = parse_frame(opts["end"], motion.fps, "end", src)
    result = loopify(motion, start=start, end=end, cycles=opts["cycles"],
                     in_place=opts["in_place"], smooth_seam=opts["seam"] == "c1")
    if opts["plot"]:
        from mocapgeo.plot.loop import plot_loop

        plot_loop(motion, result, opts["plot"], source=src)
    if opts["html"]:
        from mocapgeo.view.html import write
        from mocapgeo.view.pages import loop_page

        label = "stdin" if src == "-" else os.path.splitext(os.path.basename(src))[0]
        write(loop_page(motion, result, label), opts["html"])
    save(result.motion, dst, fmt)     # last: a plot or page that fails leaves no loop behind
    return dict(result.report.to_dict(), output=dst)


def _process_entry(args):
    """Process-pool entry: (src, opts) -> (report, None) or (None, error text)."""
    src, opts = args
    try:
        return process(src, opts), None
    except MocapError as e:
        return None, str(e.with_path(src))


@click.command("loopify", epilog=examples(
    "mocapgeo loopify run.bvh                          # -> run_loop.bvh",
    "mocapgeo loopify walk.amc --in-place --plot seam.png",
    "mocapgeo loopify takes/*.bvh -o loops/ -j 0 --report loops.json"))
@click.argument("inputs", nargs=-1, required=True)
@click.option("-o", "--output",
              help="Output file ('-' = stdout); for several inputs an existing folder or a "
                   "pattern such as out/{stem}_loop.bvh.  Default: <input>_loop.bvh beside "
                   "each input.")
@motion_format_option
@asf_option
@click.option("--start", help="First frame of the loop: a frame (120) or seconds (1.5s).")
@click.option("--end", help="The frame the loop returns to (not written): frame or seconds.")
@click.option("--cycles", type=click.IntRange(min=1),
              help="Look for a window of this many gait cycles (default: the best one).")
@click.option("--in-place", is_flag=True,
              help="Leave out the root's travel and turn: the file loops as it stands.")
@click.option("--seam", type=click.Choice(["c1", "c0"]), default="c1", show_default=True,
              help="c1: match poses and speeds across the seam; c0: poses only.")
@click.option("--report", "report_path", help="Write the seam report as JSON ('-' = stdout).")
@click.option("--plot", "plot_path",
              help="Write a PNG of the seam before/after (for several inputs a folder or a "
                   "pattern such as plots/{stem}.png).")
@click.option("--html", "html_path",
              help="Write a page playing the take and its loop (for several inputs a folder "
                   "or a pattern such as pages/{stem}.html).")
@jobs_option
@keep_going_option
@force_option
@verbosity_options
def loopify(inputs, output, fmt, asf, start, end, cycles, in_place, seam, report_path,
            plot_path, html_path, jobs, keep_going, force, quiet, verbose):
    """Make takes loop seamlessly (ASF/AMC or BVH): no pop in pose or speed where the last
    frame runs into the first.

    The loop is cut where poses and speeds agree, over whole steps of a walk or run, unless
    --start/--end give it; what is left of the mismatch is spread over the whole loop.  The
    file holds the frames start..end-1, so frame 0 follows the last one.  The root's travel
    and turn per cycle are printed (and reported) for chaining cycles in a game engine;
    --in-place removes them.
    """
    t0 = time.perf_counter()
    rep = reporter(quiet, verbose)
    paths = expand_inputs(inputs)
    several = len(paths) > 1
    if report_path == "-" and output == "-":
        raise click.UsageError("--report - and -o - cannot both use stdout")
    if plot_path and importlib.util.find_spec("matplotlib") is None:
        raise click.UsageError("--plot needs matplotlib (pip install 'mocapgeo[plot]')")
    if output and not is_folder(output):
        fmt = motion_format(output, fmt)    # a file's or a pattern's extension
    fmt = (fmt or "bvh").lower()
    dsts = output_paths(paths, output, _default_name("." + fmt))
    plots = (output_paths(paths, plot_path, _default_name(".png"), option="--plot")
             if plot_path else [None] * len(paths))
    if report_path and is_folder(report_path):
        raise click.UsageError(f"--report {report_path}: give a file (one JSON for all inputs)")
    htmls = (output_paths(paths, html_path, _default_name(".html"), option="--html")
             if html_path else [None] * len(paths))
    refuse_inputs_as_outputs([("-o", d) for d in dsts] + [("--plot", p) for p in plots]
                             + [("--html", h) for h in htmls]
                             + [("--report", report_path)], paths, asf, force)
    if report_path and report_path != "-":
        _check_writable(report_path, "--report")
    make_folders(dsts + plots + htmls)
    base = {"asf": asf, "fmt": fmt, "start": start, "end": end, "cycles": cycles,
            "in_place": in_place, "seam": seam}
    tasks = [(p, dict(base, dst=d, plot=pl, html=h))
             for p, d, pl, h in zip(paths, dsts, plots, htmls)]
    workers = min(n_jobs(jobs), len(tasks))
    reports: list[dict] = []
    outcomes = []
    if workers > 1:
        from mocapgeo.library.workers import stop_pool, worker_pool

        pool = worker_pool(workers, show_mocap_warnings, fork=True)
        try:
            for outcome in pool.map(_process_entry, tasks):
                outcomes.append(outcome)
                if outcome[1] is not None and not keep_going:
                    break  # inputs not yet started are cancelled below
        except BaseException:
            stop_pool(pool)           # interrupted: the inputs in flight are not waited for
            raise
        pool.shutdown(wait=True, cancel_futures=True)
    else:
        for t in tasks:
            outcomes.append(_process_entry(t))
            if outcomes[-1][1] is not None and not keep_going:
                break
    for (src, opts), (report, error) in zip(tasks, outcomes):
        if error is not None:
            rep.error(error)
            if not keep_going:
                break
            continue
        reports.append(report)
        _summary(rep, src, report, table=not several or verbose > 0)
    if report_path and reports:
        from mocapgeo.io.atomic import write_text

        write_text(report_path, json.dumps(loop_report_document(reports, several), indent=2)
                   + "\n")
    if several:
        rep.summary(f"looped {len(reports)} of {len(paths)} inputs in "
                    f"{time.perf_counter() - t0:.1f} s")
    if rep.failures:
        if several:
            rep.note(f"mocapgeo: {len(rep.failures)} of {len(paths)} inputs failed")
        return 1
    return 0


def _check_writable(path: str, option: str) -> None:
    """Refuse, before any loop is written, an output whose folder is missing or read-only
    (all or nothing: a report that cannot be written leaves no loop behind)."""
    folder = os.path.dirname(os.path.abspath(path))
    if os.path.isdir(path):
        raise MocapError(f"{option}: is a folder, not a file", path)
    if not os.path.isdir(folder):
        raise MocapError(f"{option}: no such folder {folder}", path)
    if not os.access(folder, os.W_OK):
        raise MocapError(f"{option}: the folder {folder} is not writable", path)


#: "format" of a --report file: one input's report, and the list of several inputs' reports
REPORT_TAG, REPORTS_TAG = "mocapgeo-loop-report", "mocapgeo-loop-reports"


def loop_report_document(reports: list[dict], several: bool) -> dict:
    """The --report JSON (docs/formats.md): one input's report, or ``{"loops": [...]}``."""
    if several:
        return {"format": REPORTS_TAG, "version": __version__,
                "loops": [dict(r, format=REPORT_TAG, version=__version__) for r in reports]}
    return dict(reports[0], format=REPORT_TAG, version=__version__)


def _summary(rep, src: str, r: dict, table: bool) -> None:
    """One line per input, and the before/after table on stderr (rich on a terminal, plain
    text in a log)."""
    w = r["window"]
    cyc = f", {w['cycles']} cycle{'s' if w['cycles'] != 1 else ''}" if w["cycles"] else ""
    rep.note(f"{src}: loop of frames {w['start']}..{w['end'] - 1} ({w['frames']} frames, "
             f"{w['seconds']:.3g} s{cyc}, {w['chosen']}) -> {r['output']}")
    if not table or rep.verbosity < 0:
        return
    b, a = r["before"], r["after"]

    def row(label, key, fmt="{:.3g}"):
        vb, va = b[key], a[key]
        return (label, "-" if vb is None else fmt.format(vb),
                "-" if va is None else fmt.format(va))

    c, root = r["change"], r["root"]
    dx, dz = root["displacement"]
    rows = [row("pose gap, max (deg)", "pose_gap_max_deg"),
            row("speed gap (deg/s)", "velocity_gap_deg_s"),
            row("seam jerk / median inside", "jerk_ratio", "{:.2f}"),
            row("joint position gap, max (body heights)", "world_gap_max_heights"),
            row("joint seam step / median step", "world_step_ratio", "{:.2f}"),
            row("joint seam acceleration / median", "world_accel_ratio", "{:.2f}"),
            ("pose change RMS / max (body heights)", "",
             (f"{c['pose_rms_heights']:.3f} / {c['pose_max_heights']:.3f}"
             f" ({c['worst_pose_point']})")),
            ("angle change RMS / max (deg)", "", f"{c['rms_deg']:.2f} / {c['max_deg']:.2f}"),
            ("root per cycle (x, z; turn deg)", "",
             f"{dx:.4g}, {dz:.4g}; {root['turn_deg']:.3g}")]
    rep.table("seam", ("measure", "before", "after"), rows)
