"""The pose stage: ViT and PoseNet shapes, ablations, crop geometry, translation lifting,
symmetry sets, eq 14, the NLL, and PoseStage / estimate_poses on the fixture split."""

import math
import os

import numpy as np
import pytest
import torch

from dfgap import config
from dfgap import pose_losses as pl
from dfgap.crop import (CropBox, crop_part, crop_to_pixels, crop_to_plane, lift_translation, mask_box,
                        pixels_to_crop, translation_targets)
from dfgap.pose_data import PartWindows, PosePartDataset, dd
from dfgap.pose_net import PoseNet
from dfgap.pose_stage import PoseStage, estimate_poses
from dfgap.symmetry import all_sets, padded_sets, symmetric_geodesic
from dfgap.vit import ViT

FIXTURE = os.path.join(os.path.dirname(__file__), "..", "..", "..", "tests", "fixtures", "tiny", "train")


@pytest.fixture(autouse=True)
def one_thread():
    n = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(n)


def small_pose_cfg(**kw):
    c = config.preset("edge")["pose"]
    c.update({"vit_depth": 1, "crop_size": 56, "vit_dim": 48, "vit_heads": 2}, **kw)
    return c


def random_rotations(n, seed=0):
    q = torch.randn(n, 4, generator=torch.Generator().manual_seed(seed), dtype=torch.float64)
    q = q / q.norm(dim=1, keepdim=True)
    w, x, y, z = q.unbind(1)
    return torch.stack([
        torch.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        torch.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        torch.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1)], 1)


def inputs(b, size):
    geom = torch.tensor([[0.05, -0.1, 0.06, 0.06]]).repeat(b, 1)
    return torch.randn(b, 3, size, size), geom, torch.arange(b) % 9


# ---------------------------------------------------------------------------------------------
# networks


def test_vit_shapes_edge_and_paper():
    e = config.preset("edge")["pose"]
    vit = ViT(e["crop_size"], e["patch"], e["vit_dim"], e["vit_depth"], e["vit_heads"], e["vit_mlp_ratio"])
    cls, patches = vit(torch.randn(2, 3, 112, 112))
    assert cls.shape == (2, 192) and patches.shape == (2, 192, 8, 8)
    p = config.preset("paper")["pose"]
    vit = ViT(p["crop_size"], p["patch"], p["vit_dim"], p["vit_depth"], p["vit_heads"], p["vit_mlp_ratio"])
    # ViT-S/14: 12 blocks of 384 wide with LayerScale, 1 + 16 * 16 position embeddings
    assert sum(q.numel() for q in vit.parameters()) == 21628800
    with torch.no_grad():
        cls, patches = vit(torch.randn(1, 3, 224, 224))
    assert cls.shape == (1, 384) and patches.shape == (1, 384, 16, 16)


def check_outputs(out, b, n):
    assert out["R"].shape == (b, 3, 3) and out["t"].shape == (b, 3)
    assert out["keypoints"].shape == (b, n, 2) and out["keypoint_depth"].shape == (b, n)
    assert out["points_3d"].shape == (b, n, 3)
    assert out["log_var_rot"].shape == (b,) and out["log_var_t"].shape == (b,)
    eye = torch.eye(3).expand(b, 3, 3)
    assert torch.allclose(out["R"].transpose(1, 2) @ out["R"], eye, atol=1e-5)
    assert torch.all(out["keypoint_depth"] > 0)
    assert all(torch.isfinite(v).all() for v in out.values())


def test_posenet_edge_shapes_and_size():
    cfg = config.preset("edge")["pose"]
    net = PoseNet(cfg)
    assert sum(p.numel() for p in net.parameters()) < 3.5e6
    out = net(*inputs(3, 112))
    check_outputs(out, 3, 16)
    # fresh heads: keypoints on the 4x4 grid at reference depth, translation at the crop centre
    assert torch.allclose(out["keypoint_depth"], torch.full((3, 16), cfg["reference_depth"]), atol=1e-4)
    assert torch.allclose(out["trans"], torch.zeros(3, 3))


def test_posenet_paper_forward():
    net = PoseNet(config.preset("paper")["pose"])
    with torch.no_grad():
        check_outputs(net(*inputs(1, 224)), 1, 16)


@pytest.mark.parametrize("switch", [{"keypoints": False}, {"depth": False}, {"encoding": "none"},
                                    {"encoding": "cos_spherical"}, {"encoding": "cos_xyz"}, {"encoding": "mlp"},
                                    {"class_input": False}, {"keypoints": False, "depth": False, "encoding": "none"}])
