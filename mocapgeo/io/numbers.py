"""Numbers in files: the shortest text that reads back as the same float64 (writers), and
whole numbers of a bounded length (readers)."""

from __future__ import annotations

import numpy as np

from mocapgeo.errors import MocapError

#: most digits of a count, id or frame number in a file (a 64-bit integer has 19)
MAX_COUNT_DIGITS = 18


def fmt(x: float) -> str:
    """Shortest round-trip positional form of ``x`` (no exponent, no ``%f`` truncation).

    ``-0.0`` is written ``0``; NaN and inf are refused (ValueError), never written.
    """
    x = float(x)
    if not np.isfinite(x):
        raise ValueError(f"refusing to write a non-finite number ({x})")
    if x == 0.0:
        return "0"
    return np.format_float_positional(x, unique=True, trim="-")


def fmt_row(values) -> str:
    """Space-separated :func:`fmt` of a 1-d sequence."""
    return " ".join(fmt(v) for v in values)


def whole_number(token: str, path, line: int | None, what: str) -> int:
    """The non-negative integer of the ASCII digits ``token``; MocapError naming ``what`` if it
    is not one or has more than :data:`MAX_COUNT_DIGITS` digits."""
    if not (token.isascii() and token.isdigit()):
        raise MocapError(f"{what}: {token[:40]!r} is not a whole number", path, line)
    if len(token.lstrip("0")) > MAX_COUNT_DIGITS:
        raise MocapError(f"{what}: a number of {len(token)} digits is too large", path, line)
    return int(token)
