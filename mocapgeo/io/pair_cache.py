"""``--cache DIR``: finished pair distances kept on disk, so that long runs resume.

One JSON-lines file per set of distance options, ``DIR/pairs-<digest>.jsonl``, where the digest
covers the options (metric, samples, channels, ...) and the mocapgeo version.  Each line is
``{"a": key, "b": key, "d": distance}`` with the two curves' content keys (file bytes, skeleton
bytes and curve options, see :func:`mocapgeo.library.dataset.content_key`) in computation order.
Lines are appended and flushed block by block: an interrupted run leaves every finished block
behind (a torn last line is ignored), a database that grows finds its old pairs, and a changed
file or option simply has no entries.  Values are written with ``repr``, so they read back
bit for bit.  Only the process that owns the matrix writes (workers return their values).
"""

from __future__ import annotations

import hashlib
import json
import os

from mocapgeo import __version__
from mocapgeo.errors import MocapError

#: file name pattern of a cache file
CACHE_FILE = "pairs-{digest}.jsonl"
#: hex digits of the options digest in the file name
DIGEST_CHARS = 16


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
        self._load()

    def _load(self) -> None:
        try:
            with open(self.path, encoding="utf-8") as fh:
                for line in fh:
                    try:
                        rec = json.loads(line)
                        a, b, d = str(rec["a"]), str(rec["b"]), float(rec["d"])
                    except (ValueError, KeyError, TypeError):
                        continue  # a torn line from an interrupted run
                    if d >= 0 and d != float("inf"):
                        self._values[(a, b)] = d
        except FileNotFoundError:
            return
        except OSError as e:
            raise MocapError(f"cannot read the cache: {e.strerror or e}", self.path) from None

    def __len__(self) -> int:
        return len(self._values)

    def get(self, a: str, b: str) -> float | None:
        """The stored distance of the pair (a, b) in this order, or None."""
        return self._values.get((a, b))

    def put(self, records) -> None:
        """Store [(a, b, d), ...] (finite d >= 0) and append them to the file at once."""
        records = [(a, b, float(d)) for a, b, d in records if (a, b) not in self._values]
        if not records:
            return
        lines = "".join(json.dumps({"a": a, "b": b, "d": d}, allow_nan=False) + "\n"
                        for a, b, d in records)
        try:
            with open(self.path, "a+b") as fh:
                if fh.seek(0, os.SEEK_END) > 0:
                    fh.seek(-1, os.SEEK_END)
                    if fh.read(1) != b"\n":
                        fh.write(b"\n")  # a torn last line from a killed run stays alone
                fh.write(lines.encode("utf-8"))
                fh.flush()
                os.fsync(fh.fileno())
        except OSError as e:
            raise MocapError(f"cannot write the cache: {e.strerror or e}", self.path) from None
        for a, b, d in records:
            self._values[(a, b)] = d