def test_ablations_build_and_run(switch):
    cfg = small_pose_cfg(**switch)
    net = PoseNet(cfg)
    out = net(*inputs(2, cfg["crop_size"]))
    check_outputs(out, 2, 16)
    (out["R"].sum() + out["t"].sum() + out["keypoint_depth"].sum()).backward()
    if not cfg["keypoints"]:
        grid = (torch.arange(4) + 0.5) / 4
        assert torch.allclose(out["keypoints"][0, :4, 0], grid) and torch.allclose(out["keypoints"][0, ::4, 1], grid)
    if not cfg["depth"]:
        assert torch.all(out["keypoint_depth"] == cfg["reference_depth"])
    if not cfg["class_input"]:
        crops, geom, _ = inputs(2, cfg["crop_size"])
        check_outputs(net(crops, geom), 2, 16)


# ---------------------------------------------------------------------------------------------
# crop geometry and translation


def test_mask_box_is_the_documented_square():
    m = np.zeros((60, 80), bool)
    m[40:50, 10:30] = True  # columns 10-29, rows 40-49
    b = mask_box(m, 1.3)
    assert (b.u, b.v) == (19.5, 44.5) and b.side == pytest.approx(26.0)
    m[:] = False
    m[5, 7] = True
    b = mask_box(m, 1.3)
    assert (b.u, b.v, b.side) == (7.0, 5.0, 8.0)


def test_crop_coordinates_round_trip_and_warp():
    box = CropBox(37.25, 20.5, 30.0)
    uv = np.array([[37.25, 20.5], [22.25, 5.5], [60.0, 11.0]])
    c = pixels_to_crop(uv, box)
    assert np.allclose(c[:2], [[0.5, 0.5], [0.0, 0.0]])
    assert np.allclose(crop_to_pixels(c, box), uv)
    # crop pixel (a, b) samples the image at (s a + ou, s b + ov); a column/row ramp shows it
    h, w, size = 64, 96, 16
    rgb = np.zeros((h, w, 3), np.uint8)
    rgb[..., 0] = np.arange(w)[None, :]
    rgb[..., 1] = np.arange(h)[:, None]
    net, value = crop_part(rgb, np.ones((h, w), bool), box, size, outside_gain=1.0)
    s = box.side / size
    a = np.arange(size)
    assert np.allclose(value[0, :, 0] * 255, s * a + box.u - box.side / 2 + s / 2, atol=0.6)
    assert np.allclose(value[:, 0, 1] * 255, s * a + box.v - box.side / 2 + s / 2, atol=0.6)
    assert net.shape == (3, size, size) and net.dtype == np.float32
    # crop centre pixel (size/2 - 0.5 in crop pixels) is the box centre
    cc = np.array([[0.5, 0.5]])
    K = np.array([[500.0, 0, 40.0], [0, 510.0, 30.0], [0, 0, 1]])
    g = box.geometry(K)
    plane = crop_to_plane(cc[None], g[None])[0, 0]
    assert np.allclose(plane, [(box.u - 40) / 500, (box.v - 30) / 510])


def test_outside_mask_is_dimmed():
    rgb = np.full((40, 40, 3), 200, np.uint8)
    m = np.zeros((40, 40), bool)
    m[10:30, 10:30] = True
    _, value = crop_part(rgb, m, mask_box(m, 1.5), 30, outside_gain=0.3)
    assert value[15, 15, 0] == pytest.approx(200 / 255)
    assert value[0, 0, 0] == pytest.approx(0.3 * 200 / 255)


def test_translation_round_trip():
    box = CropBox(150.0, 90.0, 24.0)
    K = np.array([[507.5, 0, 159.5], [0, 507.5, 159.5], [0, 0, 1]])
    g = box.geometry(K).astype(np.float64)
    t = np.array([0.21, -0.53, 4.83])
    tgt = translation_targets(t, g, 4.0)
    u, v = K[0, 0] * t[0] / t[2] + K[0, 2], K[1, 1] * t[1] / t[2] + K[1, 2]
    assert np.allclose(tgt, [(u - box.u) / box.side, (v - box.v) / box.side, math.log(4.83 / 4.0)])
    assert np.allclose(lift_translation(tgt, g, 4.0), t)
    tt = lift_translation(torch.tensor(tgt)[None], torch.tensor(g)[None], 4.0)
    assert torch.allclose(tt, torch.tensor(t)[None])
    assert torch.allclose(translation_targets(tt, torch.tensor(g)[None], 4.0), torch.tensor(tgt)[None])


