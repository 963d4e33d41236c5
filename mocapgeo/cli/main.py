"""``mocapgeo`` command group: lazy sub-commands, shared conventions, error reporting.

Conventions (every sub-command): messages and progress on stderr (rich, only on a terminal,
honouring NO_COLOR), data on stdout with ``-o -``, exit 0 / 1 (some input failed) / 2 (usage),
one line ``path:line: what is wrong`` per bad input, no traceback unless ``--debug``.
"""

from __future__ import annotations

import importlib
import importlib.util
import sys

from mocapgeo.threads import single_blas_thread

single_blas_thread()              # before numpy is first imported (mocapgeo.threads says why)

import os
import signal
import threading

import click

from mocapgeo import __version__
from mocapgeo.cli.common import say, show_mocap_warnings
from mocapgeo.errors import MocapError, printable

#: sub-command name -> "module:function"; modules are imported only when the command runs
COMMANDS = {
    "info": "mocapgeo.cli.info:info",
    "convert": "mocapgeo.cli.convert:convert",
    "loopify": "mocapgeo.cli.loopify:loopify",
    "blend": "mocapgeo.cli.blend:blend",
    "mean": "mocapgeo.cli.blend:mean",
    "distance": "mocapgeo.cli.distance:distance",
    "cluster": "mocapgeo.cli.cluster:cluster",
    "index": "mocapgeo.cli.distance:index",
    "view": "mocapgeo.cli.view:view",
}

#: one-line help shown by ``mocapgeo --help`` without importing the commands
SUMMARIES = {
    "info": "Joints, channels, frames, fps and duration of motion files.",
    "convert": "Convert motion files (ASF/AMC, BVH) to BVH or AMC.",
    "loopify": "Make a take loop seamlessly (walk and run cycles).",
    "blend": "Blend one motion into another (walk into run, 0..1).",
    "mean": "Average several motions into a typical one.",
    "distance": "How different motions are: a matrix, or the takes most like one.",
    "cluster": "Group motions into families (a tree and clusters).",
    "index": "Prepare a motion library once, for fast distance queries.",
    "view": "Play motions side by side in 3D in a web browser (one HTML file).",
}


class LazyGroup(click.Group):
    """A group whose sub-commands are imported on first use, so ``--help`` stays instant."""

    def list_commands(self, ctx):
        return [name for name in COMMANDS if _available(name)]

    def get_command(self, ctx, name):
        if name not in COMMANDS or not _available(name):
            return None
        module, func = COMMANDS[name].split(":")
        return getattr(importlib.import_module(module), func)

    def format_commands(self, ctx, formatter):
        rows = [(name, SUMMARIES.get(name, "")) for name in self.list_commands(ctx)]
        if rows:
            with formatter.section("Commands"):
                formatter.write_dl(rows)


def _available(name: str) -> bool:
    module = COMMANDS[name].split(":")[0]
    return importlib.util.find_spec(module) is not None


EPILOG = """\b
Examples:
  mocapgeo info walk.bvh
  mocapgeo loopify walk.bvh                 # -> walk_loop.bvh, a seamless loop
  mocapgeo blend walk.bvh run.bvh -s 0.5    # -> walk_run_s0.50.bvh, a jog
  mocapgeo COMMAND --help                   # options and examples of a command

Messages go to stderr, data to stdout with -o -.  Exit status: 0 done, 1 an input
failed (one line: path:line: what is wrong), 2 a usage error (bad option, an output
that would replace an input)."""


@click.group(cls=LazyGroup, context_settings={"help_option_names": ["-h", "--help"]},
             epilog=EPILOG)
@click.version_option(__version__, prog_name="mocapgeo")
@click.option("--debug", is_flag=True, help="Show tracebacks for errors.")
@click.pass_context
def cli(ctx, debug):
    """Loop, blend, average, compare and cluster motion capture (BVH, ASF/AMC)."""
    ctx.ensure_object(dict)
    ctx.obj["debug"] = debug


class Terminated(KeyboardInterrupt):
    """SIGTERM (what ``timeout``, systemd and batch schedulers send): unwinds like Ctrl-C, so
    workers are stopped and finished cache entries kept, then exits 143."""


#: exit status of a run stopped by SIGINT / SIGTERM (128 + the signal number, as shells report)
EXIT_INTERRUPTED = 130
EXIT_TERMINATED = 143


#: causes followed back from an exception to the interruption behind it
MAX_CAUSES = 8


def _raise_terminated(signum, frame):
    raise Terminated()


def _interruption(exc: BaseException) -> KeyboardInterrupt | None:
    """The KeyboardInterrupt behind ``exc``: itself, or the cause of a SystemError that a
    compiled function raised when the signal arrived inside it."""
    seen = 0
    while exc is not None and seen < MAX_CAUSES:
        if isinstance(exc, KeyboardInterrupt):
            return exc
        exc, seen = exc.__cause__ or exc.__context__, seen + 1
    return None


def main(argv=None):
    """Entry point: runs the group, turns MocapError into one line and exit status 1."""
    debug = "--debug" in (sys.argv[1:] if argv is None else argv)
    if threading.current_thread() is threading.main_thread():   # signals reach it only
        signal.signal(signal.SIGTERM, _raise_terminated)
    show_mocap_warnings()
    try:
        rv = cli.main(args=argv, prog_name="mocapgeo", standalone_mode=False)
    except click.exceptions.Abort as e:   # click's form of a KeyboardInterrupt (or EOF)
        stop = _interruption(e)
        if isinstance(stop, Terminated):
            say("mocapgeo: terminated")
            sys.exit(EXIT_TERMINATED)
        say("mocapgeo: interrupted" if stop is not None else "mocapgeo: aborted")
        sys.exit(EXIT_INTERRUPTED)
    except click.ClickException as e:
        e.show()
        sys.exit(e.exit_code)
    except MocapError as e:
        if debug:
            raise
        say(f"mocapgeo: {printable(str(e))}")
        sys.exit(1)
    except BrokenPipeError:
        _quiet_stdout()
        sys.exit(1)
    except OSError as e:
        if debug or e.filename is not None:
            raise
        # an error on a stream (stdout on a full disk): files name themselves as MocapError
        _quiet_stdout()
        say(f"mocapgeo: cannot write the output: {e.strerror or e}")
        sys.exit(1)
    except MemoryError:
        if debug:
            raise
        say("mocapgeo: out of memory (an input is larger than this machine can hold)")
        sys.exit(1)
    except BaseException as e:
        stop = _interruption(e)
        if stop is None or debug:
            raise
        terminated = isinstance(stop, Terminated)
        say("mocapgeo: terminated" if terminated else "mocapgeo: interrupted")
        sys.exit(EXIT_TERMINATED if terminated else EXIT_INTERRUPTED)
    try:
        sys.stdout.flush()
    except OSError as e:
        _quiet_stdout()
        say(f"mocapgeo: cannot write the output: {e.strerror or e}")
        sys.exit(1)
    sys.exit(rv if isinstance(rv, int) else 0)


def _quiet_stdout() -> None:
    """Point stdout at /dev/null, so that the interpreter's final flush of a broken or full
    stdout raises nothing more."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError):
        pass


if __name__ == "__main__":  # pragma: no cover
    main()
