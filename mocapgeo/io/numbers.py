"""Number formatting for writers: the shortest text that reads back as the same float64."""

from __future__ import annotations

import numpy as np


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
