"""The ONNX exports (dfgap.onnx_export) and the golden tensors (dfgap.golden) of the edge-config
nets, randomly initialised with a fixed seed."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest
import torch

from dfgap import config, export, golden, onnx_export, rolling_unet
from dfgap.model_file import read_model, write_model
from dfgap.pose_net import PoseNet
from dfgap.predict import load_models
from dfgap.seg_net import SegmentationNet

torch.set_num_threads(1)

TRAIN_DIR = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SPLIT = os.path.join(TRAIN_DIR, "..", "..", "tests", "fixtures", "tiny", "test-seen")
OPENCV_ATOL = 1e-4  # measured: ~4e-6 on both accepted graphs


@pytest.fixture(scope="module")
def nets():
    cfg = config.preset("edge")
    torch.manual_seed(0)
    return cfg, SegmentationNet(cfg["seg"]).eval(), PoseNet(cfg["pose"]).eval()


@pytest.fixture(scope="module")
def model_file(nets, tmp_path_factory):
    cfg, seg, pose = nets
    tensors = {**export.stage_tensors("seg", "seg", seg.state_dict()),
               **export.stage_tensors("pose", "pose", pose.state_dict())}
    path = str(tmp_path_factory.mktemp("model") / "edge-random.dfgm")
    write_model(path, tensors, cfg, {"name": "edge-random", "producer": "tests", "producer_version": "0",
                                     "stages": ["seg", "pose"]})
    return path


def test_roll_by_conv_equals_channel_roll_bit_for_bit():
    g = torch.Generator().manual_seed(3)
    x = torch.randn(2, 37, 8, 12, generator=g) * 100  # more channels than either axis is long
    for dim in (2, 3):
        for sign in (1, -1):
            assert torch.equal(onnx_export.roll_by_conv(x, dim, sign), rolling_unet.channel_roll(x, dim, sign))


def _evaluate(graph, feeds):
    """The few ONNX ops of the atan2 symbolic, in numpy (no ONNX runtime in Debian 12)."""
    from onnx import numpy_helper
    values = dict(feeds)
    values.update({t.name: numpy_helper.to_array(t) for t in graph.initializer})
    ops = {"Div": np.divide, "Atan": np.arctan, "Less": np.less, "Greater": np.greater, "Equal": np.equal,
           "Add": np.add, "Where": np.where}
    with np.errstate(divide="ignore", invalid="ignore"):
        for node in graph.node:
            if node.op_type == "Constant":
                values[node.output[0]] = numpy_helper.to_array(node.attribute[0].t)
            else:
                values[node.output[0]] = ops[node.op_type](*[values[i] for i in node.input])
    return values[graph.output[0].name]


def test_atan2_symbolic_matches_torch(tmp_path):
    onnx = pytest.importorskip("onnx")
    onnx_export._register_atan2()

    class Atan2(torch.nn.Module):
        def forward(self, y, x):
            return torch.atan2(y, x)

    v = torch.tensor([-2.0, -1.0, -1e-3, 0.0, 1e-3, 0.5, 3.0])
    y, x = (t.reshape(-1) for t in torch.meshgrid(v, v, indexing="ij"))
    path = str(tmp_path / "atan2.onnx")
    torch.onnx.export(Atan2(), (y, x), path, opset_version=16, input_names=["y", "x"])
    got = _evaluate(onnx.load(path).graph, {"y": y.numpy(), "x": x.numpy()})
    np.testing.assert_allclose(got, torch.atan2(y, x).numpy(), rtol=0, atol=1e-6)


def test_onnx_export_and_opencv(nets, tmp_path):
    onnx = pytest.importorskip("onnx")
    cfg, seg, pose = nets
    out = str(tmp_path / "onnx")
    # seg_full is left out here: torch's exporter alone spends ~18 s of CPU tracing the RPN and RoI
    # heads; `python3 -m dfgap.onnx_export` exports it (docs/model-format.md)
    graphs = [g for g in onnx_export.GRAPHS if g != "seg_full"]
    manifest = onnx_export.export_all(cfg, seg, pose, out, graphs=graphs, log=lambda m: None)
    on_disk = json.load(open(os.path.join(out, "manifest.json")))
    assert on_disk["graphs"] == json.loads(json.dumps(manifest["graphs"]))
    graphs = {g["graph"]: g for g in manifest["graphs"]}
    assert list(graphs) == [g for g in onnx_export.GRAPHS if g != "seg_full"]
    for name, g in graphs.items():
        assert g["exported"], (name, g.get("reason"))
        onnx.checker.check_model(onnx.load(os.path.join(out, g["file"])))
    assert graphs["pose_full"]["opset"] == 16 and graphs["seg_features"]["opset"] == 13
    s = cfg["seg"]["image_size"]
    assert {o["name"]: o["shape"] for o in graphs["seg_features"]["outputs"]}["p2"] == [1, 64, s // 4, s // 4]
    assert [i["name"] for i in graphs["pose_full"]["inputs"]] == ["crop", "geometry", "cls"]
    for name in ("seg_backbone_opencv", "pose_vit"):  # what OpenCV 4.6 runs, against torch
        cv = graphs[name]["opencv"]
        assert cv["accepted"], (name, cv.get("reason"))
        assert cv["max_abs"] < OPENCV_ATOL and cv["max_rel"] < 1e-5, (name, cv)
    for name in ("seg_features",):
        cv = graphs[name]["opencv"]
        assert not cv["accepted"] and "GatherElements" in cv["reason"] and cv["why"]
    assert not graphs["pose_full"]["opencv"]["accepted"]


# The product's pose stage turns a side class's frame by its side head: that export (pose_full, the
# bench's ONNX Runtime peer) must hold no operator ONNX lacks (torch.isin had none).
def test_onnx_export_of_a_pose_stage_with_side_classes(nets, tmp_path):
    onnx = pytest.importorskip("onnx")
    cfg, seg, _ = nets
    cfg = {**cfg, "pose": config.preset("gripper")["pose"]}
    assert cfg["pose"]["side_classes"]
    torch.manual_seed(1)
    pose = PoseNet(cfg["pose"]).eval()
    out = str(tmp_path / "onnx")
    manifest = onnx_export.export_all(cfg, seg, pose, out, graphs=["pose_full"], log=lambda m: None)
    g = {g["graph"]: g for g in manifest["graphs"]}["pose_full"]
    assert g["exported"], g.get("reason")
    onnx.checker.check_model(onnx.load(os.path.join(out, g["file"])))


def _golden(model, out):
    return golden.main(["--model", model, "--split", SPLIT, "--views", "2", "--out", out, "--parts", "2",
                        "--other-parts", "1"])


def test_golden_is_deterministic_and_reproduces(model_file, tmp_path):
    a, b = str(tmp_path / "a"), str(tmp_path / "b")
    assert _golden(model_file, a) == 0
    assert _golden(model_file, b) == 0
    path = os.path.join(a, golden.FILE_NAME)
    data = open(path, "rb").read()
    assert data == open(os.path.join(b, golden.FILE_NAME), "rb").read()
    assert len(data) < 8 << 20

    m = read_model(path)
    meta = m.meta["golden"]
    t = {k: np.array(v) for k, v in m.tensors.items()}
    assert set(meta["tensors"]) == set(t)
    assert [v["name"] for v in meta["views"]] == ["Box_200000_0_0", "Box_200000_0_1"]
    assert meta["views"][0]["all_stages"] and not meta["views"][1]["all_stages"]
    assert "seg.view0.pyramid.p2" in t and "seg.view1.pyramid.p2" not in t and "seg.view1.det.boxes" in t
    assert t["seg.view0.det.labels"].dtype == np.int32 and t["seg.view0.input"].dtype == np.float32
    for name, e in meta["tensors"].items():
        assert e["what"] and (e.get("exact") or e["atol"] > 0), name

    cfg, seg, pose = load_models(model_path=model_file)
    from dfgap.seg_data import dd
    view = dd.read_view(SPLIT, "Box_200000_0_0", depth=False, segmentation=False)
    assert np.array_equal(golden.network_input(view.rgb, cfg["seg"]["image_size"]).numpy(), t["seg.view0.input"])

    def close(name, value):
        np.testing.assert_allclose(value.detach().numpy(), t[name], rtol=0, atol=meta["tensors"][name]["atol"],
                                   err_msg=name)

    with torch.no_grad():
        feats = seg.features(torch.from_numpy(t["seg.view0.input"]))
        for k in ("p2", "p3", "p4", "p5"):
            close(f"seg.view0.pyramid.{k}", feats[k])
        close("seg.view0.mpm.mu", feats["mpm_mu"])
        close("seg.view0.mpm.pi", torch.softmax(feats["mpm_pi_logits"], 1))
        for v in ("view0", "view1"):
            out = pose(torch.from_numpy(t[f"pose.{v}.crop"]), torch.from_numpy(t[f"pose.{v}.geometry"]),
                       torch.from_numpy(t[f"pose.{v}.cls"]).long())
            for k in ("R", "t", "keypoints", "keypoint_depth", "log_var_rot"):
                close(f"pose.{v}.{k}", out[k])
        cls, patches = pose.vit(torch.from_numpy(t["pose.view0.crop"]))
        close("pose.view0.vit.patches", patches)


def test_clis_reject_a_missing_or_damaged_model(model_file, tmp_path, capsys):
    damaged = tmp_path / "damaged.dfgm"
    raw = bytearray(open(model_file, "rb").read())
    raw[len(raw) // 2] ^= 0xFF
    damaged.write_bytes(bytes(raw))
    for run in (lambda m: golden.main(["--model", m, "--split", SPLIT, "--out", str(tmp_path / "g")]),
                lambda m: onnx_export.main(["--model", m, "--out", str(tmp_path / "o")])):
        capsys.readouterr()
        assert run(str(damaged)) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "checksum mismatch" in err, err
    missing = str(tmp_path / "missing.dfgm")
    capsys.readouterr()
    assert golden.main(["--model", missing, "--split", SPLIT, "--out", str(tmp_path / "g")]) == 2
    err = capsys.readouterr().err
    assert err == f"dfgap.golden: error: {missing}: no such file\n", err
    proc = subprocess.run([sys.executable, "-m", "dfgap.onnx_export", "--model", missing, "--out", str(tmp_path / "o")],
                          cwd=TRAIN_DIR, capture_output=True, text=True)
    assert proc.returncode == 2 and proc.stderr == f"dfgap.onnx_export: error: {missing}: no such file\n", proc.stderr
    assert not os.path.exists(tmp_path / "g") and not os.path.exists(tmp_path / "o")
