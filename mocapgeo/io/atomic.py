"""Atomic output: write to a temporary file in the target folder, then rename over the target."""

from __future__ import annotations

import os
import sys
import tempfile

from mocapgeo.errors import MocapError


def _mode_for(path: str) -> int:
    """The permission bits of the output: an existing file's own, else what ``open`` would give
    a new file (0o666 less the umask), not mkstemp's private 0o600."""
    try:
        return os.stat(path).st_mode & 0o7777
    except OSError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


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
        os.chmod(tmp, _mode_for(path))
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
