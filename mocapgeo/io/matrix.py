"""Distance-matrix files: CSV and JSON, written with deterministic bytes, read back exactly.

CSV: the header row is ``name`` followed by the motion names; each next row is a name and its
distances (shortest round-trip float text, so a value reads back bit for bit).
JSON: ``{"format": "mocapgeo-distance-matrix", "names": [...], "matrix": [[...]],
"metric": ..., "options": {...}, "version": ..., "sha256": [...]}`` with sorted keys.

    DistanceMatrix                      names, matrix (N, N), metric, options, version, sha256
    dumps_matrix(dm, fmt) -> str        'csv' or 'json'
    write_matrix(dm, path, fmt=None)    atomic; format from the extension; '-' = stdout
    read_matrix(path_or_text) -> DistanceMatrix   a path, '-' (stdin) or the text itself

NPZ (for large libraries): a zip of .npy arrays, read with allow_pickle=False: ``format``
(the tag), ``names`` (N,), ``condensed`` (N (N-1) / 2,) the upper triangle row by row
(scipy's ``squareform`` order) as float64 or float32, ``metric``, ``options`` (JSON text),
``version``, ``sha256`` (N,).  Fixed zip timestamps, so the same matrix gives the same bytes.
It holds 4 (float32) or 8 bytes a pair: 200 MB for 10,000 motions in float32, where a CSV is
about 2 GB of text.

    dumps_binary(dm, dtype) -> bytes    the NPZ file
    is_npz_matrix(path) -> bool         an .npz that is a matrix (not a motion index)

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
import sys
import zipfile
from dataclasses import dataclass, field

import numpy as np

from mocapgeo.errors import MocapError
from mocapgeo.io import open_input, read_bytes
from mocapgeo.io.atomic import write_bytes, write_text
from mocapgeo.io.npz import open_npz
from mocapgeo.io.numbers import MAX_COUNT_DIGITS, fmt

MATRIX_FORMATS = ("csv", "json", "npz")
#: formats written as text (the others are binary files and cannot go to stdout)
TEXT_FORMATS = ("csv", "json")
#: value types of the NPZ format's condensed distances
NPZ_DTYPES = ("float64", "float32")
#: the ``format`` array of an NPZ matrix file
NPZ_TAG = "mocapgeo-distance-matrix-npz"
#: the first bytes of a zip file (an NPZ matrix)
ZIP_MAGIC = b"PK\x03\x04"
#: the NPZ members' zip timestamp (fixed: same matrix, same bytes)
ZIP_TIME = (1980, 1, 1, 0, 0, 0)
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
    """'csv', 'json' or 'npz': ``fmt_name`` if given, else from ``path``'s extension ('-' ->
    csv)."""
    if fmt_name:
        f = fmt_name.lower().lstrip(".")
        if f not in MATRIX_FORMATS:
            raise MocapError(f"unknown matrix format {fmt_name!r} (known: csv, json, npz)")
        return f
    if str(path) == "-":
        return "csv"
    ext = os.path.splitext(str(path))[1].lower().lstrip(".")
    if ext not in MATRIX_FORMATS:
        raise MocapError("cannot tell the format from the extension"
                         f" {('.' + ext) if ext else '(none)'} (use .csv, .json or .npz, or"
                         " give the format)",
                         path)
    return ext


def dumps_binary(dm: DistanceMatrix, dtype: str = "float64") -> bytes:
    """The NPZ file of ``dm`` (module docstring), condensed distances as ``dtype``."""
    if dtype not in NPZ_DTYPES:
        raise MocapError(f"unknown value type {dtype!r} (known: {', '.join(NPZ_DTYPES)})")
    values = dm.condensed().astype(dtype)
    if not np.all(np.isfinite(values)):
        raise ValueError("cannot write NaN or inf")
    arrays = {"format": np.array(NPZ_TAG), "names": np.array(dm.names, dtype=str),
              "condensed": values, "metric": np.array(dm.metric),
              "options": np.array(json.dumps(dm.options, sort_keys=True, allow_nan=False)),
              "version": np.array(dm.version), "sha256": np.array(dm.sha256, dtype=str)}
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
        for name, array in arrays.items():
            info = zipfile.ZipInfo(f"{name}.npy", date_time=ZIP_TIME)
            info.compress_type = zipfile.ZIP_DEFLATED
            with zf.open(info, "w", force_zip64=True) as fh:
                np.lib.format.write_array(fh, array, allow_pickle=False)
    return buf.getvalue()


def dumps_matrix(dm: DistanceMatrix, fmt_name: str) -> str:
    """The text of ``dm`` as 'csv' or 'json' (same matrix -> same bytes)."""
    if matrix_format("", fmt_name) == "npz":
        raise MocapError("npz is a binary format: write it to a file (-o NAME.npz)")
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


def write_matrix(dm: DistanceMatrix, path: str, fmt_name: str | None = None,
                 dtype: str = "float64") -> None:
    """Write ``dm`` atomically to ``path`` ('-' = stdout), format from the extension; dtype:
    the NPZ format's value type."""
    fmt_name = matrix_format(path, fmt_name)
    if fmt_name == "npz":
        if str(path) == "-":
            raise MocapError("npz is a binary format: write it to a file (-o NAME.npz)")
        write_bytes(path, dumps_binary(dm, dtype))
        return
    write_text(path, dumps_matrix(dm, fmt_name))


