"""File formats: ASF/AMC and BVH readers and writers, and atomic output.

    load(path, asf=None) -> Motion        .amc (skeleton found beside it, or ``asf``), .bvh
    load_skeleton(path) -> Skeleton       .asf
    dumps(motion, fmt) -> str             'bvh' or 'amc'
    save(motion, path, fmt=None)          format from the extension; '-' writes to stdout

Every problem with a file raises :class:`mocapgeo.MocapError` ``path:line: what is wrong``.
"""

from __future__ import annotations

import os
import stat
import sys

from mocapgeo.body.model import Skeleton
from mocapgeo.errors import MocapError
from mocapgeo.io.amc import read_amc, write_amc
from mocapgeo.io.asf import read_asf
from mocapgeo.io.atomic import write_text
from mocapgeo.io.bvh import read_bvh, write_bvh

FORMATS = ("bvh", "amc")


def format_of(path: str, fmt: str | None = None) -> str:
    """The format asked for, or guessed from ``path``'s extension."""
    if fmt:
        fmt = fmt.lower().lstrip(".")
        if fmt not in FORMATS:
            raise MocapError(f"unknown motion format {fmt!r} (known: {', '.join(FORMATS)})")
        return fmt
    ext = os.path.splitext(str(path))[1].lower().lstrip(".")
    if ext not in FORMATS:
        raise MocapError(f"cannot tell the format from the extension {('.' + ext) if ext else '(none)'}"
                         f" (use .bvh or .amc, or give the format)", path)
    return ext


#: the largest input file read, in bytes (motions, skeletons, labels, CSV and JSON matrices,
#: caches): a bound on memory for a file that is not what its name says (an .npz is bounded by
#: its own contents instead, :mod:`mocapgeo.io.npz`)
MAX_INPUT_BYTES = 256 * 2**20


def open_input(path: str, limit: int = MAX_INPUT_BYTES):
    """``path`` opened for binary reading if it is a regular file of at most ``limit`` bytes.

    A FIFO, device, socket or folder is refused (MocapError) without blocking on it, whether
    named directly or through a symlink (``x.bvh -> /dev/zero``).
    """
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0)
    try:
        fd = os.open(path, flags)
    except OSError as e:
        raise MocapError(e.strerror or str(e), path) from None
    try:
        st = os.fstat(fd)
        if stat.S_ISDIR(st.st_mode):
            raise MocapError("is a folder, not a file", path)
        if not stat.S_ISREG(st.st_mode):
            raise MocapError("not a regular file (a FIFO, device or socket is never read)", path)
        if st.st_size > limit:
            raise MocapError(f"file of {st.st_size} bytes is over the {limit}-byte limit of "
                             "an input", path)
        os.set_blocking(fd, True)
    except BaseException:
        os.close(fd)
        raise
    return os.fdopen(fd, "rb")


def read_bytes(path: str, limit: int = MAX_INPUT_BYTES) -> bytes:
    """The bytes of a regular file (see :func:`open_input`), or of standard input for ``'-'``;
    more than ``limit`` bytes are refused."""
    try:
        if str(path) == "-":
            data = sys.stdin.buffer.read(limit + 1)
        else:
            with open_input(path, limit) as fh:
                data = fh.read(limit + 1)
    except OSError as e:
        raise MocapError(e.strerror or str(e), path) from None
    if len(data) > limit:
        raise MocapError(f"more than the {limit}-byte limit of an input", path)
    return data


def read_text(path: str) -> str:
    """The file's text (``'-'``: standard input), LF and CRLF alike (newlines made LF).

    UTF-8 (a leading byte-order mark is dropped), else Latin-1.
    """
    data = read_bytes(path)
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError:
        text = data.decode("latin-1")
    return text.replace("\r\n", "\n").replace("\r", "\n")


def load_skeleton(path: str):
    """Read an ASF skeleton."""
    return read_asf(read_text(path), str(path))


def find_asf(amc_path: str) -> str:
    """The skeleton of an AMC: ``16_15.amc`` -> ``16.asf`` beside it, else the only ``.asf``."""
    folder = os.path.dirname(os.path.abspath(amc_path))
    stem = os.path.basename(amc_path).rsplit(".", 1)[0]
    subject = stem.split("_")[0]
    candidate = os.path.join(folder, subject + ".asf")
    if os.path.isfile(candidate):
        return candidate
    asfs = sorted(f for f in os.listdir(folder) if f.lower().endswith(".asf"))
    if len(asfs) == 1:
        return os.path.join(folder, asfs[0])
    if not asfs:
        raise MocapError("no skeleton: no .asf beside it (give one: asf)", amc_path)
    raise MocapError(f"no skeleton: {subject}.asf is not beside it and {len(asfs)} .asf files are"
                     " (choose one: asf)", amc_path)


def load(path: str, asf=None):
    """Read a motion file (.amc or .bvh). ``asf``: an ASF path or Skeleton for AMC files.

    ``'-'`` reads standard input: BVH (it starts with ``HIERARCHY``), or AMC given ``asf``.
    """
    path = str(path)
    if path == "-":
        text = read_text(path)
        if text.lstrip()[:9].upper() == "HIERARCHY":
            return read_bvh(text, "<stdin>")
        if asf is None:
            raise MocapError("standard input is not BVH; for AMC on stdin give the skeleton"
                             " (asf)", "<stdin>", 1)
        skel = asf if isinstance(asf, Skeleton) else load_skeleton(asf)
        return read_amc(text, skel, "<stdin>")
    ext = os.path.splitext(path)[1].lower()
    if ext == ".bvh":
        return read_bvh(read_text(path), path)
    if ext == ".amc":
        skel = asf if isinstance(asf, Skeleton) else load_skeleton(asf or find_asf(path))
        return read_amc(read_text(path), skel, path)
    raise MocapError("not a motion file (expected .amc or .bvh)", path)


def dumps(motion, fmt: str) -> str:
    """The text of ``motion`` in format 'bvh' or 'amc'."""
    fmt = format_of("", fmt)
    if fmt == "bvh":
        return write_bvh(motion)
    return write_amc(motion)


def save(motion, path: str, fmt: str | None = None) -> None:
    """Write ``motion`` atomically (temporary file, then rename); '-' writes to stdout."""
    write_text(path, dumps(motion, format_of(path, fmt)))
