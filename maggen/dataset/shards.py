"""HDF5 shard files: writing one record, reading it back, sealing parts into shards atomically.

Layout (docs/format.md, schema 3): ``/sequences/<sequence id>/`` holds ``t``, two float32
*column blocks* (``_f32``: the noisy signals and rotations, stored contiguous; ``_f32z``: the
smooth arrays, compressed) and per variant ``<variant>/_f32`` and ``<variant>/flags``. A block is a
``(T, C)`` dataset; the group's ``layout`` attribute maps each record key to its block and
columns, and its ``attrs`` attribute holds the sequence attributes as one JSON object (h5py's
fixed cost per dataset and attribute was a large part of the write). Derived keys
(``<v>/inputs``) are not stored: :func:`read_sequence` computes them, and gives back the same
record from every schema (1: one dataset per key; 2: a ``columns`` attribute per block and the
inputs stored).

A *part* is one finished sequence in a plain binary file (:func:`write_part`), written by the job
that made it; :func:`seal_shard` writes parts into a shard — the only HDF5 write of a sequence.
Every file is written under a temporary name in the same folder and renamed into place, so a file
with a final name is always complete.
"""
from __future__ import annotations

import errno
import functools
import hashlib
import json
import math
import os
import threading
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np

# Blosc (codec "lz4") runs single-threaded unless asked otherwise: generation parallelises over
# processes, and a frames/s figure per core must not borrow other cores.
os.environ.setdefault("BLOSC_NTHREADS", "1")
try:  # registers the Blosc filter (id 32001) with HDF5, for writing and for reading
    import hdf5plugin as _hdf5plugin
except ImportError:  # pragma: no cover - optional: "lz4" then unavailable
    _hdf5plugin = None

from .. import __version__
from .._json import json_default
from ..constants import IMU_NAMES, JOINT_NAMES
from ..errors import InputError, MaggenError
from .record import BASE_KEYS, DERIVED_KEYS, SCHEMA_VERSION, VARIANT_KEYS, check_record, is_derived, variants_of

FORMAT_NAME = "maggen-shard"
#: Root attributes written to every shard (and part) file.
WORLD_FRAME = "right-handed, Y up, floor y = 0, +X north, +Z east; metres, seconds, radians, microtesla"


class OutputError(MaggenError, OSError):
    """The output folder cannot be written (disk full, permissions, ...). Nothing partial is left."""


#: Keys (last path component) that compress well: smooth or low-entropy arrays.
COMPRESSIBLE = frozenset({"t", "flags", "poses", "joints", "trans", "pos_gt", "B_true"})


@dataclass(frozen=True)
class Compression:
    """HDF5 filter settings for signal datasets.

    codec: ``"lz4"`` (Blosc with LZ4, HDF5 filter 32001 from ``hdf5plugin``: 4-5x faster than
    lzf on this data at about the same ratio), ``"lzf"``, ``"gzip"`` or ``"none"``.
    level: gzip level, or Blosc's clevel, 1..9.
    shuffle: byte shuffle first (default on: output 4–16 % smaller for ~4 % more write time;
    Blosc's own shuffle for lz4, HDF5's filter 2 otherwise). chunk_frames: frames per chunk along T.
    keys: ``"auto"`` compresses only the keys in :data:`COMPRESSIBLE` (the others — noisy float
    signals and rotations — shrink only to 0.78–0.93 of their size with lzf + shuffle at 2.6x the
    write time, docs/generate.md) and stores the rest unfiltered and contiguous; ``"all"``
    compresses every key.
    """

    codec: str = "lzf"
    level: int = 4
    shuffle: bool = True
    chunk_frames: int = 8192
    keys: str = "auto"

    def kwargs(self, shape: tuple[int, ...], key: str = "") -> dict:
        """``create_dataset`` keyword arguments for a dataset of ``shape`` named ``key``.

        Filtered datasets are chunked along time; unfiltered ones are stored contiguous (one block
        per sequence: what one chunk per sequence would be, without the chunk index and the chunk
        cache's extra copy). Datasets record no creation times (``track_times=False``,
        ~0.07 ms less per dataset; nothing reads them).
        """
        if shape[0] == 0 or self.codec == "none" or (
                self.keys == "auto" and key.rsplit("/", 1)[-1] not in COMPRESSIBLE
                and key.rsplit("/", 1)[-1] != BLOCK_COMPRESSED):
            return {"track_times": False}
        kw: dict = {"chunks": (min(shape[0], self.chunk_frames), *shape[1:]),
                    "shuffle": bool(self.shuffle), "track_times": False}
        if self.codec == "lz4":
            if _hdf5plugin is None:
                raise InputError("compression lz4 needs the hdf5plugin package (pip install hdf5plugin)",
                                 "generate config")
            shuffle = _hdf5plugin.Blosc.SHUFFLE if self.shuffle else _hdf5plugin.Blosc.NOSHUFFLE
            kw["shuffle"] = False
            kw.update(_hdf5plugin.Blosc(cname="lz4", clevel=int(self.level), shuffle=shuffle))
        elif self.codec == "gzip":
            kw.update(compression="gzip", compression_opts=int(self.level))
        else:
            kw.update(compression="lzf")
        return kw


