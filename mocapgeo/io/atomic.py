"""Atomic output: write to a temporary file in the target folder, then rename over the target."""

from __future__ import annotations

import os
import sys
import tempfile

from mocapgeo.errors import MocapError


def write_bytes(path: str, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically; ``'-'`` writes to stdout."""
    if str(path) == "-":
        sys.stdout.buffer.write(data)
        sys.stdout.buffer.flush()
        return
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    try:
        fd, tmp = tempfile.mkstemp(prefix="." + os.path.basename(path) + ".", suffix=".tmp",
                                   dir=folder)
    except OSError as e:
        raise MocapError(f"cannot write: {e.strerror or e}", path) from None
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException as e:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        if isinstance(e, OSError):
            raise MocapError(f"cannot write: {e.strerror or e}", path) from None
        raise


def write_text(path: str, text: str) -> None:
    """Write ``text`` (UTF-8, newlines as given) atomically; ``'-'`` writes to stdout."""
    write_bytes(path, text.encode("utf-8"))
