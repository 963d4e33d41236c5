"""Distance-matrix files: CSV and JSON, written with deterministic bytes, read back exactly.

CSV: the header row is ``name`` followed by the motion names; each next row is a name and its
distances (shortest round-trip float text, so a value reads back bit for bit).
JSON: ``{"format": "mocapgeo-distance-matrix", "names": [...], "matrix": [[...]],
"metric": ..., "options": {...}, "version": ..., "sha256": [...]}`` with sorted keys.

    DistanceMatrix                      names, matrix (N, N), metric, options, version, sha256
    dumps_matrix(dm, fmt) -> str        'csv' or 'json'
    write_matrix(dm, path, fmt=None)    atomic; format from the extension; '-' = stdout
    read_matrix(path_or_text) -> DistanceMatrix   a path, '-' (stdin) or the text itself

Neighbour lists (``distance --query``) use the same two formats: CSV ``name,distance`` rows,
JSON ``{"probe", "neighbours": [{"name", "distance"}], ...}``, see :func:`dumps_neighbours`.

Every problem with a file raises :class:`mocapgeo.MocapError` ``path:line: what is wrong``;
NaN and inf are never written (ValueError from :func:`mocapgeo.io.numbers.fmt`).
"""

from __future__ import annotations

import csv
import io
import json
import os
from dataclasses import dataclass, field

import numpy as np

from mocapgeo.errors import MocapError
from mocapgeo.io.numbers import fmt

MATRIX_FORMATS = ("csv", "json")
#: the ``format`` tag of a JSON matrix file
JSON_TAG = "mocapgeo-distance-matrix"
#: the ``format`` tag of a JSON neighbour list
JSON_NEIGHBOURS_TAG = "mocapgeo-neighbours"
#: largest asymmetry (relative to the largest entry) a matrix file may hold
SYMMETRY_TOL = 1e-9


@dataclass(frozen=True, eq=False)
class DistanceMatrix:
    """A named, symmetric distance matrix with its provenance.

    names: N motion names (unique); matrix: (N, N) float64, symmetric, zero diagonal, finite;
    metric: 'l2' | 'open' | 'closed' | 'shape' or '' when unknown (CSV carries none);
    options: the options that produced it (JSON-serialisable dict); version: mocapgeo's;
    sha256: N hex digests of the input files ('' when unknown).
    """

    names: tuple[str, ...]
    matrix: np.ndarray
    metric: str = ""
    options: dict = field(default_factory=dict)
    version: str = ""
    sha256: tuple[str, ...] = ()

    def __post_init__(self):
        names = tuple(str(n) for n in self.names)
        m = np.array(self.matrix, dtype=np.float64, copy=True)
        n = len(names)
        if m.shape != (n, n):
            raise ValueError(f"matrix must be ({n}, {n}) for {n} names, got {m.shape}")
        if len(set(names)) != n:
            raise ValueError("motion names must be unique")
        if any(not name or any(ord(ch) < 32 for ch in name) for name in names):
            raise ValueError("motion names must be non-empty, without control characters")
        m.setflags(write=False)
        object.__setattr__(self, "names", names)
        object.__setattr__(self, "matrix", m)
        object.__setattr__(self, "options", dict(self.options))
        sha = tuple(self.sha256) if self.sha256 else ("",) * n
        if len(sha) != n:
            raise ValueError(f"need {n} sha256 digests, got {len(sha)}")
        object.__setattr__(self, "sha256", sha)

    def condensed(self) -> np.ndarray:
        """(N (N-1) / 2,) upper triangle, row by row (scipy's ``squareform`` order)."""
        i, j = np.triu_indices(len(self.names), 1)
        return self.matrix[i, j].copy()


# -- writing -----------------------------------------------------------------------------------

