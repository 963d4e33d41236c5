"""Reading an .npz (a distance matrix or a motion index) within the bounds its contents set.

    open_npz(source, where) -> context manager yielding numpy's NpzFile (allow_pickle=False)

An .npz is a zip of .npy arrays.  The zip declares each member's inflated size, and numpy
allocates each array from the shape and dtype its .npy header declares before it reads the
data.  So before any array is loaded: every .npy member's header must account for exactly the
size the zip declares for it (a header claiming more elements than the member holds is
refused), and all members together may inflate to at most :data:`MAX_INFLATION` times the
file's size plus :data:`SLACK_BYTES` (a zip bomb: a small file of zeros that declares
gigabytes).  Float arrays of real motions and distances compress by less than 2 : 1, so a
large library loads whatever its size (a 10,000-motion index is about 650 MB, its float32
matrix about 200 MB): the memory it takes is bounded by the file's own size, not by a fixed
limit.  Object arrays are never unpickled (numpy refuses them with ``allow_pickle=False``).
"""

from __future__ import annotations

import contextlib
import io
import math
import sys
import zipfile

import numpy as np

from mocapgeo.errors import MocapError
from mocapgeo.io import open_input

#: most the members of an .npz may inflate, as a multiple of the file's size
MAX_INFLATION = 20
#: inflated bytes always allowed on top (small files: names and tags compress well)
SLACK_BYTES = 64 * 2**20
#: the first bytes of a single .npy array
NPY_MAGIC = b"\x93NUMPY"


@contextlib.contextmanager
def open_npz(source, where: str | None = None):
    """The NpzFile of ``source`` (a path, or the file's bytes), its bounds checked first.

    where: the name errors give (default: the path).  A path is opened with
    :func:`mocapgeo.io.open_input` (regular files only), with no size limit of its own.
    MocapError for a member whose header disagrees with its size and for a file that inflates
    beyond the bound; other damage is left to numpy (ValueError, OSError, BadZipFile, ...).
    """
    if isinstance(source, (bytes, bytearray)):
        fh = io.BytesIO(source)
        where = where or "<stdin>"
    else:
        where = where or str(source)
        fh = open_input(str(source), limit=sys.maxsize)
    with fh:
        check_npz(fh, where)
        with np.load(fh, allow_pickle=False) as z:
            yield z


def check_npz(fh, where: str) -> None:
    """Refuse (MocapError) an .npz whose declared sizes break the module's bounds; ``fh`` is
    rewound.  A file that is not a zip is left to numpy to refuse, unless it is a lone .npy."""
    size = fh.seek(0, 2)
    fh.seek(0)
    try:
        zf = zipfile.ZipFile(fh)
    except zipfile.BadZipFile:
        fh.seek(0)
        if fh.read(len(NPY_MAGIC)) == NPY_MAGIC:
            raise MocapError("a single .npy array, not an .npz archive", where) from None
        fh.seek(0)
        return
    with zf:
        members = zf.infolist()
        inflated = sum(info.file_size for info in members)
        bound = MAX_INFLATION * size + SLACK_BYTES
        if inflated > bound:
            raise MocapError(f"its arrays would inflate from {size} to {inflated} bytes, beyond"
                             f" the {bound} bytes a file of this size may hold; refused", where)
        for info in members:
            if info.filename.endswith(".npy"):
                _check_member(zf, info, where)
    fh.seek(0)


def _check_member(zf: zipfile.ZipFile, info: zipfile.ZipInfo, where: str) -> None:
    """The member's .npy header must declare exactly the member's size (object arrays and
    members that are no .npy are left to numpy)."""
    with zf.open(info) as fp:
        try:
            version = np.lib.format.read_magic(fp)
            if version == (1, 0):
                shape, _, dtype = np.lib.format.read_array_header_1_0(fp)
            else:
                shape, _, dtype = np.lib.format.read_array_header_2_0(fp)
        except ValueError:
            return
        start = fp.tell()
    if dtype.hasobject:
        return
    needed = start + math.prod(shape) * dtype.itemsize
    if needed != info.file_size:
        name = info.filename.removesuffix(".npy")
        raise MocapError(f"its array {name!r} declares shape {shape} of {dtype} ({needed} "
                         f"bytes) in a member of {info.file_size} bytes; refused", where)
