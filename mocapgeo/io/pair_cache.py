"""``--cache DIR``: finished pair distances kept on disk, so that long runs resume.

One JSON-lines file per set of distance options, ``DIR/pairs-<digest>.jsonl``, where the digest
covers the options (metric, samples, channels, ...) and the mocapgeo version.  Each line is
``{"a": key, "b": key, "d": distance, "sum": check}`` with the two curves' content keys (file
bytes, skeleton bytes and curve options, see :func:`mocapgeo.library.dataset.content_key`) in
computation order, and ``check`` the first :data:`CHECK_CHARS` hex digits of the sha256 of
``"a b repr(d)"``.  Lines are appended and flushed block by block: an interrupted run leaves
every finished block behind (a torn last line is ignored), a database that grows finds its old
pairs, and a changed file or option simply has no entries.  Values are written with ``repr``,
so they read back bit for bit.  Only the process that owns the matrix writes (workers return
their values).

The file is not trusted: a line that is not UTF-8 JSON, lacks a field, has the wrong type
(``"d": true``, ``"d": "0.25"``), a distance that is not finite and >= 0, or a check that does
not match its values (an edited ``0.5``) is dropped; a pair stored twice with two different
values is dropped both times.  Each drop is reported as a :class:`mocapgeo.errors.MocapWarning`
naming the file and the line.  A cache file that is a symlink, a FIFO or a device is refused.
A cache that cannot be written (a full disk) is a warning: the run's result is kept.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import stat
import warnings

from mocapgeo import __version__
from mocapgeo.errors import MocapError, MocapWarning

#: file name pattern of a cache file
CACHE_FILE = "pairs-{digest}.jsonl"
#: hex digits of the options digest in the file name
DIGEST_CHARS = 16


#: hex digits of each entry's check sum
CHECK_CHARS = 16
#: dropped lines named one by one in the warning; the rest are counted
SHOWN_DROPS = 5


def entry_check(a: str, b: str, d: float) -> str:
    """The check sum of the entry (a, b, d): hex digits of sha256(``"a b repr(d)"``)."""
    return hashlib.sha256(f"{a} {b} {d!r}".encode()).hexdigest()[:CHECK_CHARS]


def _entry(raw: bytes) -> tuple[str, str, float]:
    """(a, b, d) of one line, or ValueError saying what is wrong with it."""
    try:
        rec = json.loads(raw.decode("utf-8"))
    except UnicodeDecodeError:
        raise ValueError("not UTF-8") from None
    except RecursionError:
        raise ValueError("not JSON (nested too deeply)") from None
    except json.JSONDecodeError:
        raise ValueError("not JSON") from None
    if not isinstance(rec, dict) or set(rec) != {"a", "b", "d", "sum"}:
        raise ValueError("not an entry (a, b, d, sum)")
    a, b, d, check = rec["a"], rec["b"], rec["d"], rec["sum"]
    if not (isinstance(a, str) and isinstance(b, str) and a and b):
        raise ValueError("its keys are not strings")
    if type(d) is not float:
        raise ValueError(f"its distance is not a number ({type(d).__name__})")
    if not (math.isfinite(d) and d >= 0):
        raise ValueError(f"its distance {d!r} is not finite and >= 0")
    if check != entry_check(a, b, d):
        raise ValueError("its check sum does not match (edited?)")
    return a, b, d


class PairCache:
    """Pair distances of one option set in folder ``folder`` (created if missing)."""

    def __init__(self, folder: str, options: dict):
        self.folder = os.fspath(folder)
        spec = json.dumps({"options": options, "version": __version__}, sort_keys=True)
        digest = hashlib.sha256(spec.encode()).hexdigest()[:DIGEST_CHARS]
        self.path = os.path.join(self.folder, CACHE_FILE.format(digest=digest))
        try:
            os.makedirs(self.folder, exist_ok=True)
        except OSError as e:
            raise MocapError(f"cannot create the cache folder: {e.strerror or e}",
                             self.folder) from None
        self._values: dict[tuple[str, str], float] = {}
        self._unwritable = False
        self._load()

    def _load(self) -> None:
        try:
            fd = os.open(self.path, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0)
                         | getattr(os, "O_NONBLOCK", 0))
        except FileNotFoundError:
            return
        except OSError as e:
            if os.path.islink(self.path):
                raise MocapError("the cache file is a symlink; refused (remove it)",
                                 self.path) from None
            raise MocapError(f"cannot read the cache: {e.strerror or e}", self.path) from None
        with os.fdopen(fd, "rb") as fh:
            if not stat.S_ISREG(os.fstat(fd).st_mode):
                raise MocapError("the cache file is not a regular file; refused", self.path)
            os.set_blocking(fd, True)
            data = fh.read()
        lines = data.split(b"\n")[:-1]   # the last: empty, or a torn line of a killed run
        drops: list[str] = []
        where: dict[tuple[str, str], int] = {}
        conflicts: set[tuple[str, str]] = set()
        for n, raw in enumerate(lines, 1):
            if not raw.strip():
                continue
            try:
                a, b, d = _entry(raw)
            except ValueError as e:
                drops.append(f"line {n}: {e}")
                continue
            old = self._values.get((a, b))
            if old is not None and old != d and (a, b) not in conflicts:
                conflicts.add((a, b))
                drops.append(f"lines {where[(a, b)]} and {n}: one pair with two distances")
            if old is None:
                self._values[(a, b)], where[(a, b)] = d, n
        for key in conflicts:
            del self._values[key]
        if drops:
            shown = "; ".join(drops[:SHOWN_DROPS])
            more = f"; and {len(drops) - SHOWN_DROPS} more" if len(drops) > SHOWN_DROPS else ""
            warnings.warn(MocapWarning(f"{self.path}: dropped {len(drops)} damaged cache "
                                       f"entr{'y' if len(drops) == 1 else 'ies'} ({shown}{more});"
                                       " those pairs are computed again"), stacklevel=2)

    def __len__(self) -> int:
        return len(self._values)

    def get(self, a: str, b: str) -> float | None:
        """The stored distance of the pair (a, b) in this order, or None."""
        return self._values.get((a, b))

    def put(self, records) -> None:
        """Store [(a, b, d), ...] (finite d >= 0) and append them to the file at once.

        A file that cannot be written (a full disk) is warned about once; the values are
        still kept for this run, so its result is not lost.
        """
        records = [(a, b, float(d)) for a, b, d in records if (a, b) not in self._values]
        if not records:
            return
        for a, b, d in records:
            self._values[(a, b)] = d
        if self._unwritable:
            return
        lines = "".join(json.dumps({"a": a, "b": b, "d": d, "sum": entry_check(a, b, d)},
                                   allow_nan=False) + "\n" for a, b, d in records)
        flags = os.O_RDWR | os.O_CREAT | os.O_APPEND | getattr(os, "O_NOFOLLOW", 0) \
            | getattr(os, "O_NONBLOCK", 0)
        try:
            fd = os.open(self.path, flags, 0o666)
        except OSError as e:
            if os.path.islink(self.path):
                raise MocapError("the cache file is a symlink; refused (remove it)",
                                 self.path) from None
            return self._cannot_write(e)
        try:
            with os.fdopen(fd, "r+b") as fh:
                if not stat.S_ISREG(os.fstat(fd).st_mode):
                    raise MocapError("the cache file is not a regular file; refused", self.path)
                os.set_blocking(fd, True)
                if fh.seek(0, os.SEEK_END) > 0:
                    fh.seek(-1, os.SEEK_END)
                    if fh.read(1) != b"\n":
                        fh.write(b"\n")  # a torn last line from a killed run stays alone
                fh.write(lines.encode("utf-8"))
                fh.flush()
                os.fsync(fh.fileno())
        except OSError as e:
            self._cannot_write(e)

    def _cannot_write(self, e: OSError) -> None:
        self._unwritable = True
        warnings.warn(MocapWarning(f"{self.path}: cannot write the cache ({e.strerror or e});"
                                   " the run goes on without storing its pairs"), stacklevel=3)
