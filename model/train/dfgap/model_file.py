"""The DFGAP model file (docs/model-format.md): the one artefact that leaves training for a board.

The engine maps the file read-only and points its kernels straight into it, so the layout is
what the kernels want (every tensor 64-byte aligned, row-major, little endian, padded so a
vector load past a tensor's end stays inside the mapping) and everything that could make such a
pointer wrong is checked once, when the file is opened: after read_model returns, nothing in
the file is re-checked. This module is the reference for those checks; the C++ reader performs
the same ones, in the same order, with the same messages, so a damaged file is described the
same way on the desk and on the board.

Writing is deterministic (tensors sorted by name, JSON with sorted keys and no whitespace, zero
padding), so the same weights and config give the same bytes and two exports can be compared
with cmp. The writer validates what it built with the reader's own checks, so it cannot produce
a file the reader refuses.
"""

import hashlib
import json
import math
import mmap
import os
import struct
import tempfile
import zlib
from typing import Any, Dict, List, Mapping, NamedTuple, Optional, Tuple

import numpy as np

MAGIC = b"DFGAPMDL"
VERSION = 1
HEADER_SIZE = 64
ALIGNMENT = 64
MAX_DIMS = 8

# magic, version, header_size, flags, tensor_count, json_offset, json_size, data_offset,
# data_size, checksum (CRC-32 of bytes [64, file end)), header_checksum (CRC-32 of bytes [0, 60)).
_HEADER = struct.Struct("<8sIIIIQQQQII")
assert _HEADER.size == HEADER_SIZE

FLAG_SEG = 1 << 0
FLAG_POSE = 1 << 1
FLAG_QUANTIZED = 1 << 2
_KNOWN_FLAGS = FLAG_SEG | FLAG_POSE | FLAG_QUANTIZED

STAGES = ("seg", "pose")
_STAGE_FLAGS = {"seg": FLAG_SEG, "pose": FLAG_POSE}

# dtype code -> (numpy dtype, element size in bytes)
DTYPES = {
    "f32": (np.dtype("<f4"), 4),
    "f16": (np.dtype("<f2"), 2),
    "i8": (np.dtype("i1"), 1),
    "u8": (np.dtype("u1"), 1),
    "i32": (np.dtype("<i4"), 4),
}
_DTYPE_FOR_NUMPY = {("f", 4): "f32", ("f", 2): "f16", ("i", 1): "i8", ("u", 1): "u8", ("i", 4): "i32"}
# Zero points must be representable in the quantized type itself.
QUANT_RANGES = {"i8": (-128, 127), "u8": (0, 255), "i32": (-2 ** 31, 2 ** 31 - 1)}

_TOP_KEYS = {"config", "meta", "tensors"}
_ENTRY_KEYS = {"name", "dtype", "shape", "offset", "size"}
_QUANT_KEYS = {"axis", "scale", "zero_point"}


class ModelFileError(ValueError):
    """A model file (or the input to write one) is malformed; str() is '<path>: <problem>'."""

    def __init__(self, path: str, problem: str):
        super().__init__(f"{path}: {problem}")
        self.path = path
        self.problem = problem


class Header(NamedTuple):
    magic: bytes
    version: int
    header_size: int
    flags: int
    tensor_count: int
    json_offset: int
    json_size: int
    data_offset: int
    data_size: int
    checksum: int
    header_checksum: int


class Quant(NamedTuple):
    scale: np.ndarray  # float32, one per channel of `axis` (or one for axis -1)
    zero_point: np.ndarray  # int32, same length
    axis: int  # -1: per tensor


class TensorEntry(NamedTuple):
    name: str
    dtype: str
    shape: Tuple[int, ...]
    offset: int  # from the start of the data section
    size: int  # bytes
    quant: Optional[Quant]


def _align(n: int) -> int:
    return (n + ALIGNMENT - 1) // ALIGNMENT * ALIGNMENT


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _json_kind(v: Any) -> str:
    if isinstance(v, bool):
        return "a boolean"
    if v is None:
        return "null"
    return {list: "an array", str: "a string", int: "a number", float: "a number", dict: "an object"}[type(v)]


def _reject_duplicate_keys(pairs):
    out = {}
    for k, v in pairs:
        if k in out:
            raise ValueError(f"key '{k}' appears twice in one object")
        out[k] = v
    return out


