"""The option reference (docs/options.md), generated from the click definitions: every
command's --help at a fixed width.  ``python -m mocapgeo.cli.reference [FILE]`` writes it
(stdout without FILE); a test checks that the committed file is what this writes."""

from __future__ import annotations

import sys

import click

from mocapgeo.cli.main import cli

#: text width of the generated help (independent of the terminal)
WIDTH = 96

HEADER = """# Option reference

Every command's `--help`, generated from the option definitions by
`python -m mocapgeo.cli.reference docs/options.md` (a test checks that this file is up to
date).  The guide per command is [guide.md](guide.md); the output rule shared by every
command is in [guide.md#outputs](guide.md#outputs).
"""


def _help(command: click.Command, name: str, parent: click.Context | None) -> str:
    ctx = click.Context(command, info_name=name, parent=parent, terminal_width=WIDTH,
                        max_content_width=WIDTH)
    return command.get_help(ctx)


def reference() -> str:
    """The Markdown text of docs/options.md."""
    root = click.Context(cli, info_name="mocapgeo", terminal_width=WIDTH,
                         max_content_width=WIDTH, help_option_names=["-h", "--help"])
    parts = [HEADER, "## mocapgeo\n", "```text\n" + cli.get_help(root) + "\n```\n"]
    for name in cli.list_commands(root):
        command = cli.get_command(root, name)
        parts.append(f"## mocapgeo {name}\n")
        parts.append("```text\n" + _help(command, name, root) + "\n```\n")
    return "\n".join(parts)


def main(argv: list[str] | None = None) -> None:
    args = sys.argv[1:] if argv is None else argv
    text = reference()
    if args:
        from mocapgeo.io.atomic import write_text

        write_text(args[0], text)
    else:
        sys.stdout.write(text)


if __name__ == "__main__":  # pragma: no cover
    main()
