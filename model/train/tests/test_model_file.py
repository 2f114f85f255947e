"""The model file's round trip and every rejection of docs/model-format.md.

Damaged files are built here from the documented layout (struct and zlib, not the module's
own helpers), so these tests also pin the document to the implementation.
"""

import json
import os
import struct
import subprocess
import sys
import zlib

import numpy as np
import pytest
import torch

from dfgap import config as config_mod
from dfgap import export
from dfgap.model_file import ModelFileError, file_sha256, read_model, write_model

torch.set_num_threads(1)

HEADER = struct.Struct("<8sIIIIQQQQII")
FIELDS = ("magic", "version", "header_size", "flags", "tensor_count", "json_offset", "json_size",
          "data_offset", "data_size", "checksum", "header_checksum")
TRAIN_DIR = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def meta(stages=("seg", "pose")):
    return {"name": "tiny", "producer": "tests", "producer_version": "0", "stages": list(stages)}


def sample():
    rng = np.random.default_rng(0)
    tensors = {
        "seg.conv.weight": rng.standard_normal((4, 3, 3, 3)).astype(np.float32),
        "seg.conv.bias": rng.standard_normal(4).astype(np.float32),
        "seg.q.weight": rng.integers(-128, 128, (5, 7), dtype=np.int8),
        "seg.q.bias": rng.integers(-1000, 1000, 5).astype(np.int32),
        "pose.act": rng.integers(0, 256, (3, 1, 2), dtype=np.uint8),
        "pose.half": rng.standard_normal((2, 3)).astype(np.float16),
        "pose.scalar": np.float32(2.5),
        "pose.empty": np.zeros((0, 3), np.float32),
    }
    quant = {
        "seg.q.weight": (np.array([0.5, 0.25, 1e-3, 3.0, 7.0], np.float32), np.array([0, 1, -1, 127, -128]), 0),
        "seg.q.bias": (np.array([0.01], np.float32), np.array([0]), -1),
        "pose.act": (np.array([0.1, 0.2], np.float32), np.array([0, 255]), 2),
    }
    cfg = {"seg": {"image_size": 8, "widths": [2, 4]}, "pose": {"crop_size": 4}, "train": {"lr": 0.001}}
    return tensors, cfg, meta(), quant


@pytest.fixture
def model_path(tmp_path):
    tensors, cfg, m, quant = sample()
    path = tmp_path / "tiny.dfgm"
    write_model(path, tensors, cfg, m, quant)
    return path


def unpack(blob):
    return dict(zip(FIELDS, HEADER.unpack_from(blob, 0)))


def pack(h, body):
    """Header fields + everything after the header, with both checksums recomputed."""
    h = dict(h, checksum=zlib.crc32(body))
    head = HEADER.pack(*(h[f] for f in FIELDS))[:60]
    return head + struct.pack("<I", zlib.crc32(head)) + body


def rebuild(path, mutate=None, json_bytes=None, **fields):
    """Rewrites path with its JSON changed (by mutate(doc), or replaced by json_bytes) and header
    fields overridden, keeping the data section and making the layout and checksums consistent."""
    blob = path.read_bytes()
    h = unpack(blob)
    data = blob[h["data_offset"]:]
    if json_bytes is None:
        doc = json.loads(blob[64:64 + h["json_size"]])
        if mutate is not None:
            mutate(doc)
        json_bytes = json.dumps(doc).encode()
    data_offset = (64 + len(json_bytes) + 63) // 64 * 64
    h.update(json_size=len(json_bytes), data_offset=data_offset)
    h.update(fields)
    body = json_bytes + b"\0" * (data_offset - 64 - len(json_bytes)) + data
    path.write_bytes(pack(h, body))


def rejected(path):
    with pytest.raises(ModelFileError) as info:
        read_model(path)
    assert str(info.value).startswith(f"{path}: ")
    return info.value.problem


