"""Pieces shared by the sub-commands: options, input expansion, batches, messages."""

from __future__ import annotations

import glob
import os
import sys
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field

import click

from mocapgeo.errors import MocapError, printable

MOTION_EXTENSIONS = (".amc", ".bvh")


@dataclass
class Reporter:
    """Messages on stderr: ``-q`` silences notes, ``-v`` adds details; errors always shown."""

    verbosity: int = 0
    failures: list[str] = field(default_factory=list)

    def note(self, msg: str) -> None:
        if self.verbosity >= 0:
            click.echo(msg, err=True)

    def detail(self, msg: str) -> None:
        if self.verbosity > 0:
            click.echo(msg, err=True)

    def error(self, err: Exception | str) -> None:
        text = printable(str(err))
        self.failures.append(text)
        click.echo(f"mocapgeo: {text}", err=True)

    def console(self):
        """A rich Console on stderr (colour only on a terminal and without NO_COLOR)."""
        from rich.console import Console

        return Console(stderr=True, no_color=bool(os.environ.get("NO_COLOR")),
                       quiet=self.verbosity < 0)

    def progress_enabled(self) -> bool:
        return self.verbosity >= 0 and sys.stderr.isatty()


def verbosity_options(f):
    """``-q/--quiet`` and ``-v/--verbose`` -> ``verbosity`` (-1, 0, 1, ...)."""
    f = click.option("-v", "--verbose", "verbose", count=True, help="More messages.")(f)
    f = click.option("-q", "--quiet", is_flag=True, help="Only errors on stderr.")(f)
    return f


def reporter(quiet: bool, verbose: int) -> Reporter:
    return Reporter(-1 if quiet else verbose)


def jobs_option(f):
    return click.option("-j", "--jobs", type=click.IntRange(min=0), default=1, show_default=True,
                        help="Parallel workers (0 = one per core).")(f)


def keep_going_option(f):
    return click.option("--keep-going", is_flag=True,
                        help="Go on past a bad input and list the failures at the end.")(f)


def n_jobs(jobs: int) -> int:
    return os.cpu_count() or 1 if jobs == 0 else jobs


def expand_inputs(items: Iterable[str], extensions=MOTION_EXTENSIONS) -> list[str]:
    """Files, folders (their motion files) and globs -> sorted, de-duplicated paths.

    A name that matches nothing raises MocapError. '-' is kept as is (stdin).
    """
    out: list[str] = []
    for item in items:
        if item == "-":
            out.append(item)
            continue
        if os.path.isdir(item):
            found = sorted(os.path.join(item, f) for f in os.listdir(item)
                           if f.lower().endswith(extensions))
            if not found:
                raise MocapError("folder holds no motion files (.amc, .bvh)", item)
            out.extend(found)
        elif os.path.exists(item):
            out.append(item)
        else:
            matches = sorted(glob.glob(item))
            if not matches:
                raise MocapError("no such file", item)
            out.extend(m for m in matches if os.path.isdir(m) is False)
    seen, unique = set(), []
    for p in out:
        key = p if p == "-" else os.path.normpath(p)
        if key not in seen:
            seen.add(key)
            unique.append(p)
    return sorted(unique, key=lambda p: (os.path.basename(p), p)) if len(unique) > 1 else unique


def run_batch(paths: list[str], work: Callable[[str], None], rep: Reporter,
              keep_going: bool) -> int:
    """Run ``work(path)`` for each path; stop at the first MocapError unless ``keep_going``.

    Returns the exit status: 0 if all succeeded, 1 otherwise (the failures are reported).
    """
    for p in paths:
        try:
            work(p)
        except MocapError as e:
            rep.error(e.with_path(p))
            if not keep_going:
                return 1
    if rep.failures:
        if len(paths) > 1:
            rep.note(f"mocapgeo: {len(rep.failures)} of {len(paths)} inputs failed:")
            for f in rep.failures:
                rep.note(f"  {f}")
        return 1
    return 0


def asf_option(f):
    """``--asf FILE``: the skeleton of AMC inputs (default: the .asf beside each AMC)."""
    return click.option("--asf", type=click.Path(dir_okay=False),
                        help="Skeleton for AMC inputs (default: the .asf beside each AMC).")(f)


def motion_format_option(f):
    """``--format bvh|amc`` -> ``fmt``: the output format (default: from the extension, else bvh)."""
    return click.option("--format", "fmt", type=click.Choice(["bvh", "amc"], case_sensitive=False),
                        help="Output format (default: from the output's extension, else bvh).")(f)


class Progress:
    """A rich progress bar on stderr (only on a terminal), fed with (done, total)."""

    def __init__(self, rep, label: str):
        self.rep, self.label, self.bar, self.task = rep, label, None, None

    def __enter__(self):
        if self.rep.progress_enabled():
            from rich.progress import (
                BarColumn,
                MofNCompleteColumn,
                TextColumn,
                TimeElapsedColumn,
                TimeRemainingColumn,
            )
            from rich.progress import Progress as RichProgress

            self.bar = RichProgress(TextColumn(self.label), BarColumn(), MofNCompleteColumn(),
                                TimeElapsedColumn(), TimeRemainingColumn(),
                                console=self.rep.console(), transient=True)
            self.bar.start()
        return self

    def __call__(self, done: int, total: int) -> None:
        if self.bar is None:
            return
        if self.task is None:
            self.task = self.bar.add_task(self.label, total=total)
        self.bar.update(self.task, completed=done, total=total)

    def __exit__(self, *exc):
        if self.bar is not None:
            self.bar.stop()
        return False


class FiniteFloat(click.FloatRange):
    """click.FloatRange that also refuses nan and inf: a usage error (exit 2), like a value
    out of the range (which nan, comparing false with everything, would otherwise pass)."""

    def convert(self, value, param, ctx):
        import math

        rv = super().convert(value, param, ctx)
        if not math.isfinite(rv):
            self.fail(f"{value!r} is not a finite number", param, ctx)
        return rv
