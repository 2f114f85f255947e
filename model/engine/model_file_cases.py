"""Damaged and valid model files, one per check of docs/model-format.md's Validation section,
made from a valid file written by the real writer (model/train/dfgap/model_file.py), each with
the Python reader's verdict. model_file_test.cc runs this, opens every file with the C++ reader
and compares: so the two readers are shown to refuse the same files with the same words.

Usage: /usr/bin/python3 model_file_cases.py DIR (or --table FILE: the reader's tensor table). Writes DIR/<case>.dfgm and DIR/cases.tsv with
one line per case: name, check number (0: a valid file), how to compare (exact; prefix: the
JSON parser's own words differ after the shared prefix; engine: the C++ reader refuses a file
the format allows, for a limit of the engine's, with the message in the last column), and the
Python reader's message after "<path>: " (or "ok <tensor count>").
"""
import json
import os
import struct
import sys
import zlib

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "train"))
from dfgap.model_file import ModelFileError, read_model, write_model  # noqa: E402

HEADER = struct.Struct("<8sIIIIQQQQII")
FIELDS = ("magic", "version", "header_size", "flags", "tensor_count", "json_offset", "json_size", "data_offset",
          "data_size", "checksum", "header_checksum")


def align(n):
    return (n + 63) // 64 * 64


def base_file(path):
    rng = np.random.default_rng(7)
    write_model(path,
                {"seg.conv.weight": rng.integers(-128, 128, (3, 2, 1, 1)).astype(np.int8),
                 "seg.conv.bias": np.array([5, -7, 9], np.int32),
                 "seg.norm.weight": np.ones(3, np.float32),
                 "pose.head.weight": rng.standard_normal((2, 3)).astype(np.float16)},
                {"seg": {"image_size": 8}, "pose": {"crop_size": 14}},
                {"name": "cases", "producer": "model_file_cases", "producer_version": "1", "stages": ["seg", "pose"]},
                quant={"seg.conv.weight": ([0.5, 0.25, 0.125], [0, 0, 0], 0), "seg.conv.bias": ([0.01], [0], -1)})
    with open(path, "rb") as f:
        return f.read()


class Parts:
    """A file taken apart: header fields, JSON text, data section."""

    def __init__(self, raw):
        self.h = dict(zip(FIELDS, HEADER.unpack_from(raw, 0)))
        self.json = raw[64:64 + self.h["json_size"]]
        self.data = raw[self.h["data_offset"]:]
        self.doc = json.loads(self.json)

    def build(self, json_bytes=None, doc=None, fix_sizes=True, fix_crc=True, fix_header_crc=True, **fields):
        if doc is not None:
            json_bytes = json.dumps(doc, sort_keys=False, separators=(",", ":"), ensure_ascii=False).encode()
        if json_bytes is None:
            json_bytes = self.json
        h = dict(self.h)
        if fix_sizes:
            h["json_size"] = len(json_bytes)
            h["data_offset"] = align(64 + len(json_bytes))
        h.update(fields)
        pad = max(0, align(64 + len(json_bytes)) - 64 - len(json_bytes))
        body = json_bytes + b"\0" * pad + self.data
        if fix_crc:
            h["checksum"] = zlib.crc32(body)
        head = HEADER.pack(*(h[k] for k in FIELDS))
        if fix_header_crc:
            head = head[:60] + struct.pack("<I", zlib.crc32(head[:60]))
        return head + body


def doc_with(parts, edit):
    doc = json.loads(parts.json)
    edit(doc)
    return parts.build(doc=doc)


def entry(doc, name):
    return next(e for e in doc["tensors"] if e["name"] == name)


def sete_in(name, key, value):
    return lambda d: entry(d, name).__setitem__(key, value)