#: The sequence group's attribute holding every sequence attribute (a JSON object, schema 2).
ATTRS_NAME = "attrs"
#: The sequence group's attribute describing its datasets (schema 3; a JSON object, docs/format.md):
#: ``{dataset path: {"columns": [[key, c0, c1, trailing shape, unit], ...]} | {"shape", "unit"}}``.
LAYOUT_NAME = "layout"
#: Names of the column blocks inside a sequence group (or a variant subgroup).
BLOCK_PLAIN, BLOCK_COMPRESSED = "_f32", "_f32z"
#: Column order of the blocks. Per variant, ``R_err``, ``acc_G`` (what the corrector inputs are
#: computed from) and ``delta`` come first and adjacent, so the training reader gets them with one
#: hyperslab read.
_BASE_PLAIN = ("acc_S", "gyr_S", "mag_S", "R_gt", "mag_dev", "heading_dev")
_BASE_COMPRESSED = ("B_true", "joints", "pos_gt", "poses", "trans")
_VARIANT_PLAIN = ("R_err", "acc_G", "delta", "theta", "gyr_G")


def _blocks(record: Mapping[str, np.ndarray], compression: "Compression"
            ) -> list[tuple[str, list[str]]]:
    """``[(block dataset path, [record keys in column order])]``; keys not in any block (``t``,
    ``*/flags``, anything unexpected) are written as datasets of their own."""
    comp = _BASE_COMPRESSED if compression.keys == "auto" else ()
    out = [(BLOCK_PLAIN, [k for k in _BASE_PLAIN + tuple(x for x in _BASE_COMPRESSED if x not in comp)
                          if k in record]),
           (BLOCK_COMPRESSED, [k for k in comp if k in record])]
    for v in variants_of(record):
        out.append((f"{v}/{BLOCK_PLAIN}", [f"{v}/{k}" for k in _VARIANT_PLAIN if f"{v}/{k}" in record]))
    return [(name, keys) for name, keys in out if keys]


#: Algorithm of the content and shard checksums written now. xxh3-128 hashes at ~29 GB/s on the
#: reference machine against sha256's 1.1 GB/s (with SHA-NI): the two sha256 passes over every
#: record and shard were a tenth of the generation time. Integrity, not authentication, is the
#: job here. Checksum strings carry the algorithm: ``"xxh3-128:<32 hex digits>"``; a bare 64-digit
#: hex string (schema 2.0) is sha256.
CHECKSUM_ALGO = "xxh3-128"