# ---------------------------------------------------------------------------------------------
# symmetry and losses


def _member(m, group):
    return bool(((group - m).abs().amax(dim=(1, 2)) < 1e-9).any())


def test_symmetry_sets():
    sets = all_sets()
    assert [len(s) for s in sets] == [2, 12, 12, 2, 1, 12, 2, 24, 2]
    for s in sets:
        eye = torch.eye(3, dtype=torch.float64)
        assert torch.allclose(s[0], eye)
        assert torch.allclose(s.transpose(1, 2) @ s, eye.expand_as(s), atol=1e-12)
        assert torch.allclose(torch.linalg.det(s), torch.ones(len(s), dtype=torch.float64))
        for a in s:  # a group: closed under composition
            for b in s:
                assert _member(a @ b, s)
    knob = sets[7]
    assert sum(bool(m[2, 2] < -0.99) for m in knob) == 12  # half send z to -z
    assert torch.allclose(sets[3][1], torch.diag(torch.tensor([-1.0, 1.0, -1.0], dtype=torch.float64)))
    assert padded_sets().shape == (9, 24, 3, 3)


def test_symmetric_rotation_loss_and_error():
    R_gt = random_rotations(9, seed=1)
    for c, s in enumerate(all_sets()):
        cls = torch.full((len(s),), c, dtype=torch.long)
        pred = R_gt[c:c + 1] @ s
        assert float(pl.symmetric_rotation_loss(pred, R_gt[c:c + 1].expand_as(pred), cls)) < 1e-12
        assert float(symmetric_geodesic(pred, R_gt[c:c + 1].expand_as(pred), cls).max()) < 1e-6
    other = random_rotations(9, seed=2)
    cls = torch.arange(9)
    per = [float(pl.symmetric_rotation_loss(other[i:i + 1], R_gt[i:i + 1], cls[i:i + 1])) for i in range(9)]
    assert min(per) > 1e-3
    # 10 degrees about x: angle error 10 degrees for every class (no set element comes closer)
    a = math.radians(10)
    rx = torch.tensor([[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]], dtype=torch.float64)
    err = symmetric_geodesic(R_gt @ rx, R_gt, cls)
    assert torch.allclose(err, torch.full((9,), a, dtype=torch.float64), atol=1e-7)


def test_edge_aware_depth_loss_on_a_plane():
    c = (torch.arange(4, dtype=torch.float64) + 0.5) / 4
    yy, xx = torch.meshgrid(c, c, indexing="ij")
    kp = torch.stack([xx.reshape(-1), yy.reshape(-1)], -1)[None]  # 4x4 grid
    z = 4.0 + 0.3 * kp[..., 0] - 0.2 * kp[..., 1]  # a plane: slopes 0.3, -0.2
    g = pl.keypoint_depth_gradient(z, kp)
    assert torch.allclose(g, torch.tensor([0.3, -0.2], dtype=torch.float64).expand_as(g), rtol=2e-3)
    flat = torch.zeros(1, 1, 16, 16, dtype=torch.float64)
    assert float(pl.edge_aware_depth_loss(z, kp, flat, alpha=10.0)) == pytest.approx(0.5, rel=2e-3)
    edges = torch.ones(1, 1, 16, 16, dtype=torch.float64)
    assert float(pl.edge_aware_depth_loss(z, kp, edges, alpha=10.0)) == pytest.approx(0.5 * math.exp(-10), rel=2e-3)
    assert float(pl.edge_aware_depth_loss(torch.full_like(z, 3.0), kp, flat, alpha=10.0)) == pytest.approx(0.0, abs=1e-12)


def test_uncertainty_nll():
    e = torch.tensor([2.0, 0.5])
    s = torch.log(torch.tensor([4.0, 1.0])).requires_grad_()
    nll = pl.uncertainty_nll(s, e)
    assert float(nll) == pytest.approx(0.25 * ((1 + math.log(4)) + (0.25 + 0.0)))
    nll.backward()
    # d/ds 1/2 (e^2 e^-s + s) = 1/2 (1 - e^2 / sigma^2): zero where sigma = e
    assert s.grad[0] == pytest.approx(0.0, abs=1e-7) and s.grad[1] == pytest.approx(0.5 * 0.75 / 2)