def entry(doc, name):
    return next(e for e in doc["tensors"] if e["name"] == name)


# --- round trip -------------------------------------------------------------------------------

def test_round_trip_is_exact_aligned_and_read_only(model_path):
    tensors, cfg, m, quant = sample()
    with read_model(model_path) as f:
        assert f.config == cfg and f.meta == m
        assert list(f.tensors) == sorted(tensors)
        for name, want in tensors.items():
            got = f.tensors[name]
            assert got.dtype == np.asarray(want).dtype and got.shape == np.shape(want)
            assert np.array_equal(got, want)
            assert got.size == 0 or got.ctypes.data % 64 == 0
            assert not got.flags.writeable
        with pytest.raises(ValueError):
            f.tensors["seg.conv.weight"][0, 0, 0, 0] = 1.0
        assert set(f.quant) == set(quant)
        for name, (scale, zp, axis) in quant.items():
            q = f.quant[name]
            assert q.axis == axis and q.scale.dtype == np.float32 and q.zero_point.dtype == np.int32
            assert np.array_equal(q.scale, scale) and np.array_equal(q.zero_point, zp)
        assert f.header.flags == 0b111


def test_layout_matches_the_document(model_path):
    blob = model_path.read_bytes()
    h = unpack(blob)
    assert h["magic"] == b"DFGAPMDL" and h["version"] == 1 and h["header_size"] == 64
    assert h["json_offset"] == 64 and h["data_offset"] % 64 == 0 and h["data_size"] % 64 == 0
    assert len(blob) == h["data_offset"] + h["data_size"]
    assert h["checksum"] == zlib.crc32(blob[64:])
    assert h["header_checksum"] == zlib.crc32(blob[:60])
    doc = json.loads(blob[64:64 + h["json_size"]].decode("utf-8"))
    assert set(doc) == {"config", "meta", "tensors"} and h["tensor_count"] == len(doc["tensors"])
    w = entry(doc, "seg.conv.weight")
    raw = blob[h["data_offset"] + w["offset"]:h["data_offset"] + w["offset"] + w["size"]]
    assert raw == sample()[0]["seg.conv.weight"].astype("<f4").tobytes()
    assert entry(doc, "seg.q.weight")["quant"]["axis"] == 0


def test_output_is_deterministic_and_leaves_no_temporary(tmp_path):
    tensors, cfg, m, quant = sample()
    write_model(tmp_path / "a.dfgm", tensors, cfg, m, quant)
    reordered = {k: torch.from_numpy(np.asarray(v)) for k, v in reversed(list(tensors.items()))}
    write_model(tmp_path / "b.dfgm", reordered, dict(reversed(list(cfg.items()))), m, quant)
    assert (tmp_path / "a.dfgm").read_bytes() == (tmp_path / "b.dfgm").read_bytes()
    write_model(tmp_path / "a.dfgm", tensors, cfg, m, quant)  # replaces in place
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.dfgm", "b.dfgm"]
    # Strided and big-endian inputs are stored row-major, little endian: same bytes again.
    odd = dict(tensors)
    odd["seg.conv.weight"] = np.asfortranarray(tensors["seg.conv.weight"]).astype(">f4")
    odd["seg.q.bias"] = np.stack([tensors["seg.q.bias"]] * 2, axis=1).astype(">i4")[:, 0]
    assert not odd["seg.q.bias"].flags.c_contiguous and not odd["seg.conv.weight"].flags.c_contiguous
    write_model(tmp_path / "b.dfgm", odd, cfg, m, quant)
    assert (tmp_path / "a.dfgm").read_bytes() == (tmp_path / "b.dfgm").read_bytes()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.dfgm", "b.dfgm"]


