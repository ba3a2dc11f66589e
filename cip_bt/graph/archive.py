"""A saved graph's arrays file: an ``.npz`` archive written deterministically, read within
limits.

Writing (:func:`write_arrays`) gives the same bytes for the same arrays: members are
deflated with a fixed timestamp, so the file can be named by its own checksum.

Reading (:func:`read_arrays`) never unpickles and never trusts a size. Before a member
is inflated, the archive's member count, each member's declared size
(``ZipInfo.file_size``) and their total are checked against the
:class:`~cip_bt.graph.limits.GraphLimits`; then the member's ``.npy`` header is read from
the stream, and its shape and dtype must account for exactly the declared size. Only
then is an array of that size allocated, and the member inflated into it; a member that
inflates to more or less than it declared is refused. So a small archive that would
inflate to gigabytes (a zip bomb) is refused having inflated nothing.
"""

from __future__ import annotations

import io
import lzma
import math
import struct
import zipfile
import zlib
from collections.abc import Mapping
from typing import cast

import numpy as np

from cip_bt.errors import GraphFileError
from cip_bt.graph.limits import GraphLimits
from cip_bt.graph.schema import one_line

__all__ = ["read_arrays", "write_arrays"]

_EPOCH = (1980, 1, 1, 0, 0, 0)
_CHUNK = 4 << 20
_DTYPES = (np.dtype(np.float64), np.dtype(np.int64), np.dtype(np.int32))
# What reading a damaged archive can raise, from zipfile, zlib, lzma, bz2 and numpy.
_ARCHIVE_ERRORS = (
    zipfile.BadZipFile,
    zlib.error,
    lzma.LZMAError,
    struct.error,
    EOFError,
    ValueError,
    OSError,
    KeyError,
    TypeError,
    IndexError,
    NotImplementedError,
    RuntimeError,
    OverflowError,
    SyntaxError,  # numpy parses a header's dict with ast.literal_eval
)


def write_arrays(arrays: Mapping[str, np.ndarray]) -> bytes:
    """An ``.npz`` archive of ``arrays``, compressed, with fixed member timestamps."""
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        for key, value in arrays.items():
            info = zipfile.ZipInfo(f"{key}.npy", date_time=_EPOCH)
            info.compress_type = zipfile.ZIP_DEFLATED
            with archive.open(info, "w", force_zip64=True) as member:
                np.lib.format.write_array(member, np.asarray(value), allow_pickle=False)
    return buffer.getvalue()


def read_arrays(data: bytes, label: str, *, limits: GraphLimits) -> dict[str, np.ndarray]:
    """The arrays of an ``.npz`` archive; GraphFileError naming the file and the array.

    Raises:
        GraphFileError: not a readable archive; too many members, or members too large
            (declared sizes, before anything is inflated; the message names the limit
            and how to raise it); a member that is not an ``.npy`` array of float64 or
            integers whose header accounts for its size; a second copy of a member.
    """
    try:
        archive = zipfile.ZipFile(io.BytesIO(data))
        infos = archive.infolist()
    except _ARCHIVE_ERRORS as exc:
        raise GraphFileError(f"{label}: not a readable .npz archive ({one_line(exc)})") from None
    _check_declared(infos, label, limits)
    arrays: dict[str, np.ndarray] = {}
    with archive:
        for info in infos:
            key = info.filename.removesuffix(".npy")
            if key == info.filename or key in arrays:
                reason = "not an .npy member" if key == info.filename else "a second copy"
                raise GraphFileError(f"{label}: member {info.filename!r}: {reason}")
            try:
                with archive.open(info) as member:
                    arrays[key] = _read_npy(cast(io.BufferedIOBase, member), info.file_size)
            except _ARCHIVE_ERRORS as exc:
                raise GraphFileError(
                    f"{label}: array {key!r}: cannot be read ({one_line(exc)})"
                ) from None
    return arrays


def _check_declared(infos: list[zipfile.ZipInfo], label: str, limits: GraphLimits) -> None:
    """The member count, each member's declared size and the total, before inflating."""
    if len(infos) > limits.members:
        raise GraphFileError(f"{label}: {limits.exceeded('members', len(infos), 'its arrays')}")
    total = 0
    for info in infos:
        if info.file_size > limits.member_bytes:
            what = f"member {info.filename!r} inflated"
            message = limits.exceeded("member_bytes", info.file_size, what)
            raise GraphFileError(f"{label}: {message}")
        total += info.file_size
    if total > limits.total_bytes:
        raise GraphFileError(
            f"{label}: {limits.exceeded('total_bytes', total, 'its arrays inflated')}"
        )


def _read_npy(stream: io.BufferedIOBase, size: int) -> np.ndarray:
    """One ``.npy`` member of declared ``size`` bytes: its header checked against the size
    before its data is inflated into an array allocated for exactly that size."""
    version = np.lib.format.read_magic(stream)
    if version == (1, 0):
        shape, fortran, dtype = np.lib.format.read_array_header_1_0(stream)
    elif version == (2, 0):
        shape, fortran, dtype = np.lib.format.read_array_header_2_0(stream)
    else:
        raise ValueError(f".npy format version {version} is not supported")
    if dtype not in _DTYPES:
        raise ValueError(f"dtype {dtype} (expected float64 or an integer)")
    if any(n < 0 for n in shape):
        raise ValueError(f"shape {shape} has a negative size")
    count, offset = math.prod(shape), stream.tell()
    if count * dtype.itemsize != size - offset:
        raise ValueError(f"{size - offset} bytes of data for shape {shape} of {dtype}")
    flat = np.empty(count, dtype=dtype)
    view = flat.data.cast("B")
    filled = 0
    while filled < len(view):
        # in chunks: a stream's readinto reads into a temporary of the size asked for
        got = stream.readinto(view[filled : filled + _CHUNK])
        if not got:
            raise ValueError(f"{filled} bytes of data for shape {shape} of {dtype}")
        filled += got
    if stream.read(1):
        raise ValueError(f"more data than shape {shape} of {dtype} holds")
    if fortran:
        return np.ascontiguousarray(flat.reshape(shape, order="F"))
    return flat.reshape(shape)