def _reject_constant(name):
    raise ValueError(f"'{name}' is not JSON")


def _finite_float(text):
    # json.loads reads 1e400 as inf; the format has no infinities (the C++ reader's words).
    v = float(text)
    if not math.isfinite(v):
        raise ValueError(f"number overflow parsing '{text}'")
    return v


# ---------------------------------------------------------------------------------------------
# Checks shared by the reader and the writer


def _check_meta(path: str, meta: Any) -> List[str]:
    if not isinstance(meta, dict):
        raise ModelFileError(path, "meta is not an object")
    for key in ("name", "producer", "producer_version"):
        if key not in meta:
            raise ModelFileError(path, f"meta.{key} is missing")
        if not isinstance(meta[key], str) or not meta[key]:
            raise ModelFileError(path, f"meta.{key} must be a non-empty string")
    stages = meta.get("stages")
    if stages is None:
        raise ModelFileError(path, "meta.stages is missing")
    if not isinstance(stages, list) or not stages:
        raise ModelFileError(path, "meta.stages must be a non-empty list")
    for s in stages:
        if s not in STAGES:
            raise ModelFileError(path, f"meta.stages: unknown stage {json.dumps(s)} (known: seg pose)")
    if len(set(stages)) != len(stages) or list(stages) != [s for s in STAGES if s in stages]:
        raise ModelFileError(path, f"meta.stages must list each stage once, in the order seg, pose "
                                   f"(it is {json.dumps(stages)})")
    return list(stages)


def _check_scale(path: str, where: str, i: int, s: Any) -> None:
    try:
        with np.errstate(over="ignore"):
            ok = _is_number(s) and math.isfinite(np.float32(s)) and np.float32(s) > 0
    except OverflowError:  # an integer beyond any float
        ok = False
    if not ok:
        raise ModelFileError(path, f"{where}.scale[{i}] is {s if _is_number(s) else json.dumps(s)}; scales must "
                                   f"be finite float32 values > 0")


def _missing_or_unknown(path: str, where: str, obj: Dict, required: set, optional: set = frozenset()) -> None:
    missing = sorted(required - set(obj))
    if missing:
        raise ModelFileError(path, f"{where}: '{missing[0]}' is missing")
    unknown = sorted(set(obj) - required - optional)
    if unknown:
        raise ModelFileError(path, f"{where}: unknown field '{unknown[0]}'")


def _check_quant(path: str, name: str, dtype: str, shape: Tuple[int, ...], q: Any) -> Quant:
    where = f"tensor '{name}': quant"
    if not isinstance(q, dict):
        raise ModelFileError(path, f"{where} is not an object")
    _missing_or_unknown(path, where, q, _QUANT_KEYS)
    if dtype not in QUANT_RANGES:
        raise ModelFileError(path, f"{where}: a {dtype} tensor cannot be quantized (only i8 u8 i32)")
    axis = q["axis"]
    if not _is_int(axis) or not -1 <= axis < len(shape):
        raise ModelFileError(path, f"{where}.axis is {json.dumps(axis)}; it must be -1 (per tensor) "
                                   f"or a dimension 0..{len(shape) - 1} of shape {list(shape)}")
    n = 1 if axis == -1 else shape[axis]
    what = "per-tensor quantization has 1 value" if axis == -1 else f"axis {axis} has {n} channels"
    scale, zp = q["scale"], q["zero_point"]
    for key, values in (("scale", scale), ("zero_point", zp)):
        if not isinstance(values, list):
            raise ModelFileError(path, f"{where}.{key} is not a list")
        if len(values) != n:
            raise ModelFileError(path, f"{where}.{key} has {len(values)} values, but {what}")
    for i, s in enumerate(scale):
        _check_scale(path, where, i, s)
    lo, hi = QUANT_RANGES[dtype]
    for i, z in enumerate(zp):
        if not _is_int(z) or not lo <= z <= hi:
            raise ModelFileError(path, f"{where}.zero_point[{i}] is {json.dumps(z)}; {dtype} zero points "
                                       f"must be integers in [{lo}, {hi}]")
    scale_arr = np.array(scale, dtype=np.float32)
    zp_arr = np.array(zp, dtype=np.int32)
    scale_arr.flags.writeable = False
    zp_arr.flags.writeable = False
    return Quant(scale_arr, zp_arr, axis)