def dumps_neighbours(probe: str, names, distances, fmt_name: str, metric: str = "",
                     options: dict | None = None, version: str = "") -> str:
    """The K nearest neighbours of ``probe`` (already sorted) as 'csv' or 'json'."""
    if matrix_format("", fmt_name) not in TEXT_FORMATS:
        raise MocapError("a neighbour list is written as csv or json")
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
    """Read a CSV, JSON or NPZ matrix from a path, from stdin (``'-'``), or from the text
    itself.

    ``source`` is taken as text when it holds a newline or starts with '{'. The format is
    sniffed from the content. Checks: square, names unique, finite, symmetric, zero diagonal.
    A CSV file is read row by row, so memory stays within a few times the matrix itself; an
    NPZ's (N, N) float64 matrix takes 8 N^2 bytes (800 MB for 10,000 motions).
    """
    source = str(source)
    if "\n" in source or source.lstrip().startswith("{"):
        text, where = source, "<text>"
    elif source != "-" and _starts_with_zip(source):
        dm = _parse_npz(source, source)
        _check(dm, source)
        return dm
    elif source != "-" and not _starts_with_brace(source):
        with open_input(source) as fh:
            dm = _parse_csv(_csv_lines(fh, source), source, _file_size(fh))
        _check(dm, source)
        return dm
    else:
        where = "<stdin>" if source == "-" else source
        try:
            raw = read_bytes(source)
            if raw.startswith(ZIP_MAGIC):
                dm = _parse_npz(raw, where)
                _check(dm, where)
                return dm
            text = raw.decode("utf-8-sig")   # the same bytes whatever the locale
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


def _starts_with_zip(path: str) -> bool:
    """Whether the file starts with a zip file's signature (an NPZ matrix: its size is bounded
    by its contents, :func:`mocapgeo.io.npz.open_npz`)."""
    with open_input(path, limit=sys.maxsize) as fh:
        return fh.read(len(ZIP_MAGIC)) == ZIP_MAGIC


def _starts_with_brace(path: str) -> bool:
    """Whether the file's first non-blank character (after a byte-order mark) is '{'."""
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
    return int(token) if len(token) <= MAX_COUNT_DIGITS else float(token)


def is_npz_matrix(path: str) -> bool:
    """Whether ``path`` is an .npz distance matrix (not, e.g., a motion index)."""
    if not str(path).lower().endswith(".npz"):
        return False
    try:
        with open_npz(path) as z:
            return "format" in z.files and str(z["format"]) == NPZ_TAG
    except (MocapError, ValueError, OSError, KeyError, EOFError, zipfile.BadZipFile):
        return False


def _parse_npz(source, where: str) -> DistanceMatrix:
    """The matrix of an NPZ file (a path, or its bytes; module docstring); never unpickles."""
    try:
        with open_npz(source, where) as z:
            if "format" not in z.files or str(z["format"]) != NPZ_TAG:
                raise MocapError(f"not a distance matrix (an npz needs format {NPZ_TAG!r})",
                                 where)
            names = z["names"].tolist()
            values = z["condensed"]
            extra = {k: str(z[k]) for k in ("metric", "options", "version") if k in z.files}
            sha = z["sha256"].tolist() if "sha256" in z.files else ()
    except MocapError:
        raise
    except (ValueError, OSError, KeyError, EOFError, zipfile.BadZipFile) as e:
        raise MocapError(f"cannot read the npz matrix: {e}", where) from None
    n = len(names)
    if values.dtype.kind != "f" or values.shape != (n * (n - 1) // 2,):
        raise MocapError(f"'condensed' must be {n * (n - 1) // 2} floats for {n} names, got"
                         f" {values.dtype} {values.shape}", where)
    m = np.zeros((n, n))
    i, j = np.triu_indices(n, 1)
    m[i, j] = values
    m[j, i] = values
    try:
        options = json.loads(extra.get("options") or "{}")
    except json.JSONDecodeError as e:
        raise MocapError(f"'options' is not JSON: {e.msg}", where) from None
    if not isinstance(options, dict):
        raise MocapError("'options' must be an object", where)
    try:
        return DistanceMatrix(names, m, metric=extra.get("metric", ""), options=options,
                              version=extra.get("version", ""), sha256=tuple(sha))
    except ValueError as e:
        raise MocapError(str(e), where) from None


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
