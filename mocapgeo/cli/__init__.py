"""The command-line layer: parses options, calls the library, reports. Nothing else.

Its modules import the library (and rich) inside the command functions, so that ``--help``
loads none of the numerical stack; everything else at their top."""