def _check_document(path: str, doc: Any, header: Header) -> Tuple[List[TensorEntry], List[str]]:
    """Every check of the JSON section, in the documented order; returns the tensor table."""
    if not isinstance(doc, dict):
        raise ModelFileError(path, f"the JSON section is not an object (it is {_json_kind(doc)})")
    _missing_or_unknown(path, "the JSON section", doc, _TOP_KEYS)
    stages = _check_meta(path, doc["meta"])
    config = doc["config"]
    if not isinstance(config, dict):
        raise ModelFileError(path, "config is not an object")
    for s in stages:
        if not isinstance(config.get(s), dict):
            raise ModelFileError(path, f"config.{s} is missing or not an object, but stage {s} is present")
    want_flags = sum(_STAGE_FLAGS[s] for s in stages)
    if header.flags & (FLAG_SEG | FLAG_POSE) != want_flags:
        raise ModelFileError(path, f"header flags 0x{header.flags:x} disagree with meta.stages "
                                   f"{json.dumps(stages)}")

    table = doc["tensors"]
    if not isinstance(table, list):
        raise ModelFileError(path, "tensors is not a list")
    if len(table) != header.tensor_count:
        raise ModelFileError(path, f"the header counts {header.tensor_count} tensors, the table lists "
                                   f"{len(table)}")
    entries: List[TensorEntry] = []
    previous: Optional[bytes] = None
    for i, e in enumerate(table):
        if not isinstance(e, dict):
            raise ModelFileError(path, f"tensors[{i}] is not an object")
        name = e.get("name")
        if not isinstance(name, str) or not name:
            raise ModelFileError(path, f"tensors[{i}].name must be a non-empty string")
        where = f"tensor '{name}'"
        _missing_or_unknown(path, where, e, _ENTRY_KEYS, {"quant"})
        stage, dot, rest = name.partition(".")
        if stage not in stages or not dot or not rest:
            raise ModelFileError(path, f"{where}: the name must start with a present stage "
                                       f"({', '.join(s + '.' for s in stages)}) followed by a state_dict name")
        key_bytes = name.encode("utf-8")
        if previous is not None and key_bytes <= previous:
            raise ModelFileError(path, f"{where}: " + ("the name repeats" if key_bytes == previous else
                                 "the table is not sorted by name (byte order)"))
        previous = key_bytes
        dtype = e["dtype"]
        if not isinstance(dtype, str) or dtype not in DTYPES:  # (a list is unhashable)
            raise ModelFileError(path, f"{where}: unknown dtype {json.dumps(dtype)} (known: {' '.join(DTYPES)})")
        shape = e["shape"]
        if not isinstance(shape, list) or not all(_is_int(d) and d >= 0 for d in shape):
            raise ModelFileError(path, f"{where}: shape {json.dumps(shape)} is not a list of integers >= 0")
        if len(shape) > MAX_DIMS:
            raise ModelFileError(path, f"{where}: shape has {len(shape)} dimensions (at most {MAX_DIMS})")
        offset, size = e["offset"], e["size"]
        if not _is_int(offset) or offset < 0:
            raise ModelFileError(path, f"{where}: offset {json.dumps(offset)} is not an integer >= 0")
        if not _is_int(size) or size < 0:
            raise ModelFileError(path, f"{where}: size {json.dumps(size)} is not an integer >= 0")
        need = DTYPES[dtype][1]
        for d in shape:
            need *= d
        if size != need:
            raise ModelFileError(path, f"{where}: size is {size} bytes, but shape {shape} of {dtype} needs {need}")
        if offset % ALIGNMENT:
            raise ModelFileError(path, f"{where}: offset {offset} is not a multiple of {ALIGNMENT}")
        if offset + size > header.data_size:
            raise ModelFileError(path, f"{where}: bytes [{offset}, {offset + size}) lie outside the data "
                                       f"section ({header.data_size} bytes)")
        quant = _check_quant(path, name, dtype, tuple(shape), e["quant"]) if "quant" in e else None
        entries.append(TensorEntry(name, dtype, tuple(shape), offset, size, quant))

    present = {e.name.split(".", 1)[0] for e in entries}
    for s in stages:
        if s not in present:
            raise ModelFileError(path, f"stage {s} is listed in meta.stages but has no tensors")
    by_offset = sorted((e for e in entries if e.size), key=lambda e: e.offset)
    for a, b in zip(by_offset, by_offset[1:]):
        if b.offset < a.offset + a.size:
            raise ModelFileError(path, f"tensors '{a.name}' [{a.offset}, {a.offset + a.size}) and "
                                       f"'{b.name}' [{b.offset}, {b.offset + b.size}) overlap")
    quantized = any(e.quant is not None for e in entries)
    if bool(header.flags & FLAG_QUANTIZED) != quantized:
        raise ModelFileError(path, f"header flag 'quantized' is {'set' if header.flags & FLAG_QUANTIZED else 'clear'}"
                                   f", but {'some' if quantized else 'no'} tensor has quantization parameters")
    return entries, stages