def checksum_hasher(algo: str):
    """A fresh incremental hasher (``update(bytes)``, ``hexdigest()``) for ``algo``
    (``"xxh3-128"`` or ``"sha256"``)."""
    if algo == "xxh3-128":
        import xxhash

        return xxhash.xxh3_128()
    if algo == "sha256":
        return hashlib.sha256()
    raise InputError(f"checksum algorithm {algo!r}: expected xxh3-128 or sha256", "checksum")


def checksum_algo(checksum: str) -> str:
    """The algorithm of a checksum string (``"sha256"`` for a bare hex digest, schema 2.0)."""
    return checksum.split(":", 1)[0] if ":" in checksum else "sha256"


def checksum_string(algo: str, h) -> str:
    """The checksum string of a finished hasher: ``"<algo>:<hex>"`` (sha256: the bare hex)."""
    return h.hexdigest() if algo == "sha256" else f"{algo}:{h.hexdigest()}"


def record_checksum(record: Mapping[str, np.ndarray], algo: str = CHECKSUM_ALGO,
                    derived: bool = False) -> str:
    """Content checksum over the stored arrays of a record (key, dtype, shape and C-order bytes,
    keys sorted; derived keys such as ``<v>/inputs`` left out, or included with ``derived``, as
    schema 2 did), as ``"xxh3-128:<hex>"`` (``algo="sha256"``: the bare hex digest of schema 2.0).

    Independent of compression and chunking: equal checksums mean byte-identical arrays.
    """
    h = checksum_hasher(algo)
    for key in sorted(k for k in record if derived or not is_derived(k)):
        a = np.ascontiguousarray(record[key])
        h.update(f"{key}|{a.dtype.str}|{a.shape}\n".encode())
        h.update(a.view(np.uint8).reshape(-1) if a.size else b"")
    return checksum_string(algo, h)


def file_checksum(path: str | Path, algo: str = CHECKSUM_ALGO) -> str:
    """Checksum of a file's bytes, tagged like :func:`record_checksum`."""
    with open(path, "rb", buffering=0) as f:
        return _hash_fileobj(f, algo)


def _hash_fileobj(f, algo: str, bufsize: int = 1 << 22) -> str:
    # One reused buffer: no allocation per chunk (a memory map would count the whole file in the
    # process's peak RSS).
    h = checksum_hasher(algo)
    buf = bytearray(bufsize)
    view = memoryview(buf)
    while n := f.readinto(buf):
        h.update(view[:n])
    return checksum_string(algo, h)


def _spec(key: str):
    if "/" in key:
        return VARIANT_KEYS[key.split("/", 1)[1]]
    return BASE_KEYS[key]


def _root_attrs(f: h5py.File, split: str | None) -> None:
    f.attrs["format"] = FORMAT_NAME
    f.attrs["schema_version"] = SCHEMA_VERSION
    f.attrs["maggen_version"] = __version__
    f.attrs["imu_names"] = json.dumps(list(IMU_NAMES))
    f.attrs["joint_names"] = json.dumps(list(JOINT_NAMES))
    f.attrs["world_frame"] = WORLD_FRAME
    f.attrs["rotation_convention"] = "3x3 matrices on column vectors, R_GS maps sensor to world, row-major"
    if split is not None:
        f.attrs["split"] = split