def test_writer_refuses_what_the_format_cannot_hold(tmp_path):
    tensors, cfg, m, quant = sample()
    path = tmp_path / "x.dfgm"
    cases = [
        (dict(tensors, **{"seg.d": np.zeros(2)}), cfg, m, quant, "dtype float64 cannot be stored"),
        (dict(tensors, **{"other.w": np.zeros(2, np.float32)}), cfg, m, quant, "must start with a present stage"),
        (tensors, cfg, dict(m, stages=["pose", "seg"]), quant, "in the order seg, pose"),
        (tensors, cfg, {k: v for k, v in m.items() if k != "name"}, quant, "meta.name is missing"),
        (tensors, {"seg": {}}, m, quant, "config.pose is missing"),
        (tensors, cfg, m, dict(quant, nope=([1.0], [0], -1)), "quant given for 'nope'"),
        (tensors, cfg, m, dict(quant, **{"seg.conv.bias": ([1.0], [0], -1)}), "a f32 tensor cannot be quantized"),
        (tensors, cfg, m, dict(quant, **{"seg.q.bias": ([0.0], [0], -1)}), "scales must be finite float32"),
        (tensors, cfg, m, dict(quant, **{"seg.q.bias": ([1e39], [0], -1)}), "scales must be finite float32"),
        (tensors, cfg, m, dict(quant, **{"pose.act": ([1.0, 1.0], [0, 256], 2)}), "u8 zero points must be integers in [0, 255]"),
        (tensors, cfg, m, dict(quant, **{"pose.act": ([1.0], [0], 2)}), "scale has 1 values, but axis 2 has 2"),
        (tensors, dict(cfg, bad=float("nan")), m, quant, "cannot be written as JSON"),
    ]
    for t, c, mm, q, message in cases:
        with pytest.raises(ModelFileError) as info:
            write_model(path, t, c, mm, q)
        assert message in str(info.value), (message, str(info.value))
        assert not path.exists()
    assert list(tmp_path.iterdir()) == []


# --- rejections --------------------------------------------------------------------------------

