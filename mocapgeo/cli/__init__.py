"""The command-line layer: parses options, calls the library, reports. Nothing else."""
