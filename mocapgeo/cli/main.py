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

import click

from mocapgeo import __version__
from mocapgeo.errors import MocapError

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
    "convert": "Convert a motion file (ASF/AMC, BVH) to BVH or AMC.",
    "loopify": "Make a seamless loop of a motion by projection onto closed curves.",
    "blend": "Blend two motions along a geodesic (open, closed or motion space).",
    "mean": "Weighted Karcher mean of several motions.",
    "distance": "Distance matrix (or nearest neighbours) of motions.",
    "cluster": "Hierarchical clustering of a distance matrix or of motion files.",
    "index": "Precompute the curves of a motion database into an .npz index.",
    "view": "Write one HTML file that plays motions side by side in 3D (offline).",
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


@click.group(cls=LazyGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="mocapgeo")
@click.option("--debug", is_flag=True, help="Show tracebacks for errors.")
@click.pass_context
def cli(ctx, debug):
    """Character animations as points on infinite-dimensional manifolds."""
    ctx.ensure_object(dict)
    ctx.obj["debug"] = debug


def main(argv=None):
    """Entry point: runs the group, turns MocapError into one line and exit status 1."""
    debug = "--debug" in (sys.argv[1:] if argv is None else argv)
    try:
        rv = cli.main(args=argv, prog_name="mocapgeo", standalone_mode=False)
    except click.exceptions.Abort:
        click.echo("mocapgeo: aborted", err=True)
        sys.exit(130)
    except click.ClickException as e:
        e.show()
        sys.exit(e.exit_code)
    except MocapError as e:
        if debug:
            raise
        click.echo(f"mocapgeo: {e}", err=True)
        sys.exit(1)
    except KeyboardInterrupt:
        click.echo("mocapgeo: interrupted", err=True)
        sys.exit(130)
    except BrokenPipeError:
        sys.exit(1)
    sys.exit(rv if isinstance(rv, int) else 0)


if __name__ == "__main__":  # pragma: no cover
    main()