def write_sequence(group: h5py.Group, record: Mapping[str, np.ndarray], attrs: Mapping,
                   compression: Compression) -> None:
    """Write one record into an (empty) HDF5 group: ``t`` and the flags as datasets, the float32
    keys as column blocks (``columns`` attribute: JSON ``[[key, first column, end column,
    trailing shape, unit], ...]``, keys relative to the block's group); plain datasets carry a
    ``unit`` attribute.

    ``attrs``: sequence attributes (JSON-serialisable), stored as one JSON object in the group's
    ``attrs`` attribute.
    """
    in_block, layout = set(), {}
    for name, keys in _blocks(record, compression):
        T = record[keys[0]].shape[0]
        cols, c = [], 0
        for k in keys:
            a = record[k]
            if a.dtype != np.float32 or a.shape[0] != T:
                raise InputError(f"key {k!r}: expected float32 with {T} frames for block {name}", group.name)
            n = math.prod(a.shape[1:])
            cols.append([k.rsplit("/", 1)[-1], c, c + n, list(a.shape[1:]), _spec(k)[2]])
            c += n
        # a reused buffer: a fresh one per block cost 3-4x the copy itself (cold memory); HDF5 has
        # copied the data when create_dataset returns
        block = _thread_scratch().array(f"block:{name}", (T, c), np.float32)
        for k, (_, c0, c1, _, _) in zip(keys, cols):
            block[:, c0:c1] = record[k].reshape(T, -1)
        group.create_dataset(name, data=block, **compression.kwargs(block.shape, name))
        layout[name] = {"columns": cols}
        in_block.update(keys)
    for key in sorted(k for k in set(record) - in_block if not is_derived(k)):  # derived: not stored
        a = record[key]
        group.create_dataset(key, data=a, **compression.kwargs(a.shape, key))
        layout[key] = {"shape": list(a.shape[1:]), "unit": _spec(key)[2]}  # meanings: docs/format.md
    # two JSON attributes for everything: h5py's fixed cost per attribute (~0.07-0.15 ms) made the
    # ~30 separate attributes of schema 1, and the per-dataset ones of schema 2, a large part of
    # the write
    group.attrs[LAYOUT_NAME] = json.dumps(layout, separators=(",", ":"))
    group.attrs[ATTRS_NAME] = json.dumps(dict(attrs), separators=(",", ":"), allow_nan=False,
                                         default=json_default)


class _Scratch:
    """Named buffers reused from one sequence to the next on the write path (one set per thread).
    Buffers above ``limit_bytes`` are not kept (a very long sequence must not pin its size)."""

    def __init__(self, limit_bytes: int = 64 << 20):
        self.limit = limit_bytes
        self.bufs: dict[str, np.ndarray] = {}

    def array(self, name: str, shape, dtype) -> np.ndarray:
        dtype = np.dtype(dtype)
        n = int(np.prod(shape, dtype=np.int64)) * dtype.itemsize
        if n > self.limit:
            return np.empty(shape, dtype)
        buf = self.bufs.get(name)
        if buf is None or buf.nbytes < n:
            buf = self.bufs[name] = np.empty(n, np.uint8)
        return buf[:n].view(dtype).reshape(shape)


_LOCAL = threading.local()


def _release_scratch() -> None:
    """Drop this thread's write-path buffers (after a run: they are only worth keeping between
    the sequences of one run)."""
    _LOCAL.scratch = None


def _thread_scratch() -> _Scratch:
    s = getattr(_LOCAL, "scratch", None)
    if s is None:
        s = _LOCAL.scratch = _Scratch()
    return s


def _atomic_path(path: Path):
    """(temp path) for writing ``path`` atomically: same folder, hidden, pid-tagged."""
    return path.with_name(f".{path.name}.tmp-{os.getpid()}")


def _os_error(e: OSError, path: Path) -> OutputError:
    reason = {errno.ENOSPC: "disk full", errno.EDQUOT: "disk quota exceeded",
              errno.EACCES: "permission denied", errno.EROFS: "read-only file system"}.get(
        getattr(e, "errno", None), str(e).splitlines()[0] if str(e) else type(e).__name__)
    return OutputError(f"{path}: cannot write output ({reason}); nothing partial was left")


def _publish(tmp: Path, path: Path, sync: bool = True) -> None:
    # fsync only matters for a machine crash (a killed process loses nothing in the page cache):
    # shards are synced; parts are not (a part lost to a power cut is regenerated on resume).
    if sync:
        with open(tmp, "rb") as f:
            os.fsync(f.fileno())
    os.replace(tmp, path)


#: Suffix and first bytes of a part file (below).
PART_SUFFIX = ".part"
_PART_MAGIC = b"maggen-part\x00"
_PART_ALIGN = 64