def matrix_format(path: str, fmt_name: str | None = None) -> str:
    """'csv' or 'json': ``fmt_name`` if given, else from ``path``'s extension ('-' -> csv)."""
    if fmt_name:
        f = fmt_name.lower().lstrip(".")
        if f not in MATRIX_FORMATS:
            raise MocapError(f"unknown matrix format {fmt_name!r} (known: csv, json)")
        return f
    if str(path) == "-":
        return "csv"
    ext = os.path.splitext(str(path))[1].lower().lstrip(".")
    if ext not in MATRIX_FORMATS:
        raise MocapError("cannot tell the format from the extension"
                         f" {('.' + ext) if ext else '(none)'} (use .csv or .json, or give the format)",
                         path)
    return ext


def dumps_matrix(dm: DistanceMatrix, fmt_name: str) -> str:
    """The text of ``dm`` as 'csv' or 'json' (same matrix -> same bytes)."""
    if matrix_format("", fmt_name) == "csv":
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(["name", *dm.names])
        for name, row in zip(dm.names, dm.matrix):
            w.writerow([name, *(fmt(x) for x in row)])
        return buf.getvalue()
    doc = {
        "format": JSON_TAG,
        "names": list(dm.names),
        "matrix": [[_json_number(x) for x in row] for row in dm.matrix],
        "metric": dm.metric,
        "options": dm.options,
        "version": dm.version,
        "sha256": list(dm.sha256),
    }
    return _dumps_rows(doc, "matrix")


def write_matrix(dm: DistanceMatrix, path: str, fmt_name: str | None = None) -> None:
    """Write ``dm`` atomically to ``path`` ('-' = stdout), format from the extension."""
    from mocapgeo.io.atomic import write_text

    write_text(path, dumps_matrix(dm, matrix_format(path, fmt_name)))


def dumps_neighbours(probe: str, names, distances, fmt_name: str, metric: str = "",
                     options: dict | None = None, version: str = "") -> str:
    """The K nearest neighbours of ``probe`` (already sorted) as 'csv' or 'json'."""
    if matrix_format("", fmt_name) == "csv":
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(["name", "distance"])
        for n, d in zip(names, distances):
            w.writerow([n, fmt(d)])
        return buf.getvalue()
    doc = {
        "format": JSON_NEIGHBOURS_TAG,
        "probe": probe,
        "neighbours": [{"name": n, "distance": _json_number(d)} for n, d in zip(names, distances)],
        "metric": metric,
        "options": options or {},
        "version": version,
    }
    return _dumps_rows(doc, "neighbours")


def _dumps_rows(doc: dict, rows_key: str) -> str:
    """JSON of ``doc`` with sorted keys, one top-level key per line and the list under
    ``rows_key`` one element per line (readable and diffable; numbers as repr, round-trip)."""
    parts = []
    for key in sorted(doc):
        if key == rows_key:
            body = ",\n".join("  " + json.dumps(r, sort_keys=True, allow_nan=False)
                              for r in doc[key])
            value = f"[\n{body}\n ]" if doc[key] else "[]"
        else:
            value = json.dumps(doc[key], sort_keys=True, allow_nan=False)
        parts.append(f" {json.dumps(key)}: {value}")
    return "{\n" + ",\n".join(parts) + "\n}\n"


def _json_number(x: float) -> float:
    """``x`` as a JSON number; refuses NaN/inf; -0.0 -> 0.0 (json writes repr: round-trip)."""
    fmt(x)  # raises ValueError on NaN / inf
    return float(x) + 0.0


# -- reading -----------------------------------------------------------------------------------

def read_matrix(source: str) -> DistanceMatrix:
    """Read a CSV or JSON matrix from a path, from stdin (``'-'``), or from the text itself.

    ``source`` is taken as text when it holds a newline or starts with '{'. The format is
    sniffed from the content. Checks: square, names unique, finite, symmetric, zero diagonal.
    A CSV file is read row by row, so memory stays within a few times the matrix itself.
    """
    from mocapgeo.io import open_input, read_bytes

    source = str(source)
    if "\n" in source or source.lstrip().startswith("{"):
        text, where = source, "<text>"
    elif source != "-" and not _starts_with_brace(source):
        with open_input(source) as fh:
            dm = _parse_csv(_csv_lines(fh, source), source, _file_size(fh))
        _check(dm, source)
        return dm
    else:
        where = "<stdin>" if source == "-" else source
        try:
            text = read_bytes(source).decode("utf-8-sig")   # the same bytes whatever the locale
        except UnicodeDecodeError:
            raise MocapError("not a text file (expected a CSV or JSON distance matrix)",
                             where) from None
    if not text.strip():
        raise MocapError("empty input (expected a CSV or JSON distance matrix)", where)
    if text.lstrip().startswith("{"):
        dm = _parse_json(text, where)
    else:
        dm = _parse_csv(io.StringIO(text, newline=""), where, len(text))
    _check(dm, where)
    return dm


