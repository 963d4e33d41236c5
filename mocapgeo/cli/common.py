"""Pieces shared by the sub-commands: options, input expansion, batches, messages."""

from __future__ import annotations

import glob
import importlib.util
import math
import os
import sys
import warnings
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field

import click

from mocapgeo.errors import MocapError, MocapWarning, printable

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

    def table(self, title: str, header: tuple[str, ...], rows: list[tuple[str, ...]]) -> None:
        """A table on stderr: rich on a terminal, plain aligned text otherwise (logs, pipes);
        the columns after the first are right-aligned."""
        if self.verbosity < 0:
            return
        if sys.stderr.isatty():
            from rich.table import Table

            t = Table(title=title, show_edge=False, header_style="bold")
            t.add_column(header[0])
            for h in header[1:]:
                t.add_column(h, justify="right")
            for r in rows:
                t.add_row(*r)
            self.console().print(t)
            return
        widths = [max(len(str(x)) for x in col) for col in zip(header, *rows)]
        click.echo(f"{title}:", err=True)
        for r in (header, *rows):
            cells = [str(r[0]).ljust(widths[0])] + [str(x).rjust(w)
                                                    for x, w in zip(r[1:], widths[1:])]
            click.echo("  " + "  ".join(cells).rstrip(), err=True)

    def summary(self, text: str) -> None:
        """The closing line of a long command, for logs: shown when stderr is not a terminal
        (a terminal saw the progress bar)."""
        if self.verbosity >= 0 and not sys.stderr.isatty():
            click.echo(f"mocapgeo: {text}", err=True)


def examples(*lines: str) -> str:
    """A click epilog: 'Examples:' and the command lines as given (``\\b``: not re-wrapped)."""
    return "\b\nExamples:\n" + "\n".join("  " + ln for ln in lines)


#: the numba kernels of the alignment (compiled on first use, then cached by numba)
KERNELS = "mocapgeo.manifold._dp"
#: kernels whose compilation is most of the first run's wait
SLOW_KERNELS = ("dp_warp_kernel", "warp_objective")


def kernels_cached(module: str = KERNELS, kernels: Iterable[str] = SLOW_KERNELS) -> bool:
    """Whether numba's cache holds an index (``<module>.<kernel>-<line>.py311.nbi``) newer than
    the kernels' source for each of ``kernels``, in any place numba keeps it: ``__pycache__``
    beside the source, ``$NUMBA_CACHE_DIR`` or the user's cache folder."""
    spec = importlib.util.find_spec(module)
    if spec is None or not spec.origin:
        return True
    source = spec.origin
    base = os.path.splitext(os.path.basename(source))[0]
    try:
        stamp = os.stat(source).st_mtime
    except OSError:
        return True
    tag = f"py{sys.version_info.major}{sys.version_info.minor}"
    roots = [os.path.join(os.path.dirname(source), "__pycache__")]
    roots += [r for r in (os.environ.get("NUMBA_CACHE_DIR"),
                          os.path.join(os.path.expanduser("~"), ".cache", "numba")) if r]
    for kernel in kernels:
        found = False
        for root in roots:
            pattern = os.path.join(glob.escape(root), "**", f"{base}.{kernel}-*.{tag}.nbi")
            if any(os.path.getmtime(p) >= stamp
                   for p in glob.glob(pattern, recursive=True)):
                found = True
                break
        if not found:
            return False
    return True


def kernels_notice(rep: Reporter) -> None:
    """One line on stderr before the first run compiles the alignment kernels (a wait of
    about 20 s that would otherwise look like a hang)."""
    if rep.verbosity >= 0 and not kernels_cached():
        rep.note("mocapgeo: compiling kernels (first run only, ~20 s)")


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


def joint_map_option(f):
    """``--joint-map FILE``: joints named by role where the role finder does not know them."""
    return click.option("--joint-map", type=click.Path(dir_okay=False), default=None,
                        help="TSV 'joint<TAB>role' naming joints the role finder does not "
                        "know (see docs/bodies.md).")(f)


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

    name = "float"

    def _describe_range(self) -> str:
        return "" if self.min is None and self.max is None else super()._describe_range()

    def convert(self, value, param, ctx):
        rv = super().convert(value, param, ctx)
        if not math.isfinite(rv):
            self.fail(f"{value!r} is not a finite number", param, ctx)
        return rv


# ---- outputs: one rule for every command ------------------------------------------------
#
# * no -o: a name made from the input, beside the input ('-' input: in the current folder);
# * ``-o -``: standard output, for one output only;
# * a pattern holding {stem} (input name without extension) or {name} (with it): filled in per
#   input, its folder created;
# * an existing folder, or a name ending in '/': the default names inside it (created if
#   needed);
# * any other name: a file, for one output only; several outputs need a folder or a pattern
#   (a usage error otherwise: a folder is never made from a file name).
# The motion format is --format, else the extension (.bvh, .amc), else BVH when there is none;
# another extension is a usage error.  An output that is one of the inputs, or an AMC input's
# skeleton, is refused (usage error) unless --force.  Usage errors exit 2; a folder that cannot
# be created is a one-line error, exit 1.

#: placeholders an output pattern may use, e.g. ``-o out/{stem}_loop.bvh``
PLACEHOLDERS = ("{stem}", "{name}")
#: motion formats by extension
MOTION_FORMATS = ("bvh", "amc")


def is_pattern(output: str) -> bool:
    return any(p in output for p in PLACEHOLDERS)