def _check_header(path: str, buf, file_size: int) -> Header:
    if file_size < HEADER_SIZE:
        raise ModelFileError(path, f"truncated: {file_size} bytes, shorter than the {HEADER_SIZE}-byte header")
    h = Header(*_HEADER.unpack_from(buf, 0))
    if h.magic != MAGIC:
        raise ModelFileError(path, f"not a DFGAP model file (magic {h.magic.hex()}, expected {MAGIC.hex()} "
                                   f"'{MAGIC.decode('ascii')}')")
    if h.version != VERSION:
        raise ModelFileError(path, f"unsupported format version {h.version} (this reader reads version {VERSION})")
    if h.header_size != HEADER_SIZE:
        raise ModelFileError(path, f"header size is {h.header_size}, version {VERSION} has {HEADER_SIZE}")
    got = zlib.crc32(buf[:HEADER_SIZE - 4])
    if got != h.header_checksum:
        raise ModelFileError(path, f"header checksum mismatch (stored 0x{h.header_checksum:08x}, computed "
                                   f"0x{got:08x}): the header is damaged")
    if h.flags & ~_KNOWN_FLAGS:
        raise ModelFileError(path, f"unknown header flags 0x{h.flags & ~_KNOWN_FLAGS:x}")
    if h.json_offset != HEADER_SIZE:
        raise ModelFileError(path, f"the JSON section starts at {h.json_offset}, not right after the header "
                                   f"({HEADER_SIZE})")
    if h.json_size == 0:
        raise ModelFileError(path, "the JSON section is empty")
    if h.data_offset != _align(h.json_offset + h.json_size):
        raise ModelFileError(path, f"the data section starts at {h.data_offset}, expected {_align(h.json_offset + h.json_size)}"
                                   f" (the JSON section's end rounded up to {ALIGNMENT})")
    if h.data_size % ALIGNMENT:
        raise ModelFileError(path, f"the data section's size {h.data_size} is not a multiple of {ALIGNMENT}")
    expected = h.data_offset + h.data_size
    if file_size < expected:
        raise ModelFileError(path, f"truncated: the header gives {expected} bytes, the file has {file_size}")
    if file_size > expected:
        raise ModelFileError(path, f"{file_size - expected} unexpected bytes after the data section "
                                   f"(the header gives {expected} bytes, the file has {file_size})")
    return h


# ---------------------------------------------------------------------------------------------
# Reading