#: bytes read at a time while looking at the start of a matrix file
SNIFF_CHUNK = 1 << 16


def _starts_with_brace(path: str) -> bool:
    """Whether the file's first non-blank character (after a byte-order mark) is '{'."""
    from mocapgeo.io import open_input

    with open_input(path) as fh:
        while True:
            chunk = fh.read(SNIFF_CHUNK)
            if not chunk:
                return False
            chunk = chunk.removeprefix(b"\xef\xbb\xbf").lstrip()
            if chunk:
                return chunk[:1] == b"{"


def _file_size(fh) -> int:
    return os.fstat(fh.fileno()).st_size


def _csv_lines(fh, where: str):
    """The lines of a CSV file (text, newlines kept) read lazily, each at most as long as a
    row of the header's motions can be; a decoding error is a MocapError."""
    fields = _header_fields(fh, where)
    longest = fields * (csv.field_size_limit() + 3)
    text = io.TextIOWrapper(fh, encoding="utf-8-sig", newline="")
    try:
        while line := text.readline(longest + 1):
            if len(line) > longest:
                raise MocapError(f"a line longer than a row of {fields - 1} distances can be",
                                 where)
            yield line
    except UnicodeDecodeError:
        raise MocapError("not a text file (expected a CSV or JSON distance matrix)",
                         where) from None


def _header_fields(fh, where: str) -> int:
    """Fields in the first line of binary file ``fh`` (counted in chunks; ``fh`` is rewound).

    A header with more names than the file could hold distances for (each of the N^2 cells
    takes at least two bytes), or longer than its fields can be, is refused here, before any
    of it is held in memory.
    """
    size = _file_size(fh)
    fields, length = 1, 0
    while chunk := fh.read(SNIFF_CHUNK):
        end = chunk.find(b"\n")
        part = chunk if end < 0 else chunk[:end]
        fields += part.count(b",")
        length += len(part)
        if 2 * (fields - 1) ** 2 > size:
            raise MocapError(f"the header names more motions ({fields - 1} and counting) than a"
                             f" file of {size} bytes can hold distances for", where, 1)
        if length > fields * (csv.field_size_limit() + 3):
            raise MocapError("the header holds a name longer than a field may be", where, 1)
        if end >= 0:
            break
    fh.seek(0)
    return fields


def _parse_json(text: str, where: str) -> DistanceMatrix:
    try:
        doc = json.loads(text, parse_int=_json_int)
    except json.JSONDecodeError as e:
        raise MocapError(f"invalid JSON: {e.msg}", where, e.lineno) from None
    except RecursionError:
        raise MocapError("invalid JSON: nested too deeply", where) from None
    if not isinstance(doc, dict) or "matrix" not in doc or "names" not in doc:
        raise MocapError("not a distance matrix (JSON needs 'names' and 'matrix')", where)
    names, rows = doc["names"], doc["matrix"]
    if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
        raise MocapError("'names' must be a list of strings", where)
    if not isinstance(rows, list) or len(rows) != len(names) or not all(
            isinstance(r, list) and len(r) == len(names) for r in rows):
        raise MocapError(f"'matrix' must be {len(names)} rows of {len(names)} numbers", where)
    try:
        m = np.array([[_number(x) for x in r] for r in rows], dtype=np.float64).reshape(
            len(names), len(names))
    except (TypeError, ValueError) as e:
        raise MocapError(f"'matrix' holds a non-number ({e})", where) from None
    sha = doc.get("sha256") or ()
    options = doc.get("options") or {}
    if not isinstance(options, dict):
        raise MocapError("'options' must be an object", where)
    if sha and (not isinstance(sha, list) or len(sha) != len(names)
                or not all(isinstance(s, str) for s in sha)):
        raise MocapError(f"'sha256' must be {len(names)} strings", where)
    try:
        return DistanceMatrix(names, m, metric=str(doc.get("metric") or ""), options=options,
                              version=str(doc.get("version") or ""), sha256=tuple(sha))
    except ValueError as e:
        raise MocapError(str(e), where) from None