def cases(raw):
    p = Parts(raw)
    t = lambda doc: doc["tensors"]  # noqa: E731
    q = lambda doc: entry(doc, "seg.conv.weight")["quant"]  # noqa: E731
    bias_q = lambda doc: entry(doc, "seg.conv.bias")["quant"]  # noqa: E731

    def setq(key, value, get=q):
        return lambda d: get(d).__setitem__(key, value)

    def sete(name, key, value):
        return lambda d: entry(d, name).__setitem__(key, value)

    def text(old, new):
        return p.build(json_bytes=p.json.replace(old, new, 1))

    def flipped(at):
        b = bytearray(raw)
        b[at] ^= 0x01
        return bytes(b)

    yield "valid", 0, raw
    yield "empty_file", 1, b""
    yield "truncated_header", 1, raw[:63]
    yield "bad_magic", 2, b"DFGAPMDX" + raw[8:]
    yield "version_2", 3, p.build(version=2)
    yield "header_size_65", 4, p.build(header_size=65)
    yield "header_damaged", 5, flipped(20)
    yield "unknown_flags", 6, p.build(flags=p.h["flags"] | 0x30)
    yield "json_offset_128", 7, p.build(json_offset=128)
    yield "json_empty", 8, p.build(json_size=0, fix_sizes=False)
    yield "data_offset_wrong", 9, p.build(data_offset=p.h["data_offset"] + 64, fix_sizes=False)
    yield "json_size_huge", 9, p.build(json_size=2 ** 64 - 1, fix_sizes=False)
    yield "data_size_odd", 10, p.build(data_size=p.h["data_size"] + 1)
    yield "truncated_data", 11, raw[:-64]
    yield "data_size_huge", 11, p.build(data_size=2 ** 64 - 64)
    yield "trailing_bytes", 12, raw + b"\0" * 3
    yield "data_damaged", 13, flipped(len(raw) - 1)
    yield "json_damaged", 13, flipped(70)
    yield "utf8_invalid_byte", 14, text(b'"cases"', b'"ca\xffes"')
    yield "utf8_overlong", 14, text(b'"cases"', b'"ca\xc0\xafs"')
    yield "utf8_surrogate", 14, text(b'"cases"', b'"ca\xed\xa0\x80s"')
    yield "utf8_cut_sequence", 14, text(b'"cases"', b'"ca\xe2\x82s"')
    yield "utf8_beyond_unicode", 14, text(b'"cases"', b'"ca\xf4\x90\x80\x80s"')
    yield "json_syntax", 15, text(b'"meta":', b'"meta"')
    yield "json_trailing_garbage", 15, p.build(json_bytes=p.json + b"x")
    yield "json_duplicate_key", 15, text(b'{"config":', b'{"config":{},"config":')
    yield "json_duplicate_inner_key", 15, text(b'"image_size":8', b'"image_size":8,"image_size":9')
    yield "json_nan", 15, text(b'"image_size":8', b'"image_size":NaN')
    yield "json_infinity", 15, text(b'"image_size":8', b'"image_size":Infinity')
    yield "json_minus_infinity", 15, text(b'"image_size":8', b'"image_size":-Infinity')
    yield "json_overflowing_float", 15, text(b'"image_size":8', b'"image_size":1e400')
    yield "json_bom", 15, p.build(json_bytes=b"\xef\xbb\xbf" + p.json)
    yield "doc_array", 16, p.build(json_bytes=b"[1,2]")
    yield "doc_string", 16, p.build(json_bytes=b'"model"')
    yield "doc_number", 16, p.build(json_bytes=b"12.5")
    yield "doc_boolean", 16, p.build(json_bytes=b"true")
    yield "doc_null", 16, p.build(json_bytes=b"null")
    yield "doc_missing_meta", 17, doc_with(p, lambda d: d.pop("meta"))
    yield "doc_unknown_field", 17, doc_with(p, lambda d: d.update(zeta=1, extra=2))
    yield "meta_not_object", 18, doc_with(p, lambda d: d.__setitem__("meta", [1]))
    yield "meta_name_missing", 18, doc_with(p, lambda d: d["meta"].pop("name"))
    yield "meta_producer_empty", 18, doc_with(p, lambda d: d["meta"].__setitem__("producer", ""))
    yield "meta_version_number", 18, doc_with(p, lambda d: d["meta"].__setitem__("producer_version", 1))
    yield "stages_missing", 19, doc_with(p, lambda d: d["meta"].pop("stages"))
    yield "stages_null", 19, doc_with(p, lambda d: d["meta"].__setitem__("stages", None))
    yield "stages_empty", 19, doc_with(p, lambda d: d["meta"].__setitem__("stages", []))
    yield "stages_string", 19, doc_with(p, lambda d: d["meta"].__setitem__("stages", "seg"))
    yield "stages_unknown", 19, doc_with(p, lambda d: d["meta"].__setitem__("stages", ["seg", "dépth"]))
    yield "stages_unknown_object", 19, doc_with(p, lambda d: d["meta"].__setitem__("stages", [{"b": 1, "a": [2.5]}]))
    yield "stages_order", 19, doc_with(p, lambda d: d["meta"].__setitem__("stages", ["pose", "seg"]))
    yield "stages_repeat", 19, doc_with(p, lambda d: d["meta"].__setitem__("stages", ["seg", "seg"]))
    yield "config_list", 20, doc_with(p, lambda d: d.__setitem__("config", []))
    yield "config_stage_missing", 20, doc_with(p, lambda d: d["config"].pop("seg"))
    yield "config_stage_number", 20, doc_with(p, lambda d: d["config"].__setitem__("pose", 3))
    yield "flags_disagree", 21, p.build(flags=p.h["flags"] & ~2)
    yield "tensors_not_list", 22, doc_with(p, lambda d: d.__setitem__("tensors", {}))
    yield "tensors_count", 22, p.build(tensor_count=5)
    yield "entry_not_object", 23, doc_with(p, lambda d: t(d).__setitem__(0, "x"))
    yield "entry_name_missing", 23, doc_with(p, lambda d: t(d)[1].pop("name"))
    yield "entry_name_empty", 23, doc_with(p, sete("seg.conv.bias", "name", ""))
    yield "entry_dtype_missing", 24, doc_with(p, lambda d: entry(d, "seg.conv.bias").pop("dtype"))
    yield "entry_unknown_field", 24, doc_with(p, sete("seg.conv.bias", "strides", [1]))
    yield "name_unknown_stage", 25, doc_with(p, sete("pose.head.weight", "name", "depth.x"))
    yield "name_no_dot", 25, doc_with(p, sete("pose.head.weight", "name", "pose"))
    yield "name_nothing_after_dot", 25, doc_with(p, sete("pose.head.weight", "name", "pose."))
    yield "name_repeats", 26, doc_with(p, sete("seg.conv.bias", "name", "pose.head.weight"))
    yield "name_unsorted", 26, doc_with(p, sete("seg.conv.bias", "name", "seg.zz"))
    yield "dtype_unknown", 27, doc_with(p, sete("seg.norm.weight", "dtype", "f64"))
    yield "dtype_list", 27, doc_with(p, sete("seg.norm.weight", "dtype", ["f32"]))
    yield "shape_negative", 28, doc_with(p, sete("seg.norm.weight", "shape", [3, -1]))
    yield "shape_float", 28, doc_with(p, sete("seg.norm.weight", "shape", [3.0]))
    yield "shape_string", 28, doc_with(p, sete("seg.norm.weight", "shape", "3"))
    yield "shape_boolean", 28, doc_with(p, sete("seg.norm.weight", "shape", [True]))
    yield "shape_nine_dims", 28, doc_with(p, sete("seg.norm.weight", "shape", [3] + [1] * 8))
    yield "offset_negative", 29, doc_with(p, sete("seg.norm.weight", "offset", -64))
    yield "offset_float", 29, doc_with(p, sete("seg.norm.weight", "offset", 64.0))
    yield "size_string", 29, doc_with(p, sete("seg.norm.weight", "size", "12"))
    yield "size_mismatch", 30, doc_with(p, sete("seg.norm.weight", "size", 16))
    yield "size_huge_product", 30, doc_with(p, sete("seg.norm.weight", "shape", [2 ** 40, 2 ** 40, 2 ** 40]))
    yield "offset_misaligned", 31, doc_with(p, sete("seg.norm.weight", "offset", entry(p.doc, "seg.norm.weight")["offset"] + 32))
    yield "offset_outside", 32, doc_with(p, sete("seg.norm.weight", "offset", p.h["data_size"]))
    yield "offset_huge", 32, doc_with(p, sete("seg.norm.weight", "offset", 2 ** 64 - 64))
    yield "quant_not_object", 33, doc_with(p, sete("seg.conv.weight", "quant", [0.5]))
    yield "quant_axis_missing", 33, doc_with(p, lambda d: q(d).pop("axis"))
    yield "quant_unknown_field", 33, doc_with(p, setq("bits", 8))
    yield "quant_on_float", 34, doc_with(p, sete("seg.norm.weight", "quant", {"axis": -1, "scale": [1.0], "zero_point": [0]}))
    yield "quant_axis_beyond", 35, doc_with(p, setq("axis", 4))
    yield "quant_axis_minus_two", 35, doc_with(p, setq("axis", -2))
    yield "quant_axis_float", 35, doc_with(p, setq("axis", 0.0))
    yield "quant_axis_string", 35, doc_with(p, setq("axis", "0"))
    yield "quant_scale_not_list", 36, doc_with(p, setq("scale", 0.5))
    yield "quant_scale_count", 36, doc_with(p, setq("scale", [0.5, 0.25]))
    yield "quant_zero_point_count", 36, doc_with(p, setq("zero_point", [0, 0], get=bias_q))
    yield "quant_scale_zero", 37, doc_with(p, setq("scale", [0.5, 0, 0.125]))
    yield "quant_scale_negative", 37, doc_with(p, setq("scale", [0.5, 0.25, -1.5]))
    yield "quant_scale_float32_overflow", 37, doc_with(p, setq("scale", [1e39, 0.25, 0.125]))
    yield "quant_scale_float32_underflow", 37, doc_with(p, setq("scale", [1e-46, 0.25, 0.125]))
    yield "quant_scale_tiny_ok_then_string", 37, doc_with(p, setq("scale", [1e-45, "0.25", 0.125]))
    yield "quant_scale_boolean", 37, doc_with(p, setq("scale", [True], get=bias_q))
    yield "quant_scale_big_exponent", 37, doc_with(p, setq("scale", [0.5, 0.25, -1.25e-17]))
    yield "quant_zero_point_i8_range", 38, doc_with(p, setq("zero_point", [0, 128, 0]))
    yield "quant_zero_point_float", 38, doc_with(p, setq("zero_point", [0, 0, 1.5]))
    yield "quant_zero_point_i32_range", 38, doc_with(p, setq("zero_point", [2 ** 31], get=bias_q))
    def pose_tensor_to_seg(d):
        e = entry(d, "pose.head.weight")
        e["name"] = "seg.zz"
        t(d).remove(e)
        t(d).append(e)
    yield "stage_without_tensors", 39, doc_with(p, pose_tensor_to_seg)
    yield "tensors_overlap", 40, doc_with(p, sete("seg.norm.weight", "offset", entry(p.doc, "seg.conv.weight")["offset"]))
    yield "quant_flag_clear", 41, p.build(flags=p.h["flags"] & ~4)

    def no_quant(d):
        for e in t(d):
            e.pop("quant", None)
            if e["dtype"] in ("i8", "i32"):
                e["dtype"] = "u8" if e["dtype"] == "i8" else "f32"
    yield "quant_flag_set", 41, doc_with(p, no_quant)


