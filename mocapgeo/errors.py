"""The one error type that mocapgeo lets escape for bad input: ``path:line: what is wrong``."""

from __future__ import annotations


class MocapError(Exception):
    """A problem with an input file or an option, reported to the user in one line.

    ``str(err)`` is ``"path:line: message"`` (or ``"path: message"`` without a line number,
    or just ``message`` without a path).
    """

    def __init__(self, message: str, path: str | None = None, line: int | None = None):
        self.message = message
        self.path = None if path is None else str(path)
        self.line = line
        super().__init__(self.__str__())

    def __str__(self) -> str:
        if self.path is None:
            return self.message
        if self.line is None:
            return f"{self.path}: {self.message}"
        return f"{self.path}:{self.line}: {self.message}"

    def with_path(self, path: str) -> MocapError:
        """The same error, attributed to ``path`` if it names none yet."""
        if self.path is not None:
            return self
        return MocapError(self.message, path, self.line)


class MocapWarning(UserWarning):
    """Something the user should know that does not stop the run (a dropped cache entry, a
    cache that cannot be written, a suspicious unit): shown as ``mocapgeo: warning: ...``."""


def printable(text: str) -> str:
    """``text`` with control characters (ESC, newline, ...) written as ``\\xNN`` escapes: what
    a file or joint name is shown as on a terminal, always on one line."""
    if text.isprintable():
        return text
    return "".join(ch if ch.isprintable() else
                   (f"\\x{ord(ch):02x}" if ord(ch) < 0x100 else f"\\u{ord(ch):04x}")
                   for ch in text)