class ModelFile:
    """An opened model file. .tensors are read-only numpy views into one read-only mapping of
    the file, in table (name) order; .quant maps the quantized tensors' names to Quant."""

    def __init__(self, path: str, header: Header, config: Dict, meta: Dict, entries: List[TensorEntry],
                 tensors: Dict[str, np.ndarray], mapping: Optional[mmap.mmap]):
        self.path = path
        self.header = header
        self.config = config
        self.meta = meta
        self.entries = entries
        self.tensors = tensors
        self.quant = {e.name: e.quant for e in entries if e.quant is not None}
        self._mapping = mapping

    @property
    def stages(self) -> List[str]:
        return list(self.meta["stages"])

    @property
    def file_size(self) -> int:
        return self.header.data_offset + self.header.data_size

    def close(self) -> None:
        """Drops this object's views and unmaps the file, unless views handed out are still
        alive (then the mapping goes when the last of them does)."""
        self.tensors = {}
        if self._mapping is not None:
            try:
                self._mapping.close()
            except BufferError:
                pass
            self._mapping = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def file_sha256(path: str) -> str:
    """Hex SHA-256 of a file, read in 1 MiB blocks: how model files and checkpoints are named in
    the metadata of what is made from them."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def read_model(path: str) -> ModelFile:
    """Opens and fully validates a model file; raises ModelFileError naming the first problem."""
    path = os.fspath(path)
    try:
        with open(path, "rb") as f:
            file_size = os.fstat(f.fileno()).st_size
            if file_size < HEADER_SIZE:
                _check_header(path, f.read(), file_size)  # raises "truncated"
            mapping = mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ)
    except OSError as e:
        raise ModelFileError(path, f"cannot read: {e.strerror or e}") from e
    try:
        return _parse(path, mapping, file_size)
    except BaseException:
        try:
            mapping.close()
        except BufferError:
            pass
        raise


def _parse(path: str, mapping: mmap.mmap, file_size: int) -> ModelFile:
    view = memoryview(mapping)
    try:
        h = _check_header(path, view, file_size)
        got = zlib.crc32(view[HEADER_SIZE:])
        if got != h.checksum:
            raise ModelFileError(path, f"checksum mismatch (stored 0x{h.checksum:08x}, computed 0x{got:08x}): "
                                       f"the file is damaged")
        raw = bytes(view[h.json_offset:h.json_offset + h.json_size])
    finally:
        view.release()
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ModelFileError(path, f"the JSON section is not UTF-8 (byte {e.start})") from e
    try:
        doc = json.loads(text, object_pairs_hook=_reject_duplicate_keys, parse_constant=_reject_constant,
                         parse_float=_finite_float)
    except ValueError as e:
        raise ModelFileError(path, f"the JSON section is not valid JSON: {e}") from e
    entries, _ = _check_document(path, doc, h)
    tensors: Dict[str, np.ndarray] = {}
    for e in entries:
        dt = DTYPES[e.dtype][0]
        if e.size == 0:
            a = np.empty(e.shape, dtype=dt)
            a.flags.writeable = False
        else:
            count = e.size // dt.itemsize
            a = np.frombuffer(mapping, dtype=dt, count=count, offset=h.data_offset + e.offset).reshape(e.shape)
        tensors[e.name] = a
    return ModelFile(path, h, doc["config"], doc["meta"], entries, tensors, mapping)


# ---------------------------------------------------------------------------------------------
# Writing


def _as_array(path: str, name: str, value: Any) -> Tuple[str, np.ndarray]:
    try:
        import torch
        if isinstance(value, torch.Tensor):
            if value.dtype == torch.bfloat16:
                raise ModelFileError(path, f"tensor '{name}': dtype bfloat16 cannot be stored "
                                           f"(the format holds {' '.join(DTYPES)}; convert first)")
            value = value.detach().cpu().contiguous().numpy()
    except ImportError:
        pass
    if not isinstance(value, (np.ndarray, np.generic)):
        raise ModelFileError(path, f"tensor '{name}': a {type(value).__name__}, not a numpy array or torch tensor")
    arr = np.asarray(value)
    code = _DTYPE_FOR_NUMPY.get((arr.dtype.kind, arr.dtype.itemsize))
    if code is None:
        raise ModelFileError(path, f"tensor '{name}': dtype {arr.dtype} cannot be stored "
                                   f"(the format holds {' '.join(DTYPES)}; convert first)")
    # (np.ascontiguousarray would turn a 0-d array into shape [1].)
    return code, np.array(arr, dtype=DTYPES[code][0], order="C", copy=False)


def _quant_json(path: str, name: str, q: Any) -> Dict[str, Any]:
    try:
        scale, zero_point, axis = q
    except (TypeError, ValueError):
        raise ModelFileError(path, f"tensor '{name}': quant must be (scale, zero_point, axis)") from None
    if isinstance(axis, np.integer):
        axis = int(axis)
    scale = np.asarray(scale.detach().cpu().numpy() if hasattr(scale, "detach") else scale).reshape(-1)
    zero_point = np.asarray(zero_point.detach().cpu().numpy() if hasattr(zero_point, "detach") else zero_point)
    zero_point = zero_point.reshape(-1)
    if scale.dtype.kind not in "fiu":
        raise ModelFileError(path, f"tensor '{name}': quant scale must be numbers")
    if zero_point.size and zero_point.dtype.kind not in "iu":
        raise ModelFileError(path, f"tensor '{name}': quant zero_point must be integers (it is {zero_point.dtype})")
    with np.errstate(over="ignore"):
        scale32 = scale.astype(np.float32)
    for i, s in enumerate(scale32):  # before JSON, which cannot hold an infinity
        _check_scale(path, f"tensor '{name}': quant", i, float(s))
    # float(float32) is exact, and its repr parses back to the same double, so a reader that
    # parses a double and converts to float gets the scale bit for bit.
    return {"axis": axis, "scale": [float(s) for s in scale32], "zero_point": [int(z) for z in zero_point]}


def write_model(path: str, tensors: Mapping[str, Any], config: Dict[str, Any], meta: Dict[str, Any],
                quant: Optional[Mapping[str, Tuple[Any, Any, int]]] = None) -> None:
    """Writes tensors (name -> numpy array or torch tensor of f32 f16 i8 u8 i32), the config and
    meta (name, producer, producer_version, stages, anything else JSON) to path, atomically.
    quant maps a tensor name to (scale, zero_point, axis), axis -1 for per-tensor."""
    path = os.fspath(path)
    quant = dict(quant or {})
    for name in quant:
        if name not in tensors:
            raise ModelFileError(path, f"quant given for '{name}', which is not among the tensors")
    arrays = []
    for name in sorted(tensors, key=lambda n: n.encode("utf-8") if isinstance(n, str) else b""):
        if not isinstance(name, str):
            raise ModelFileError(path, f"tensor name {name!r} is not a string")
        code, arr = _as_array(path, name, tensors[name])
        arrays.append((name, code, arr))

    table = []
    offset = 0
    for name, code, arr in arrays:
        entry: Dict[str, Any] = {"name": name, "dtype": code, "shape": list(arr.shape), "offset": offset,
                                 "size": arr.nbytes}
        if name in quant:
            entry["quant"] = _quant_json(path, name, quant[name])
        table.append(entry)
        offset = _align(offset + arr.nbytes)
    data_size = offset
    doc = {"config": config, "meta": meta, "tensors": table}
    try:
        text = json.dumps(doc, sort_keys=True, separators=(",", ":"), ensure_ascii=False, allow_nan=False)
    except (TypeError, ValueError) as e:
        raise ModelFileError(path, f"config or meta cannot be written as JSON: {e}") from e
    json_bytes = text.encode("utf-8")
    data_offset = _align(HEADER_SIZE + len(json_bytes))

    stages = meta.get("stages") if isinstance(meta, dict) else None
    flags = sum(_STAGE_FLAGS.get(s, 0) for s in stages) if isinstance(stages, list) and \
        all(isinstance(s, str) for s in stages) and len(set(stages)) == len(stages) else 0
    if any("quant" in e for e in table):
        flags |= FLAG_QUANTIZED
    provisional = Header(MAGIC, VERSION, HEADER_SIZE, flags, len(table), HEADER_SIZE, len(json_bytes),
                         data_offset, data_size, 0, 0)
    # The writer's input is checked by the reader's rules (on the document as it will be read
    # back: JSON turns tuples into lists and so on).
    _check_document(path, json.loads(text), provisional)

    directory = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(dir=directory, prefix="." + os.path.basename(path) + ".", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(b"\0" * HEADER_SIZE)
            crc = 0
            pad = b"\0" * (data_offset - HEADER_SIZE - len(json_bytes))
            for chunk in (json_bytes, pad):
                f.write(chunk)
                crc = zlib.crc32(chunk, crc)
            at = 0
            for (name, code, arr), entry in zip(arrays, table):
                gap = b"\0" * (entry["offset"] - at)
                body = memoryview(arr.reshape(-1).view(np.uint8)) if arr.size else b""
                for chunk in (gap, body):
                    f.write(chunk)
                    crc = zlib.crc32(chunk, crc)
                at = entry["offset"] + entry["size"]
            tail = b"\0" * (data_size - at)
            f.write(tail)
            crc = zlib.crc32(tail, crc)
            head = _HEADER.pack(*provisional._replace(checksum=crc))[:HEADER_SIZE - 4]
            f.seek(0)
            f.write(head + struct.pack("<I", zlib.crc32(head)))
            f.flush()
            os.fsync(f.fileno())
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    try:
        dfd = os.open(directory, os.O_RDONLY)
        try:
            os.fsync(dfd)
        finally:
            os.close(dfd)
    except OSError:
        pass
