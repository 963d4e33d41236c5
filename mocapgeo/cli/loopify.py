"""``mocapgeo loopify``: seamless loops of captured takes (closed-curve projection, C1 seam)."""

from __future__ import annotations

import os

import click

from mocapgeo.cli.common import (
    asf_option,
    expand_inputs,
    jobs_option,
    keep_going_option,
    motion_format_option,
    n_jobs,
    reporter,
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


def output_path(src: str, output: str | None, fmt: str | None, several: bool) -> str:
    """Where the loop of ``src`` goes: -o FILE, -o FOLDER/<stem>_loop.<ext>, or beside src."""
    ext = "." + (fmt or "bvh")
    stem = "stdin" if src == "-" else os.path.splitext(os.path.basename(src))[0]
    if output is None:
        folder = "." if src == "-" else os.path.dirname(src)
        return os.path.join(folder, stem + SUFFIX + ext)
    if several or os.path.isdir(output):
        return os.path.join(output, stem + SUFFIX + ext)
    return output


def _side_path(path: str | None, src: str, several: bool, ext: str) -> str | None:
    """--plot path of one input: the path itself, or FOLDER/<stem>_loop.<ext> for several."""
    if path is None:
        return None
    if several or os.path.isdir(path):
        stem = os.path.splitext(os.path.basename(src))[0]
        return os.path.join(path, stem + SUFFIX + ext)
    return path


def _load(src: str, asf: str | None):
    from mocapgeo.io import load

    return load(src, asf)


def process(src: str, opts: dict) -> dict:
    """Loop one input, write its outputs; returns the report (raises MocapError)."""
    from mocapgeo.io import format_of, save
    from mocapgeo.loop.loopify import loopify

    motion = _load(src, opts["asf"])
    dst = opts["dst"]
    fmt = format_of(dst, opts["fmt"]) if dst != "-" or opts["fmt"] else "bvh"
    start = parse_frame(opts["start"], motion.fps, "start", src)
    end = parse_frame(opts["end"], motion.fps, "end", src)
    result = loopify(motion, start=start, end=end, cycles=opts["cycles"],
                     in_place=opts["in_place"], smooth_seam=opts["seam"] == "c1")
    if opts["plot"]:
        from mocapgeo.plot.loop import plot_loop

        plot_loop(motion, result, opts["plot"])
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


@click.command("loopify")
@click.argument("inputs", nargs=-1, required=True)
@click.option("-o", "--output", help="Output file ('-' = stdout); a folder for several inputs. "
              "Default: <input>_loop.bvh beside each input.")
@motion_format_option
@asf_option
@click.option("--start", help="First frame of the loop: a frame (120) or seconds (1.5s).")
@click.option("--end", help="The frame the loop returns to (not written): frame or seconds.")
@click.option("--cycles", type=click.IntRange(min=1),
              help="Look for a window of this many gait cycles (default: the best one).")
@click.option("--in-place", is_flag=True,
              help="Leave out the root's travel and turn: the file loops as it stands.")
@click.option("--seam", type=click.Choice(["c1", "c0"]), default="c1", show_default=True,
              help="c1: also smooth the velocity across the seam; c0: closure only (paper).")
@click.option("--report", "report_path", help="Write the seam report as JSON ('-' = stdout).")
@click.option("--plot", "plot_path",
              help="Write a PNG of the seam before/after (a folder for several inputs).")
@click.option("--html", "html_path",
              help="Write a page playing the take and its loop (a folder for several inputs).")
@jobs_option
@keep_going_option
@verbosity_options
def loopify(inputs, output, fmt, asf, start, end, cycles, in_place, seam, report_path,
            plot_path, html_path, jobs, keep_going, quiet, verbose):
    """Make seamless loops of motion files (ASF/AMC or BVH) by projecting their curves onto
    the closed curves (paper Sec. 4.1) with a C1 seam.

    The loop window is found automatically (poses and velocities agree, whole gait cycles)
    unless --start/--end give it; the written file holds the frames start..end-1, so frame 0
    follows the last one.  The per-cycle root displacement is reported for chaining cycles.
    """
    import json

    rep = reporter(quiet, verbose)
    paths = expand_inputs(inputs)
    several = len(paths) > 1
    if several and output == "-":
        raise click.UsageError("-o - (stdout) takes one input only")
    if several and output and os.path.exists(output) and not os.path.isdir(output):
        raise click.UsageError(f"-o {output}: several inputs need a folder")
    if several and output:
        os.makedirs(output, exist_ok=True)
    if several and plot_path:
        os.makedirs(plot_path, exist_ok=True)
    if several and html_path:
        os.makedirs(html_path, exist_ok=True)
    if report_path == "-" and output == "-":
        raise click.UsageError("--report - and -o - cannot both use stdout")
    if plot_path:
        import importlib.util

        if importlib.util.find_spec("matplotlib") is None:
            raise click.UsageError("--plot needs matplotlib (pip install 'mocapgeo[plot]')")
    if report_path and report_path != "-":
        _check_writable(report_path, "--report")
    base = {"asf": asf, "fmt": fmt, "start": start, "end": end, "cycles": cycles,
            "in_place": in_place, "seam": seam}
    tasks = [(p, dict(base, dst=output_path(p, output, fmt, several),
                      plot=_side_path(plot_path, p, several, ".png"),
                      html=_side_path(html_path, p, several, ".html"))) for p in paths]
    workers = min(n_jobs(jobs), len(tasks))
    reports: list[dict] = []
    outcomes = []
    if workers > 1:
        from concurrent.futures import ProcessPoolExecutor

        pool = ProcessPoolExecutor(workers)
        try:
            for outcome in pool.map(_process_entry, tasks):
                outcomes.append(outcome)
                if outcome[1] is not None and not keep_going:
                    break  # inputs not yet started are cancelled below
        finally:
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

        data = reports[0] if not several else reports
        write_text(report_path, json.dumps(data, indent=2) + "\n")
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


def _summary(rep, src: str, r: dict, table: bool) -> None:
    """One line per input, and the before/after table (rich, on stderr)."""
    w = r["window"]
    cyc = f", {w['cycles']} cycle{'s' if w['cycles'] != 1 else ''}" if w["cycles"] else ""
    rep.note(f"{src}: loop of frames {w['start']}..{w['end'] - 1} ({w['frames']} frames, "
             f"{w['seconds']:.3g} s{cyc}, {w['chosen']}) -> {r['output']}")
    if not table or rep.verbosity < 0:
        return
    from rich.table import Table

    t = Table(title="seam", show_edge=False, header_style="bold")
    t.add_column("measure")
    t.add_column("before", justify="right")
    t.add_column("after", justify="right")
    b, a = r["before"], r["after"]

    def row(label, key, fmt="{:.3g}"):
        vb, va = b[key], a[key]
        t.add_row(label, "-" if vb is None else fmt.format(vb),
                  "-" if va is None else fmt.format(va))

    row("pose gap, max (deg, eq. 10)", "pose_gap_max_deg")
    row("velocity gap (deg/s, eq. 11)", "velocity_gap_deg_s")
    row("seam jerk / median inside", "jerk_ratio", "{:.2f}")
    row("world gap, max (eq. 12)", "world_gap_max")
    row("world seam step / median step", "world_step_ratio", "{:.2f}")
    c, root = r["change"], r["root"]
    t.add_row("angle change RMS / max (deg)", "",
              f"{c['rms_deg']:.2f} / {c['max_deg']:.2f}")
    dx, dz = root["displacement"]
    t.add_row("root per cycle (x, z; turn deg)", "",
              f"{dx:.4g}, {dz:.4g}; {root['turn_deg']:.3g}")
    rep.console().print(t)
