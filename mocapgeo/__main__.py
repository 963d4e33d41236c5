"""``python -m mocapgeo`` runs the command-line tool."""

from mocapgeo.cli.main import main

main()