def _write_all(fd: int, buffers: list) -> None:
    # os.writev may write less than asked (signals, pipe-like files): go on until all is out.
    views = [memoryview(b).cast("B") for b in buffers if len(memoryview(b).cast("B"))]
    while views:
        n = os.writev(fd, views[:1024])
        while n and views:
            k = len(views[0])
            if n >= k:
                n -= k
                views.pop(0)
            else:
                views[0] = views[0][n:]
                n = 0


def write_part(path: str | Path, seq_id: str, record: Mapping[str, np.ndarray], attrs: Mapping,
               split: str | None = None) -> int:
    """Write one finished sequence as a *part* file, atomically; return its size in bytes.

    A part is the durable copy of one job's output until it is packed into a shard: a 12-byte magic
    ``maggen-part\\0``, the header length (uint64 LE), a JSON header (``id``, ``split``, ``attrs``,
    ``arrays``: ``[[key, dtype str, shape, byte offset], ...]``), then each array's raw C-order bytes
    at 64-byte aligned offsets. It is not HDF5: writing the sequence through HDF5 twice (part, then
    the object copy into the shard) cost more than all the physics of a frame; the shard is the
    only HDF5 write now, done by :func:`seal_shard`. Raises :class:`OutputError` (temp file
    removed) if the folder cannot be written.
    """
    path = Path(path)
    check_record(record, seq_id)
    keys = sorted(k for k in record if not is_derived(k))
    arrays = [np.ascontiguousarray(record[k]) for k in keys]
    table, offset = [], 0
    for k, arr in zip(keys, arrays):
        table.append([k, arr.dtype.str, list(arr.shape), offset])
        offset += -(-arr.nbytes // _PART_ALIGN) * _PART_ALIGN
    header = json.dumps({"version": 1, "id": seq_id, "split": split, "attrs": dict(attrs), "arrays": table},
                        separators=(",", ":"), allow_nan=False, default=json_default).encode()
    lead = len(_PART_MAGIC) + 8 + len(header)
    pad0 = -lead % _PART_ALIGN
    buffers: list = [_PART_MAGIC, (len(header) + pad0).to_bytes(8, "little"), header, b" " * pad0]
    for arr in arrays:
        buffers.append(arr.reshape(-1).view(np.uint8) if arr.size else b"")
        buffers.append(bytes(-arr.nbytes % _PART_ALIGN))
    tmp = _atomic_path(path)
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
        try:
            _write_all(fd, buffers)
        finally:
            os.close(fd)
        _publish(tmp, path, sync=False)
    except OSError as e:
        tmp.unlink(missing_ok=True)
        raise _os_error(e, path) from None
    return path.stat().st_size


@dataclass
class Part:
    """A part file read back: the sequence id, its split, record and attributes."""

    seq_id: str
    split: str | None
    record: dict
    attrs: dict


def _part_header(f, size: int) -> tuple[dict, int]:
    """(header, offset of the data) of an open part file; ValueError if it is not a whole part
    header. The header length is checked against the file size before it is read (a corrupt
    length must not ask for exabytes)."""
    lead = f.read(len(_PART_MAGIC) + 8)
    if len(lead) < len(_PART_MAGIC) + 8 or lead[:len(_PART_MAGIC)] != _PART_MAGIC:
        raise ValueError("bad magic: not a maggen part file")
    n = int.from_bytes(lead[len(_PART_MAGIC):], "little")
    if n > size - len(lead):
        raise ValueError(f"header of {n} bytes in a file of {size}")
    head = json.loads(f.read(n))
    if not isinstance(head, dict) or not isinstance(head.get("arrays"), list):
        raise ValueError("header without an array table")
    return head, len(lead) + n


def _array_end(dtype, shape, offset) -> int:
    n = math.prod(int(x) for x in shape)
    if n < 0 or int(offset) < 0 or n > 1 << 48:
        raise ValueError(f"array of shape {shape} at offset {offset}")
    return int(offset) + n * np.dtype(dtype).itemsize


def part_is_complete(path: str | Path) -> bool:
    """Whether a part file holds its whole header and every array (reads the header only): a part
    truncated by a machine crash (parts are not fsynced) is found before it is packed."""
    path = Path(path)
    try:
        size = path.stat().st_size
        with open(path, "rb") as f:
            head, base = _part_header(f, size)
        end = max((_array_end(dt, shape, off) for _k, dt, shape, off in head["arrays"]), default=0)
        return base + end <= size
    except (OSError, ValueError, KeyError, TypeError, OverflowError):
        return False


def read_part(path: str | Path, _scratch: "_Scratch | None" = None) -> Part:
    """Read a part file written by :func:`write_part`. Raises :class:`InputError` naming the file if
    it is not a complete part (a part under its final name always is: it was renamed into place).

    ``_scratch`` (internal): read into these reused buffers; the record's arrays then live only
    until the next read into the same scratch.
    """
    path = Path(path)
    size = path.stat().st_size
    with open(path, "rb", buffering=0) as f:
        try:
            head, base = _part_header(f, size)
            record = {}
            for key, dtype, shape, offset in head["arrays"]:
                if base + _array_end(dtype, shape, offset) > size:
                    raise ValueError(f"array {key!r} runs past the end of the file")
                arr = (np.empty(shape, np.dtype(dtype)) if _scratch is None
                       else _scratch.array(f"part:{key}", shape, np.dtype(dtype)))
                f.seek(base + offset)
                if arr.nbytes and f.readinto(arr.reshape(-1).view(np.uint8)) != arr.nbytes:
                    raise ValueError(f"array {key!r} is truncated")
                record[key] = arr
            return Part(str(head["id"]), head.get("split"), record, dict(head["attrs"]))
        except (ValueError, KeyError, TypeError, OverflowError) as e:
            raise InputError(f"corrupt part file ({e})", str(path)) from None


def write_shard(parts: Iterable[str | Path], shard_path: str | Path, split: str | None,
                compression: Compression | None = None) -> tuple[Path, list[tuple[str, dict]]]:
    """First step of sealing a shard: write part files into the shard's temporary file (the layout
    of :func:`write_sequence`, filtered with ``compression``, default :class:`Compression`\\ ()).

    Returns ``(temporary path, [(sequence id, attributes)] in part order)``; the shard gets its
    final name with :func:`publish_shard`. On an error the temporary file is removed
    (:class:`OutputError` if the folder cannot be written). The parts are left in place.
    """
    compression = compression or Compression()
    shard_path = Path(shard_path)
    tmp = _atomic_path(shard_path)
    done: list[tuple[str, dict]] = []
    try:
        with h5py.File(tmp, "w", libver="latest") as dst:
            _root_attrs(dst, split)
            seqs = dst.create_group("sequences")
            scratch = _thread_scratch()
            for p in parts:
                part = read_part(p, scratch)
                write_sequence(seqs.create_group(part.seq_id), part.record, part.attrs, compression)
                done.append((part.seq_id, part.attrs))
            dst.attrs["n_sequences"] = len(done)
    except OSError as e:
        tmp.unlink(missing_ok=True)
        raise _os_error(e, shard_path) from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return tmp, done


def publish_shard(tmp: str | Path, shard_path: str | Path, with_checksum: bool = False) -> str | None:
    """Second step of sealing: hash the temporary file (``with_checksum``: :func:`file_checksum`,
    returned), fsync it and rename it to ``shard_path``. It only waits for the disk, so the runner
    does it in a background thread while the next jobs run. On an error the temporary file is
    removed and :class:`OutputError` raised."""
    tmp, shard_path = Path(tmp), Path(shard_path)
    try:
        digest = file_checksum(tmp) if with_checksum else None
        _publish(tmp, shard_path)
    except OSError as e:
        tmp.unlink(missing_ok=True)
        raise _os_error(e, shard_path) from None
    return digest


def seal_shard(parts: Iterable[str | Path], shard_path: str | Path, split: str | None,
               compression: Compression | None = None,
               with_checksum: bool = False) -> list[str] | tuple[list[str], str]:
    """Pack part files into one shard atomically (:func:`write_shard`, then :func:`publish_shard`);
    return the ids (and, with ``with_checksum``, the shard file's checksum as well)."""
    tmp, done = write_shard(parts, shard_path, split, compression)
    digest = publish_shard(tmp, shard_path, with_checksum)
    ids = [sid for sid, _ in done]
    return (ids, digest) if with_checksum else ids


def sequence_layout(group: h5py.Group) -> dict[str, tuple[str, int | None, int | None, tuple]]:
    """Where each record key of a sequence group is stored: ``key -> (dataset path, first column,
    end column, trailing shape)``; columns are None for a key stored as a dataset of its own
    (every key in schema 1, ``t`` and ``*/flags`` in schema 2)."""
    parsed = _group_layout(group)
    if parsed is not None:
        return dict(parsed)
    out: dict = {}

    def level(g: h5py.Group, prefix: str) -> None:
        for name, obj in g.items():
            if isinstance(obj, h5py.Group):
                level(obj, f"{prefix}{name}/")
                continue
            cols = obj.attrs.get("columns") if name.startswith("_") else None
            if cols is None:
                out[prefix + name] = (prefix + name, None, None, obj.shape[1:])
            else:
                for k, c0, c1, shape in _parse_columns(cols if isinstance(cols, str) else cols.decode()):
                    out[prefix + k] = (prefix + name, c0, c1, shape)

    level(group, "")
    return out


def _group_layout(group: h5py.Group) -> dict | None:
    """The schema 3 ``layout`` attribute of a sequence group, parsed (cached by its text):
    ``{record key: (dataset path, c0, c1, trailing shape)}``; None for schema 1 and 2 groups."""
    text = group.attrs.get(LAYOUT_NAME)
    if text is None:
        return None
    return _parse_layout(text if isinstance(text, str) else text.decode())


@functools.lru_cache(maxsize=256)
def _parse_layout(text: str) -> dict:
    out = {}
    for path, entry in json.loads(text).items():
        if "columns" in entry:
            prefix = path.rpartition("/")[0]
            for k, c0, c1, shape, _unit in entry["columns"]:
                out[f"{prefix}/{k}" if prefix else k] = (path, int(c0), int(c1), tuple(shape))
        else:
            out[path] = (path, None, None, tuple(entry["shape"]))
    return out


@functools.lru_cache(maxsize=256)
def _parse_columns(text: str) -> tuple:
    return tuple((k, int(c0), int(c1), tuple(shape)) for k, c0, c1, shape, _unit in json.loads(text))


def _level_blocks(level: h5py.Group, prefix: str) -> dict:
    """Record keys held by the column blocks of one group level: ``key -> (block path, c0, c1,
    trailing shape)`` (empty for schema 1 groups)."""
    out = {}
    for name in (BLOCK_PLAIN, BLOCK_COMPRESSED):
        if name in level:
            cols = level[name].attrs.get("columns")
            if cols is not None:
                for k, c0, c1, shape in _parse_columns(cols if isinstance(cols, str) else cols.decode()):
                    out[prefix + k] = (prefix + name, c0, c1, shape)
    return out


def _locate(group: h5py.Group, keys: list[str]) -> dict:
    """``sequence_layout`` restricted to ``keys``: looks only at the group levels they name."""
    parsed = _group_layout(group)
    if parsed is not None:
        return {k: parsed[k] for k in keys if k in parsed}
    out, levels = {}, {}
    for k in keys:
        lvl, _, name = k.rpartition("/")
        if lvl not in levels:
            lg = group[lvl] if lvl else group
            levels[lvl] = (lg, _level_blocks(lg, f"{lvl}/" if lvl else ""))
        lg, blocks = levels[lvl]
        if k in blocks:
            out[k] = blocks[k]
        elif name in lg and isinstance(lg[name], h5py.Dataset):
            out[k] = (k, None, None, lg[name].shape[1:])
    return out


def _derive(key: str, parts: Mapping[str, np.ndarray]) -> np.ndarray:
    from ..features import corrector_inputs

    v, name = key.rsplit("/", 1)
    if name == "inputs":
        return corrector_inputs(parts[f"{v}/R_err"], parts[f"{v}/acc_G"])
    raise KeyError(key)  # pragma: no cover - DERIVED_KEYS and _derive go together


def read_sequence(group: h5py.Group, keys: Iterable[str] | None = None,
                  frames: slice | None = None) -> dict[str, np.ndarray]:
    """Arrays of one sequence group (all record keys, or ``keys``; all frames, or the ``frames``
    slice), as C-contiguous numpy arrays; reads schema 1 (one dataset per key), 2 and 3 (column
    blocks) alike. Each block is read once, over the column span the keys need. Derived keys
    (``<variant>/inputs``, not stored from schema 3 on) are computed from the stored keys, so
    every schema gives the same record."""
    rows = slice(None) if frames is None else frames
    if keys is None:
        layout = sequence_layout(group)
        keys = list(layout) + [f"{v}/{d}" for v in variants_of(layout) for d in DERIVED_KEYS
                               if f"{v}/{d}" not in layout]
    else:
        keys = list(keys)
        try:
            layout = _locate(group, keys)
        except KeyError:  # a variant group that does not exist
            layout = {}
    derived = [k for k in keys if k not in layout and is_derived(k)]
    if derived:  # read what they are computed from, too
        sources = [f"{k.rsplit('/', 1)[0]}/{s}" for k in derived for s in DERIVED_KEYS[k.rsplit("/", 1)[1]]]
        try:
            layout.update(_locate(group, [s for s in sources if s not in layout]))
        except KeyError:
            pass
        missing = [s for s in sources if s not in layout]
        if missing:
            raise InputError(f"key {derived[0]!r} not in sequence {group.name} (needs {missing[0]!r})",
                             group.file.filename)
        wanted = keys
        keys = [k for k in keys if k not in derived] + [s for s in dict.fromkeys(sources) if s not in keys]
    for k in keys:
        if k not in layout:
            raise InputError(f"key {k!r} not in sequence {group.name}", group.file.filename)
    spans: dict[str, list[int]] = {}
    for k in keys:
        path, c0, c1, _ = layout[k]
        if c0 is not None:
            lo, hi = spans.get(path, (c0, c1))
            spans[path] = [min(lo, c0), max(hi, c1)]
    data = {}
    for path, (lo, hi) in spans.items():
        ds = group[path]
        whole = (lo, hi) == (0, ds.shape[1])
        data[path] = (lo, (ds[()] if frames is None else ds[rows]) if whole else ds[rows, lo:hi])
    out = {}
    for k in keys:
        path, c0, c1, shape = layout[k]
        if c0 is None:
            out[k] = group[path][()] if frames is None else group[path][rows]
        else:
            lo, block = data[path]
            out[k] = np.ascontiguousarray(block[:, c0 - lo:c1 - lo]).reshape(block.shape[0], *shape)
    if derived:
        for k in derived:
            out[k] = _derive(k, out)
        out = {k: out[k] for k in wanted}
    return out


def sequence_attrs(group: h5py.Group) -> dict:
    """Attributes of a sequence group: the JSON object of schemas 2 and 3, or schema 1's separate
    attributes (JSON-text values decoded). The ``layout`` attribute describes the datasets, not the
    sequence, and is left out."""
    out = {}
    for k, v in group.attrs.items():
        if k == LAYOUT_NAME:
            continue
        if isinstance(v, bytes):
            v = v.decode()
        if k == ATTRS_NAME and isinstance(v, str):
            out.update(json.loads(v))
            continue
        if isinstance(v, str) and v[:1] in "[{":
            try:
                v = json.loads(v)
            except ValueError:
                pass
        elif isinstance(v, np.generic):
            v = v.item()
        out[k] = v
    return out