def test_truncated_files(model_path):
    blob = model_path.read_bytes()
    h = unpack(blob)
    for n in (0, 1, 32, 63):
        model_path.write_bytes(blob[:n])
        assert rejected(model_path) == f"truncated: {n} bytes, shorter than the 64-byte header"
    for n in (64, 64 + h["json_size"] // 2, h["data_offset"], h["data_offset"] + 100, len(blob) - 1):
        model_path.write_bytes(blob[:n])
        assert rejected(model_path) == f"truncated: the header gives {len(blob)} bytes, the file has {n}"
    model_path.write_bytes(blob + b"\0" * 3)
    assert rejected(model_path).startswith("3 unexpected bytes after the data section")


def test_bad_magic_version_and_header(model_path):
    blob = model_path.read_bytes()
    model_path.write_bytes(b"DFGAPMDX" + blob[8:])
    assert rejected(model_path).startswith("not a DFGAP model file (magic 44464741504d4458")
    model_path.write_bytes(blob[:8] + struct.pack("<I", 2) + blob[12:])
    assert rejected(model_path) == "unsupported format version 2 (this reader reads version 1)"
    damaged = bytearray(blob)
    damaged[32] ^= 0x01  # json_size, header checksum left as it was
    model_path.write_bytes(bytes(damaged))
    assert rejected(model_path).startswith("header checksum mismatch")
    h = unpack(blob)
    for fields, message in [
        ({"header_size": 128}, "header size is 128"),
        ({"flags": h["flags"] | 8}, "unknown header flags 0x8"),
        ({"json_offset": 128}, "the JSON section starts at 128"),
        ({"data_offset": h["data_offset"] + 64}, f"the data section starts at {h['data_offset'] + 64}"),
        ({"data_size": h["data_size"] - 1}, f"the data section's size {h['data_size'] - 1} is not a multiple of 64"),
    ]:
        model_path.write_bytes(pack(dict(h, **fields), blob[64:]))
        assert rejected(model_path).startswith(message)


def test_flipped_bytes_fail_the_checksum(model_path):
    blob = model_path.read_bytes()
    h = unpack(blob)
    for at in (64 + 5, h["data_offset"] + 3, len(blob) - 1):
        damaged = bytearray(blob)
        damaged[at] ^= 0x20
        model_path.write_bytes(bytes(damaged))
        assert rejected(model_path).startswith("checksum mismatch (stored ")


def test_json_section_must_be_a_well_formed_object(model_path):
    pristine = model_path.read_bytes()
    for raw, message in [
        (b"[1, 2]", "the JSON section is not an object (it is an array)"),
        (b'{"config": {}, ', "the JSON section is not valid JSON"),
        (b'"text"', "the JSON section is not an object (it is a string)"),
        (b'{"a": 1, "a": 2}', "the JSON section is not valid JSON: key 'a' appears twice"),
        (b'{"x": NaN}', "the JSON section is not valid JSON: 'NaN' is not JSON"),
        (b'{"x": 1e400}', "the JSON section is not valid JSON: number overflow parsing '1e400'"),
        (b'{"x": "\xff"}', "the JSON section is not UTF-8 (byte 7)"),
        (b'{"meta": {}, "tensors": []}', "the JSON section: 'config' is missing"),
    ]:
        model_path.write_bytes(pristine)
        rebuild(model_path, json_bytes=raw)
        assert rejected(model_path).startswith(message), (raw, rejected(model_path))


def corrupt(model_path, mutate, **fields):
    pristine = model_path.read_bytes()
    rebuild(model_path, mutate, **fields)
    problem = rejected(model_path)
    model_path.write_bytes(pristine)
    return problem


def test_tensor_table_rejections(model_path):
    h = unpack(model_path.read_bytes())
    size = h["data_size"]

    def set_field(name, key, value):
        return lambda doc: entry(doc, name).__setitem__(key, value)

    def drop_scale(doc):
        entry(doc, "seg.q.weight")["quant"]["scale"].pop()

    def drop_zero_point(doc):
        entry(doc, "pose.act")["quant"]["zero_point"].pop()

    def overlap(doc):
        entry(doc, "seg.conv.weight")["offset"] = entry(doc, "seg.conv.bias")["offset"]

    def swap_first_two(doc):
        doc["tensors"][0], doc["tensors"][1] = doc["tensors"][1], doc["tensors"][0]

    def repeat_name(doc):
        doc["tensors"][1]["name"] = doc["tensors"][0]["name"]

    assert corrupt(model_path, set_field("seg.q.weight", "offset", size)) == \
        f"tensor 'seg.q.weight': bytes [{size}, {size + 35}) lie outside the data section ({size} bytes)"
    assert corrupt(model_path, set_field("seg.q.weight", "offset", 2 ** 40)).endswith(
        f"lie outside the data section ({size} bytes)")
    assert corrupt(model_path, set_field("seg.conv.bias", "offset", 68)) == \
        "tensor 'seg.conv.bias': offset 68 is not a multiple of 64"
    assert corrupt(model_path, overlap).startswith("tensors 'seg.conv.bias' [")
    assert corrupt(model_path, overlap).endswith(") overlap")
    assert corrupt(model_path, set_field("seg.conv.bias", "shape", [5])) == \
        "tensor 'seg.conv.bias': size is 16 bytes, but shape [5] of f32 needs 20"
    assert corrupt(model_path, set_field("seg.conv.bias", "size", 12)) == \
        "tensor 'seg.conv.bias': size is 12 bytes, but shape [4] of f32 needs 16"
    assert corrupt(model_path, set_field("seg.conv.bias", "dtype", "f64")) == \
        "tensor 'seg.conv.bias': unknown dtype \"f64\" (known: f32 f16 i8 u8 i32)"
    assert corrupt(model_path, set_field("seg.conv.bias", "dtype", ["f32"])) == \
        "tensor 'seg.conv.bias': unknown dtype [\"f32\"] (known: f32 f16 i8 u8 i32)"
    assert corrupt(model_path, set_field("seg.conv.bias", "shape", [2, -2])).startswith(
        "tensor 'seg.conv.bias': shape [2, -2] is not a list of integers >= 0")
    assert corrupt(model_path, set_field("seg.conv.bias", "shape", [1] * 9)) == \
        "tensor 'seg.conv.bias': shape has 9 dimensions (at most 8)"
    assert corrupt(model_path, drop_scale) == \
        "tensor 'seg.q.weight': quant.scale has 4 values, but axis 0 has 5 channels"
    assert corrupt(model_path, drop_zero_point) == \
        "tensor 'pose.act': quant.zero_point has 1 values, but axis 2 has 2 channels"
    assert corrupt(model_path, set_field("seg.q.bias", "quant", {"axis": -1, "scale": [1.0, 2.0], "zero_point": [0, 0]})) \
        == "tensor 'seg.q.bias': quant.scale has 2 values, but per-tensor quantization has 1 value"
    assert corrupt(model_path, set_field("seg.q.weight", "quant", {"axis": 2, "scale": [1.0], "zero_point": [0]})) \
        .startswith("tensor 'seg.q.weight': quant.axis is 2; it must be -1 (per tensor) or a dimension 0..1")
    assert corrupt(model_path, set_field("seg.q.bias", "quant", {"axis": -1, "scale": [-1.0], "zero_point": [0]})) \
        .startswith("tensor 'seg.q.bias': quant.scale[0] is -1.0; scales must be finite float32 values > 0")
    assert corrupt(model_path, set_field("seg.q.weight", "quant", {"axis": -1, "scale": [1.0], "zero_point": [200]})) \
        == "tensor 'seg.q.weight': quant.zero_point[0] is 200; i8 zero points must be integers in [-128, 127]"
    assert corrupt(model_path, set_field("seg.conv.bias", "quant", {"axis": -1, "scale": [1.0], "zero_point": [0]})) \
        == "tensor 'seg.conv.bias': quant: a f32 tensor cannot be quantized (only i8 u8 i32)"
    assert corrupt(model_path, set_field("seg.q.bias", "quant", {"axis": -1, "scale": [1.0]})) \
        == "tensor 'seg.q.bias': quant: 'zero_point' is missing"
    assert corrupt(model_path, set_field("seg.conv.bias", "stride", [1])) == \
        "tensor 'seg.conv.bias': unknown field 'stride'"
    assert corrupt(model_path, set_field("seg.conv.bias", "name", "head.bias")).startswith(
        "tensor 'head.bias': the name must start with a present stage (seg., pose.)")
    assert corrupt(model_path, swap_first_two).endswith("the table is not sorted by name (byte order)")
    assert corrupt(model_path, repeat_name).endswith("the name repeats")
    assert corrupt(model_path, lambda doc: doc["tensors"].pop()) == \
        f"the header counts {h['tensor_count']} tensors, the table lists {h['tensor_count'] - 1}"


def test_meta_and_flags_must_agree(model_path):
    h = unpack(model_path.read_bytes())

    def only_seg(doc):
        doc["meta"]["stages"] = ["seg"]

    def no_pose_tensors(doc):
        doc["tensors"] = [e for e in doc["tensors"] if e["name"].startswith("seg.")]

    def no_quant(doc):
        for e in doc["tensors"]:
            e.pop("quant", None)

    assert corrupt(model_path, only_seg) == 'header flags 0x7 disagree with meta.stages ["seg"]'
    assert corrupt(model_path, no_pose_tensors, tensor_count=4) == \
        "stage pose is listed in meta.stages but has no tensors"
    assert corrupt(model_path, no_quant) == \
        "header flag 'quantized' is set, but no tensor has quantization parameters"
    assert corrupt(model_path, lambda doc: doc["meta"].pop("producer")) == "meta.producer is missing"
    assert corrupt(model_path, lambda doc: doc["config"].pop("pose")) == \
        "config.pose is missing or not an object, but stage pose is present"
    assert corrupt(model_path, lambda doc: doc.__setitem__("extra", 1)) == \
        "the JSON section: unknown field 'extra'"
    assert h["flags"] == 7


# --- export CLI --------------------------------------------------------------------------------

def checkpoint(path, stage, module, cfg, iteration=7, **extra):
    opt = torch.optim.SGD(module.parameters(), lr=0.1)
    torch.save({"format": "dfgap-checkpoint", "stage": stage, "config": cfg, "iteration": iteration,
                "model": module.state_dict(), "optimizer": opt.state_dict(), "rng": torch.get_rng_state(),
                "command": f"/usr/bin/python3 -m dfgap.train --stage {stage}", **extra}, path)


def tiny_seg():
    torch.manual_seed(0)
    return torch.nn.Sequential(torch.nn.Conv2d(3, 4, 3), torch.nn.BatchNorm2d(4), torch.nn.ReLU())


def run_export(capsys, *args):
    try:
        rc = export.main([str(a) for a in args])
    except SystemExit as e:
        rc = e.code
    out, err = capsys.readouterr()
    return rc, out, err


def test_export_and_list(tmp_path, capsys):
    cfg = config_mod.preset("edge")
    seg = tiny_seg()
    pose = torch.nn.Linear(3, 2)
    checkpoint(tmp_path / "seg.pt", "seg", seg, cfg, iteration=12000, train_split="/data/train")
    pose_cfg = config_mod.preset("edge")
    pose_cfg["pose"]["vit_depth"] = 2
    pose_cfg["train"]["iterations"] = 500
    checkpoint(tmp_path / "pose.pt", "pose", pose, pose_cfg, iteration=500)

    rc, out, err = run_export(capsys, "--seg", tmp_path / "seg.pt", "--pose", tmp_path / "pose.pt",
                              "--out", tmp_path / "m.dfgm")
    assert (rc, err) == (0, "") and out.startswith(f"wrote {tmp_path / 'm.dfgm'}: 8 tensors (seg 6, pose 2)")
    with read_model(tmp_path / "m.dfgm") as f:
        want = {f"seg.{k}": v for k, v in seg.state_dict().items() if not k.endswith("num_batches_tracked")}
        want.update({f"pose.{k}": v for k, v in pose.state_dict().items()})
        assert set(f.tensors) == set(want)
        for name, v in want.items():
            assert f.tensors[name].dtype == np.float32 and np.array_equal(f.tensors[name], v.numpy())
        assert f.config["seg"] == cfg["seg"] and f.config["pose"] == pose_cfg["pose"]
        assert f.config["train"] == cfg["train"]
        m = f.meta
        assert (m["name"], m["producer"], m["stages"]) == ("m", "dfgap.export", ["seg", "pose"])
        assert m["iteration"] == {"seg": 12000, "pose": 500}
        assert m["command"]["pose"] == "/usr/bin/python3 -m dfgap.train --stage pose"
        assert m["sources"]["pose"]["train"]["iterations"] == 500
        assert m["sources"]["seg"]["train_split"] == "/data/train"
        assert len(m["sources"]["seg"]["checkpoint_sha256"]) == 64
        assert f.quant == {}

    # Same checkpoints and name: same bytes, wherever the file goes.
    rc, _, _ = run_export(capsys, "--seg", tmp_path / "seg.pt", "--pose", tmp_path / "pose.pt",
                          "--out", tmp_path / "again.dfgm", "--name", "m")
    assert rc == 0 and (tmp_path / "again.dfgm").read_bytes() == (tmp_path / "m.dfgm").read_bytes()

    rc, out, err = run_export(capsys, "--seg", tmp_path / "seg.pt", "--out", tmp_path / "s.dfgm", "--name", "segonly")
    assert rc == 0
    with read_model(tmp_path / "s.dfgm") as f:
        assert f.meta["stages"] == ["seg"] and f.header.flags == 1 and f.config == cfg

    rc, out, err = run_export(capsys, "--list", tmp_path / "m.dfgm")
    assert rc == 0 and err == ""
    assert "version 1" in out and "flags 0x3 (seg pose)" in out
    assert "seg       iteration 12000" in out and "image_size=256" in out and "vit_depth=2" in out
    assert "seg.0.weight" in out and "4x3x3x3" in out and "432" in out
    assert "total     8 tensors, 136 values, 544 bytes of tensor data (896 bytes with alignment)" in out


def test_export_half_precision(tmp_path, capsys):
    cfg = config_mod.preset("edge")
    seg = tiny_seg()
    checkpoint(tmp_path / "seg.pt", "seg", seg, cfg)
    rc, _, err = run_export(capsys, "--seg", tmp_path / "seg.pt", "--out", tmp_path / "h.dfgm", "--dtype", "f16")
    assert (rc, err) == (0, "")
    with read_model(tmp_path / "h.dfgm") as f:
        assert f.meta["weights_dtype"] == "f16"
        w = f.tensors["seg.0.weight"]
        assert w.dtype == np.float16
        assert np.array_equal(w, seg.state_dict()["0.weight"].numpy().astype(np.float16))
    with torch.no_grad():
        seg[0].weight[0, 0, 0, 0] = 1e6  # beyond float16's range
    checkpoint(tmp_path / "big.pt", "seg", seg, cfg)
    rc, _, err = run_export(capsys, "--seg", tmp_path / "big.pt", "--out", tmp_path / "b.dfgm", "--dtype", "f16")
    assert rc == 2 and "seg.0.weight overflows float16" in err


def test_export_keeps_a_stage_from_a_model_file(tmp_path, capsys):
    # Retrain one stage, keep the other as shipped: the pose stage comes from the old f16 file,
    # bit for bit, with its config, iteration and command, and its source names that file.
    cfg = config_mod.preset("edge")
    pose_cfg = config_mod.preset("edge")
    pose_cfg["pose"]["vit_depth"] = 2
    checkpoint(tmp_path / "seg-old.pt", "seg", tiny_seg(), cfg, iteration=5)
    pose = torch.nn.Linear(3, 2)
    checkpoint(tmp_path / "pose.pt", "pose", pose, pose_cfg, iteration=5000)
    rc, _, err = run_export(capsys, "--seg", tmp_path / "seg-old.pt", "--pose", tmp_path / "pose.pt",
                            "--out", tmp_path / "old.dfgm", "--dtype", "f16")
    assert (rc, err) == (0, "")
    torch.manual_seed(1)
    seg = torch.nn.Sequential(torch.nn.Conv2d(3, 4, 3), torch.nn.BatchNorm2d(4), torch.nn.ReLU())
    checkpoint(tmp_path / "seg.pt", "seg", seg, cfg, iteration=3000)
    rc, out, err = run_export(capsys, "--seg", tmp_path / "seg.pt", "--pose", tmp_path / "old.dfgm",
                              "--out", tmp_path / "new.dfgm", "--dtype", "f16")
    assert (rc, err) == (0, "") and "(seg 6, pose 2)" in out
    with read_model(tmp_path / "old.dfgm") as old, read_model(tmp_path / "new.dfgm") as new:
        for k in ("pose.weight", "pose.bias"):
            assert new.tensors[k].dtype == np.float16 and np.array_equal(new.tensors[k], old.tensors[k])
        assert np.array_equal(new.tensors["seg.0.weight"], seg.state_dict()["0.weight"].numpy().astype(np.float16))
        assert new.config["pose"] == pose_cfg["pose"] and new.config["seg"] == cfg["seg"]
        assert new.meta["iteration"] == {"seg": 3000, "pose": 5000}
        assert new.meta["command"]["pose"] == "/usr/bin/python3 -m dfgap.train --stage pose"
        src = new.meta["sources"]["pose"]
        assert src["model_file_sha256"] == file_sha256(tmp_path / "old.dfgm")
        assert src["checkpoint_sha256"] == old.meta["sources"]["pose"]["checkpoint_sha256"]

    rc, _, err = run_export(capsys, "--seg", tmp_path / "old.dfgm", "--pose", tmp_path / "seg.pt",
                            "--out", tmp_path / "x.dfgm")
    assert rc == 2 and "a 'seg' checkpoint, given as --pose" in err
    rc, _, err = run_export(capsys, "--seg", tmp_path / "seg.pt", "--out", tmp_path / "s.dfgm")
    assert rc == 0
    rc, _, err = run_export(capsys, "--seg", tmp_path / "seg.pt", "--pose", tmp_path / "s.dfgm",
                            "--out", tmp_path / "x.dfgm")
    assert rc == 2 and "has no pose stage (stages: seg)" in err
    rc, _, err = run_export(capsys, "--seg", model_path_of_quantized(tmp_path), "--out", tmp_path / "x.dfgm")
    assert rc == 2 and "a quantized model file" in err


def model_path_of_quantized(tmp_path):
    tensors, cfg, m, quant = sample()
    path = tmp_path / "q.dfgm"
    write_model(path, tensors, cfg, m, quant)
    return path


def test_export_refuses_bad_input(tmp_path, capsys):
    cfg = config_mod.preset("edge")
    text = tmp_path / "notes.txt"
    text.write_text("not a checkpoint\n")
    torch.save(tiny_seg().state_dict(), tmp_path / "bare.pt")
    checkpoint(tmp_path / "seg.pt", "seg", tiny_seg(), cfg)
    torch.save({"format": "something-else"}, tmp_path / "other.pt")
    broken = tiny_seg()
    with torch.no_grad():
        broken[0].weight[0, 0, 0, 0] = float("nan")
    checkpoint(tmp_path / "nan.pt", "seg", broken, cfg)
    out = tmp_path / "m.dfgm"
    cases = [
        (["--seg", text, "--out", out], f"{text}: not a torch checkpoint ("),
        (["--seg", tmp_path / "bare.pt", "--out", out], f"{tmp_path / 'bare.pt'}: not a DFGAP checkpoint (no "
                                                        "'format': 'dfgap-checkpoint'; a bare state_dict?)"),
        (["--seg", tmp_path / "other.pt", "--out", out], "not a DFGAP checkpoint (format 'something-else'"),
        (["--pose", tmp_path / "seg.pt", "--out", out], f"{tmp_path / 'seg.pt'}: a 'seg' checkpoint, given as --pose"),
        (["--seg", tmp_path / "missing.pt", "--out", out], "missing.pt: no such file"),
        (["--seg", tmp_path / "nan.pt", "--out", out], "model.0.weight has 1 non-finite values"),
        (["--list", tmp_path / "seg.pt"], "not a DFGAP model file (magic 504b0304"),
        (["--out", out], "give --seg and/or --pose"),
        (["--seg", tmp_path / "seg.pt"], "--out FILE is required"),
    ]
    for args, message in cases:
        rc, stdout, stderr = run_export(capsys, *args)
        assert rc == 2, (args, stderr)
        assert stderr.startswith("dfgap.export: error: ") and message in stderr, (message, stderr)
        assert stderr.count("\n") == 1 and stdout == ""
        assert not out.exists()


def test_export_module_entry_point(tmp_path):
    text = tmp_path / "notes.txt"
    text.write_text("hello")
    r = subprocess.run([sys.executable, "-m", "dfgap.export", "--seg", str(text), "--out", str(tmp_path / "m")],
                       cwd=TRAIN_DIR, capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr.startswith(f"dfgap.export: error: {text}: not a torch checkpoint") and r.stderr.count("\n") == 1