def engine_cases(tmp):
    """Files the format allows and the engine refuses, with the C++ reader's message."""
    meta = {"name": "e", "producer": "model_file_cases", "producer_version": "1", "stages": ["seg"]}
    path = os.path.join(tmp, "engine.tmp")
    write_model(path, {"seg.empty": np.zeros((0, 4), np.float32)}, {"seg": {}}, meta)
    with open(path, "rb") as f:
        p = Parts(f.read())
    os.unlink(path)
    # numpy cannot make this array, but the format allows it: zero bytes, huge other dimensions.
    raw = doc_with(p, sete_in("seg.empty", "shape", [0, 2 ** 40, 2 ** 40]))
    yield ("engine_huge_empty_tensor", 0, raw,
           "tensor 'seg.empty': its shape has more than 2147483647 elements not counting zero dimensions, "
           "more than the engine takes")


PARSER_SPECIFIC = {"json_syntax", "json_trailing_garbage"}


def main(out):
    os.makedirs(out, exist_ok=True)
    raw = base_file(os.path.join(out, "base.tmp"))
    os.unlink(os.path.join(out, "base.tmp"))
    rows = []
    every = [(n, c, b, None) for n, c, b in cases(raw)] + list(engine_cases(out))
    for name, check, data, engine_message in every:
        path = os.path.join(out, name + ".dfgm")
        with open(path, "wb") as f:
            f.write(data)
        if engine_message is not None:  # (the Python reader's numpy cannot even make this one)
            rows.append((name, str(check), "engine", engine_message))
            continue
        try:
            m = read_model(path)
            verdict = f"ok {len(m.entries)}"
            m.close()
        except ModelFileError as e:
            verdict = e.problem
        if (check == 0) != verdict.startswith("ok "):
            raise SystemExit(f"{name}: expected check {check}, the Python reader says {verdict!r}")
        mode = "prefix" if name in PARSER_SPECIFIC else "exact"
        if "\t" in verdict or "\n" in verdict:
            raise SystemExit(f"{name}: the message has a tab or newline: {verdict!r}")
        rows.append((name, str(check), mode, verdict))
    with open(os.path.join(out, "cases.tsv"), "w", encoding="utf-8") as f:
        for r in rows:
            f.write("\t".join(r) + "\n")


def table(path):
    """The Python reader's tensor table of a file: name, dtype, shape (AxB), offset, size, and the
    sum of the values as numpy reads them (float32 for float tensors, summed in float64)."""
    m = read_model(path)
    for e in m.entries:
        a = m.tensors[e.name]
        total = repr(float(a.astype(np.float32).astype(np.float64).sum())) if a.dtype.kind == "f" else str(int(a.astype(np.int64).sum()))
        print("\t".join([e.name, e.dtype, "x".join(str(d) for d in e.shape), str(e.offset), str(e.size), total]))
    m.close()


if __name__ == "__main__":
    if sys.argv[1] == "--table":
        table(sys.argv[2])
    else:
        main(sys.argv[1])
