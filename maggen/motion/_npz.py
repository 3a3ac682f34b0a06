"""An ``.npz`` archive in a buffer (the file read once), its arrays read without copies.

``numpy.load`` reads each member through ``zipfile`` (chunked reads, a copy per chunk, then a copy
into the array). An AMASS file's members are stored uncompressed (``np.savez``), so an array can be
a read-only view into the file's bytes once the zip and ``.npy`` headers are parsed; the zip
CRC-32 of each member is still checked. Compressed or encrypted members and unusual ``.npy``
versions go through ``zipfile`` / ``numpy.lib.format`` as before. Object arrays are refused
(never unpickled), as ``numpy.load(..., allow_pickle=False)`` does.
"""
from __future__ import annotations

import io
import re
import struct
import zipfile
import zlib

import numpy as np

_NPY_MAGIC = b"\x93NUMPY"
# The header numpy writes: {'descr': '<f8', 'fortran_order': False, 'shape': (1800, 156), }
_HEADER = re.compile(r"\{'descr': '([<>|=]?[a-zA-Z]\d*)', 'fortran_order': (True|False), "
                     r"'shape': \(([\d, ]*)\), \}\s*$")
ZIP_MAGICS = (b"PK\x03\x04", b"PK\x05\x06")


class PickleRefused(ValueError):
    """A member holds an object array: reading it would need pickle, which is never allowed."""


class NpzView:
    """The members of an ``.npz`` archive whose bytes are ``data`` (bytes, mmap or any buffer), by
    name without ``.npy``. ``fp``: the open file ``data`` maps, for ``zipfile`` to read the
    directory from (default: a stream over ``data`` itself, which copies a non-bytes buffer).

    Raises ``zipfile.BadZipFile`` if ``data`` is not a zip archive. ``self[key]`` raises KeyError
    for a missing key, :class:`PickleRefused` for an object (pickled) array, ``zipfile.BadZipFile``
    for a member whose data are truncated or fail the CRC check, ValueError for a malformed
    ``.npy`` header (and whatever ``zipfile`` raises for a corrupt compressed member). The arrays are read-only views of
    ``data``.
    """

    def __init__(self, data, fp=None):
        self._data = data
        self._zip = zipfile.ZipFile(fp if fp is not None else io.BytesIO(data))
        self._members = {(n[:-4] if n.endswith(".npy") else n): n for n in self._zip.namelist()}
        self.files = list(self._members)

    def __enter__(self) -> "NpzView":
        return self

    def __exit__(self, *exc) -> None:
        self._zip.close()

    def _member(self, name: str) -> memoryview | bytes:
        info = self._zip.getinfo(name)
        if info.compress_type != zipfile.ZIP_STORED or info.flag_bits & 0x1:
            return self._zip.read(name)  # inflates and checks the CRC
        h = info.header_offset
        local = bytes(self._data[h:h + 30]) if h >= 0 else b""
        if len(local) < 30 or local[:4] != b"PK\x03\x04":
            raise zipfile.BadZipFile(f"bad local file header for member {name!r}")
        n_name, n_extra = struct.unpack("<HH", local[26:30])
        start = h + 30 + n_name + n_extra
        end = start + info.compress_size
        if end > len(self._data):
            raise zipfile.BadZipFile(f"member {name!r} is truncated")
        raw = memoryview(self._data)[start:end]
        if zlib.crc32(raw) != info.CRC:
            raise zipfile.BadZipFile(f"Bad CRC-32 for file {name!r}")
        return raw

    def __getitem__(self, key: str) -> np.ndarray:
        name = self._members[key]
        raw = self._member(name)
        if len(raw) < 12 or bytes(raw[:6]) != _NPY_MAGIC:
            raise ValueError(f"member {name!r} is not a .npy array")
        major = raw[6]
        if major == 1:
            (hlen,), hstart = struct.unpack("<H", raw[8:10]), 10
        elif major == 2:
            (hlen,), hstart = struct.unpack("<I", raw[8:12]), 12
        else:  # version 3 (utf-8 header) and anything newer: numpy's own reader
            return _numpy_read(raw)
        if hstart + hlen > len(raw):
            raise ValueError(f"member {name!r}: .npy header runs past the member")
        shape, fortran, dtype = _header(raw, major, hstart, hlen)
        if dtype.hasobject:
            raise PickleRefused("Object arrays cannot be loaded when allow_pickle=False")
        if any(d < 0 or d > 1 << 40 for d in shape) or dtype.itemsize == 0:
            raise ValueError(f"member {name!r}: shape {shape} of {dtype} is not a plain array")
        count = int(np.prod(shape, dtype=np.int64))
        offset = hstart + hlen
        if len(raw) - offset < count * dtype.itemsize:
            raise zipfile.BadZipFile(f"member {name!r}: array data are truncated")
        a = np.frombuffer(raw, dtype=dtype, count=count, offset=offset)
        return a.reshape(shape[::-1]).T if fortran else a.reshape(shape)


def _header(raw, major: int, hstart: int, hlen: int) -> tuple[tuple[int, ...], bool, np.dtype]:
    """(shape, fortran_order, dtype) of a version 1/2 ``.npy`` header; the exact layout numpy
    writes is parsed directly (``ast.literal_eval`` cost more than reading the array), anything
    else by ``numpy.lib.format``."""
    m = _HEADER.match(bytes(raw[hstart:hstart + hlen]).decode("latin1"))
    if m is not None:
        shape = tuple(int(x) for x in m.group(3).split(",") if x.strip())
        try:
            dtype = np.dtype(m.group(1))
        except TypeError as e:  # e.g. '<x8'
            raise ValueError(f"dtype {m.group(1)!r}: {e}") from None
        return shape, m.group(2) == "True", dtype
    fp = io.BytesIO(bytes(raw[:hstart + hlen]))
    np.lib.format.read_magic(fp)
    read_header = np.lib.format.read_array_header_1_0 if major == 1 else np.lib.format.read_array_header_2_0
    try:
        return read_header(fp)
    except Exception as e:  # numpy parses the header as a Python literal: any parse error
        raise ValueError(f"malformed .npy header ({type(e).__name__}: {e})") from None


def _numpy_read(raw) -> np.ndarray:
    """numpy's own ``.npy`` reader (never unpickling), its refusal of object arrays as
    :class:`PickleRefused`."""
    try:
        return np.lib.format.read_array(io.BytesIO(raw), allow_pickle=False)
    except ValueError as e:
        if "allow_pickle" in str(e):
            raise PickleRefused(str(e)) from None
        raise