def is_folder(output: str) -> bool:
    """An existing folder, or a name ending in a path separator (a folder to create)."""
    return output != "-" and (os.path.isdir(output) or output.endswith(("/", os.sep)))


def motion_format(path: str, fmt: str | None, option: str = "-o") -> str:
    """'bvh' or 'amc' written to ``path``: ``fmt`` (--format), else the extension, else BVH
    when the name has none.  Another extension is a usage error (exit 2)."""
    if fmt:
        return fmt.lower()
    if path == "-":
        return "bvh"
    ext = os.path.splitext(os.path.basename(path))[1].lower().lstrip(".")
    if not ext:
        return "bvh"
    if ext not in MOTION_FORMATS:
        raise click.UsageError(f"{option} {path}: unknown motion format '.{ext}' "
                               "(use .bvh or .amc, or --format)")
    return ext


def _stem_name(src: str) -> tuple[str, str]:
    base = "stdin" if src == "-" else os.path.basename(src)
    return os.path.splitext(base)[0], base


def output_paths(sources: list[str], output: str | None, default_name: Callable[[str], str], *,
                 option: str = "-o") -> list[str]:
    """One output path per source by the rule above; ``default_name(src)`` is the file name
    used beside the input or inside a folder (e.g. ``16_35_loop.bvh``).  Usage errors (exit 2):
    several outputs into one file or stdout, two sources onto one file."""
    several = len(sources) > 1
    if output is None:
        outs = [os.path.join("." if s == "-" else os.path.dirname(s), default_name(s))
                for s in sources]
    elif output == "-":
        if several:
            raise click.UsageError(f"{option} - (stdout) takes one output only; "
                                   f"{len(sources)} need a folder or a pattern with {{stem}}")
        outs = ["-"]
    elif is_pattern(output):
        outs = []
        for s in sources:
            stem, name = _stem_name(s)
            outs.append(output.replace("{stem}", stem).replace("{name}", name))
    elif is_folder(output):
        outs = [os.path.join(output, default_name(s)) for s in sources]
    elif several:
        raise click.UsageError(
            f"{option} {output}: {len(sources)} outputs need an existing folder or a pattern "
            f"such as {os.path.join(os.path.dirname(output), '{stem}' + _suffix(output))}")
    else:
        outs = [output]
    norm = [os.path.normpath(o) for o in outs if o != "-"]
    if len(set(norm)) != len(norm):
        raise click.UsageError(f"{option} {output}: several inputs would be written to the same "
                               "file; use a pattern with {name}")
    return outs


def _suffix(output: str) -> str:
    return os.path.splitext(output)[1] or ".bvh"


def make_folders(paths: Iterable[str | None]) -> None:
    """Create the folders the outputs go into; one-line MocapError (exit 1) when one cannot be."""
    for d in sorted({os.path.dirname(p) for p in paths if p and p != "-"} - {""}):
        try:
            os.makedirs(d, exist_ok=True)
        except OSError as e:
            raise MocapError(f"cannot create the folder: {e.strerror or e}", d) from None
        except ValueError as e:  # an embedded NUL byte
            raise MocapError(f"cannot create the folder: {e}", repr(d)) from None


def _identity(path: str):
    try:
        st = os.stat(path)
        return (st.st_dev, st.st_ino)
    except (OSError, ValueError):
        return os.path.realpath(path)


def skeleton_files(inputs: Iterable[str], asf: str | None) -> list[str]:
    """The ASF files the AMC inputs read (``asf``, or the one found beside each AMC)."""
    from mocapgeo.io import find_asf

    found = [asf] if asf else []
    for p in inputs:
        if p != "-" and p.lower().endswith(".amc") and not asf:
            try:
                found.append(find_asf(p))
            except MocapError:
                pass
    return found


def refuse_inputs_as_outputs(outputs: Iterable[tuple[str, str | None]], inputs: Iterable[str],
                             asf: str | None = None, force: bool = False) -> None:
    """Usage error (exit 2) when an output (option, path) is one of the inputs or an AMC input's
    skeleton: it would be overwritten.  ``force`` allows it."""
    if force:
        return
    inputs = [p for p in inputs if p != "-"]
    protected = {}
    for p in inputs:
        protected.setdefault(_identity(p), ("input", p))
    for p in skeleton_files(inputs, asf):
        protected.setdefault(_identity(p), ("skeleton", p))
    for option, out in outputs:
        if not out or out == "-":
            continue
        hit = protected.get(_identity(out))
        if hit:
            raise click.UsageError(f"{option} {out} is the {hit[0]} {hit[1]}: it would be "
                                   "overwritten (use another name, or --force)")


def force_option(f):
    """``--force``: allow an output to replace one of the inputs (or their skeleton)."""
    return click.option("--force", is_flag=True,
                        help="Allow an output to replace one of the inputs or their skeleton.")(f)


def show_mocap_warnings() -> None:
    """Show :class:`MocapWarning` as one line ``mocapgeo: warning: ...`` on stderr (each
    message once); other warnings as Python shows them."""
    shown = warnings.showwarning

    def show(message, category, filename, lineno, file=None, line=None):
        if issubclass(category, MocapWarning):
            say(f"mocapgeo: warning: {printable(str(message))}")
        else:
            shown(message, category, filename, lineno, file, line)

    warnings.showwarning = show


def say(message: str) -> None:
    """A message on stderr; a stderr that cannot take it is ignored."""
    try:
        click.echo(message, err=True)
    except OSError:
        pass