def test_gradient_map_range():
    img = np.zeros((20, 20, 3), np.float32)
    img[:, 10:] = 1.0
    g = pl.gradient_map(img)
    assert g.shape == (20, 20) and g.max() == pytest.approx(1.0, abs=1e-5) and g.min() == 0.0
    assert g[5, 2] == 0.0 and g[5, 9] > 0.9


# ---------------------------------------------------------------------------------------------
# the stage on the fixture split


@pytest.fixture(scope="module")
def stage_and_data():
    cfg = config.preset("edge")
    cfg["train"]["seed"] = 3
    stage = PoseStage(cfg)
    return stage, stage.dataset(FIXTURE, train=True), stage.dataset(FIXTURE, train=False)


def test_dataset_items(stage_and_data):
    _, train, ev = stage_and_data
    assert len(train) > 0 and len(train) == len(ev)
    it = train[0]
    assert it["crop"].shape == (3, 112, 112) and it["gradient"].shape == (1, 112, 112)
    assert it["geometry"].shape == (4,) and it["K"].shape == (3, 3) and it["R"].shape == (3, 3)
    assert it["t"].shape == (3,) and it["trans_target"].shape == (3,) and it["cls"].dtype == torch.long
    assert float(it["gradient"].min()) >= 0 and float(it["gradient"].max()) <= 1
    # the targets lift back to the ground truth through the (jittered) crop
    t = lift_translation(it["trans_target"].double(), it["geometry"].double(), 4.0)
    assert torch.allclose(t, it["t"].double(), atol=1e-5)
    assert min(ev.windows.a["pixels"]) >= ev.cfg["min_pixels"]


def test_window_crop_equals_full_image_crop(stage_and_data):
    _, _, ev = stage_and_data
    w = ev.windows
    i = int(np.argmax(w.a["pixels"]))
    view = dd.read_view(FIXTURE, w.names[w.a["view"][i]], depth=False)
    part = next(p for p in view.parts if np.allclose(p.pose_camera.t, w.a["t"][i]))
    mask = view.instance == part.instance_id
    full, _ = crop_part(view.rgb, mask, mask_box(mask, ev.cfg["crop_context"]), 112, ev.cfg["outside_mask_gain"])
    assert np.array_equal(full, ev[i]["crop"].numpy())


def test_two_training_steps(stage_and_data):
    stage, train, _ = stage_and_data
    torch.manual_seed(0)
    model = stage.build_model()
    opt = torch.optim.AdamW(model.parameters(), lr=1e-3)
    before = [p.detach().clone() for p in model.parameters()]
    for step in range(2):
        batch = stage.collate([train[(4 * step + k) % len(train)] for k in range(4)])
        terms = stage.losses(model, batch)
        assert {"rot", "trans", "kp_grad", "kp_spread", "geometry", "smooth", "edge", "uncertainty"} <= set(terms)
        loss = sum(terms.values())
        assert torch.isfinite(loss)
        opt.zero_grad()
        loss.backward()
        opt.step()
    changed = [not torch.equal(a, p) for a, p in zip(before, model.parameters())]
    assert sum(changed) > 0.9 * len(changed)


def test_estimate_poses_on_a_fixture_view(stage_and_data):
    stage, _, _ = stage_and_data
    model = stage.build_model()
    name = dd.list_views(FIXTURE)[0]
    view = dd.read_view(FIXTURE, name, depth=False)
    parts = [p for p in view.parts if (view.instance == p.instance_id).any()]
    masks = [view.instance == p.instance_id for p in parts]
    res = estimate_poses(model, view.rgb, view.meta.K, masks, [p.cls for p in parts], stage.cfg)
    assert len(res) == len(parts)
    for r, m in zip(res, masks):
        assert np.allclose(r["R"].T @ r["R"], np.eye(3), atol=1e-5) and np.linalg.det(r["R"]) == pytest.approx(1, abs=1e-5)
        assert np.all(np.isfinite(r["t"])) and r["t"][2] > 0
        assert r["sigma_rot_deg"] > 0 and r["sigma_t_m"] > 0
        assert r["keypoints_px"].shape == (16, 2) and r["keypoint_depth"].shape == (16,)
        ys, xs = np.nonzero(m)  # keypoints lie in the crop around the part
        assert np.all(np.abs(r["keypoints_px"] - [xs.mean(), ys.mean()]) < 2 * mask_box(m, 1.3).side)
    with pytest.raises(ValueError):
        estimate_poses(model, view.rgb, view.meta.K, [np.zeros_like(masks[0])], [0], stage.cfg)