def _json_int(token: str) -> int | float:
    """A JSON integer: an int if it has at most MAX_COUNT_DIGITS digits, else its float (inf
    when out of range: refused by the finiteness check), so no digit count is ever too long."""
    from mocapgeo.io.numbers import MAX_COUNT_DIGITS

    return int(token) if len(token) <= MAX_COUNT_DIGITS else float(token)


def _number(x) -> float:
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        raise TypeError(repr(x))
    return float(x)


def _parse_csv(lines, where: str, size: int) -> DistanceMatrix:
    """A CSV matrix from an iterable of lines of a source of ``size`` characters or bytes.

    Row by row: a header naming more motions than the source could hold (each of the N^2
    cells takes at least two characters) is refused before any row is stored.
    """
    reader = csv.reader(_limited_header(lines, where, size))
    rows, names, header_line = [], None, 0
    try:
        for r in reader:
            if not r:
                continue
            if names is None:
                header_line, names = reader.line_num, [n.strip() for n in r[1:]]
                if not names:
                    raise MocapError("the header row names no motions", where, header_line)
                continue
            ln, i = reader.line_num, len(rows)
            if i >= len(names):
                raise MocapError(f"{len(names)} names in the header but more rows", where, ln)
            if len(r) != len(names) + 1:
                raise MocapError(f"expected a name and {len(names)} distances, got {len(r)} "
                                 "fields", where, ln)
            if r[0].strip() != names[i]:
                raise MocapError(f"row name {r[0].strip()!r} is not the header's "
                                 f"{names[i]!r}", where, ln)
            row = np.empty(len(names))
            for k, cell in enumerate(r[1:]):
                try:
                    row[k] = float(cell)
                except ValueError:
                    raise MocapError(f"not a number: {cell.strip()[:40]!r}", where,
                                     ln) from None
            rows.append(row)
    except csv.Error as e:
        raise MocapError(f"invalid CSV: {e}", where, reader.line_num) from None
    if names is None:
        raise MocapError("empty input (expected a CSV or JSON distance matrix)", where)
    if len(rows) != len(names):
        raise MocapError(f"{len(names)} names in the header but {len(rows)} rows", where,
                         reader.line_num)
    try:
        return DistanceMatrix(names, np.array(rows).reshape(len(names), len(names)))
    except ValueError as e:
        raise MocapError(str(e), where, header_line) from None


def _limited_header(lines, where: str, size: int):
    """``lines``, refusing a first line with more fields than a matrix of ``size`` allows."""
    it = iter(lines)
    for line in it:
        if line.strip():
            names = line.count(",")
            if 2 * names ** 2 > size:
                raise MocapError(f"the header names {names} motions, more than a source "
                                 f"of {size} bytes can hold distances for", where, 1)
        yield line
        break
    yield from it


def _check(dm: DistanceMatrix, where: str) -> None:
    m = dm.matrix
    if not np.all(np.isfinite(m)):
        raise MocapError("the matrix holds NaN or inf", where)
    if np.any(m < 0):
        raise MocapError("the matrix holds a negative distance", where)
    if np.any(np.diag(m) != 0):
        raise MocapError("the diagonal is not zero", where)
    scale = max(float(m.max(initial=0.0)), 1.0)
    if np.any(np.abs(m - m.T) > SYMMETRY_TOL * scale):
        raise MocapError("the matrix is not symmetric", where)
