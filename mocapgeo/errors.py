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
