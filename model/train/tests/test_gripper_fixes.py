"""The switches of the gripper preset (config.PRESETS["gripper"]) and the committable run state."""

import os

import cv2
import numpy as np
import pytest
import torch

from dfgap import balance, config, pose_losses, runstate, train
from dfgap.crop import CropBox, crop_part, mask_box
from dfgap.pose_data import PartWindows, PosePartDataset
from dfgap.seg_data import SegmentationDataset, random_crop
from dfgap.seg_net import SegmentationNet

FIXTURE = os.path.join(os.path.dirname(__file__), "..", "..", "..", "tests", "fixtures", "tiny")


def test_part_weights_give_every_class_the_same_share_at_power_one():
    classes = [2] * 60 + [0] * 30 + [5] * 10
    w = balance.part_weights(classes, 1.0)
    shares = balance.class_shares(w, [[c] for c in classes])
    for c in (0, 2, 5):
        assert shares[c] == pytest.approx(1 / 3)
    plain = balance.class_shares(balance.part_weights(classes, 0.0), [[c] for c in classes])
    assert plain[2] == pytest.approx(0.6)


def test_view_weights_draw_views_with_a_rare_class_more_often():
    views = [[2, 2]] * 8 + [[2, 5]] * 2
    w = balance.view_weights(views, 1.0)
    assert w[9] > w[0]
    assert balance.class_shares(w, views)[5] > balance.class_shares(np.ones(10), views)[5]


def test_weighted_epoch_sampler_is_seeded_and_resumes_mid_epoch():
    w = np.array([1.0, 1.0, 8.0, 0.0])
    full = list(train.EpochSampler(4, seed=3, epoch=1, weights=w))
    assert full == list(train.EpochSampler(4, seed=3, epoch=1, weights=w))
    assert list(train.EpochSampler(4, seed=3, epoch=1, start=2, weights=w)) == full[2:]
    draws = [i for e in range(200) for i in train.EpochSampler(4, seed=3, epoch=e, weights=w)]
    assert 3 not in draws  # weight 0 is never drawn
    assert draws.count(2) > 3 * draws.count(0)


def test_random_crop_keeps_the_pixel_scale():
    img = np.arange(64 * 64 * 3, dtype=np.uint8).reshape(64, 64, 3)
    inst = np.arange(64 * 64, dtype=np.int32).reshape(64, 64)
    ci, cn = random_crop(img, inst, 32, np.random.default_rng(0))
    y, x = divmod(int(cn[0, 0]), 64)
    assert np.array_equal(cn, inst[y:y + 32, x:x + 32]) and np.array_equal(ci, img[y:y + 32, x:x + 32])


def test_segmentation_trains_on_crops_with_thin_anchors():
    cfg = config.preset("gripper")["seg"]
    cfg.update(image_size=64, train_crop=32)
    ds = SegmentationDataset(os.path.join(FIXTURE, "train"), 64, cfg["components"], train=True, train_crop=32)
    image, target, _, _ = ds[0]
    assert image.shape == (3, 32, 32)
    net = SegmentationNet(cfg)
    assert net.rpn.anchor_generator.num_anchors_per_location()[0] == 2 * 5
    net.train()
    losses, _ = net(image[None], [target])
    assert all(torch.isfinite(v) for v in losses.values())
    net.eval()
    with pytest.raises(ValueError):  # inference runs at the full input size only
        net(image[None])
    with pytest.raises(ValueError):
        SegmentationDataset(os.path.join(FIXTURE, "train"), 64, 8, train=True, train_crop=48)


def test_min_crop_side_gives_small_parts_context():
    m = np.zeros((100, 100), bool)
    m[50:54, 50:54] = True
    assert mask_box(m, 1.3).side == pytest.approx(8.0)
    assert mask_box(m, 1.3, 40.0).side == pytest.approx(40.0)


def _pose_cfg(**kw):
    cfg = config.preset("gripper")["pose"]
    cfg.update(crop_cache="off", **kw)
    return cfg


def test_scaled_windows_crop_like_an_area_downscaled_view_and_carry_depth():
    """A window kept at the crop's scale gives the crop of the view downscaled by the same
    factor, and the depth crop holds the rendered depth where the part is."""
    split = os.path.join(FIXTURE, "train")
    cfg = _pose_cfg(crop_size=16, window_oversample=1.0, min_crop_side=8.0)
    w = PartWindows.build(split, cfg)
    scaled = [i for i in range(len(w)) if float(w.a["scale"][i][0]) < 0.9]
    assert scaled, "the fixture has parts larger than the crop"
    i = max(scaled, key=lambda j: w.a["box"][j][2])
    import dfgap_dataset as dd
    v = dd.read_view(split, w.names[int(w.a["view"][i])])
    u, vv, side = (float(x) for x in w.a["box"][i])
    box = CropBox(u, vv, side)
    mask_full = None
    for p in v.parts:
        mk = v.instance == p.instance_id
        if mk.sum() == w.a["pixels"][i] and abs(mask_box(mk, cfg["crop_context"], 8.0).u - u) < 1e-9:
            mask_full = mk
    assert mask_full is not None
    ds = PosePartDataset(split, cfg, train=False, windows=w)
    item = ds[i]
    f = 16 / side
    small = cv2.resize(v.rgb, None, fx=f, fy=f, interpolation=cv2.INTER_AREA)
    small_mask = cv2.resize(mask_full.astype(np.uint8), None, fx=f, fy=f, interpolation=cv2.INTER_AREA)
    ref_box = CropBox((u + 0.5) * f - 0.5, (vv + 0.5) * f - 0.5, side * f)
    ref, _ = crop_part(small, small_mask, ref_box, 16, cfg["outside_mask_gain"])
    # both are area averages at the same scale, cut at slightly different grids: close, not equal
    assert np.abs(item["crop"].numpy() - ref).mean() < 0.35
    d = item["depth"][0].numpy()
    centre = d[6:10, 6:10]
    gt = v.depth[mask_full]
    assert (centre > 0).any() and abs(float(np.median(centre[centre > 0])) - float(np.median(gt))) < 0.2 * float(np.median(gt))


def test_depth_target_loss_is_zero_at_the_truth_and_skips_void():
    target = torch.zeros(1, 1, 8, 8)
    target[0, 0, :, :4] = 2.0  # left half: a surface at 2 m; right half: no geometry
    kp = torch.tensor([[[0.2, 0.5], [0.8, 0.5]]])
    right = torch.tensor([[2.0, 99.0]])
    assert float(pose_losses.depth_target_loss(right, kp, target)) == pytest.approx(0.0, abs=1e-7)
    wrong = torch.tensor([[3.0, 2.0]], requires_grad=True)
    loss = pose_losses.depth_target_loss(wrong, kp, target)
    assert float(loss) > 0
    loss.backward()
    assert wrong.grad[0, 1] == 0 and wrong.grad[0, 0] > 0


def test_pose_trains_with_the_gripper_switches(tmp_path):
    run = str(tmp_path / "pose")
    args = ["--stage", "pose", "--config", "gripper", "--train", os.path.join(FIXTURE, "train"), "--out", run,
            "--quiet", "--set", "train.log_every=1", "--set", "train.workers=0", "--set", "train.batch=4",
            "--set", "pose.crop_cache=off", "--iterations", "2", "--autocast", "bf16"]
    assert train.main(args) == 0
    assert torch.load(os.path.join(run, "checkpoint.pt"))["config"]["train"]["autocast"] == "bf16"
    row = open(os.path.join(run, "log.csv")).read().splitlines()
    header = row[0].split(",")
    assert "depth_gt" in header
    last = [float(x) for x in row[-1].split(",")]
    assert last[header.index("depth_gt")] > 0 and np.isfinite(last[header.index("loss")])


def test_segmentation_trains_under_bf16_autocast(tmp_path):
    run = str(tmp_path / "seg")
    args = ["--stage", "seg", "--config", "gripper", "--train", os.path.join(FIXTURE, "train"), "--out", run,
            "--quiet", "--set", "train.log_every=1", "--set", "train.workers=0", "--set", "train.batch=2",
            "--iterations", "2", "--autocast", "bf16"]
    assert train.main(args) == 0
    rows = open(os.path.join(run, "log.csv")).read().splitlines()
    header = rows[0].split(",")
    assert np.isfinite(float(rows[-1].split(",")[header.index("loss")]))


def test_packed_run_state_resumes_and_never_overwrites_a_newer_run(tmp_path):
    run = str(tmp_path / "seg")
    args = ["--stage", "seg", "--config", "edge", "--train", os.path.join(FIXTURE, "train"), "--out", run,
            "--quiet", "--set", "train.log_every=1", "--set", "train.workers=0", "--set", "train.batch=2"]
    assert train.main(args + ["--iterations", "4", "--stop-after", "2"]) == 0
    packed = str(tmp_path / "seg.pt")
    info = runstate.pack(run, packed)
    full = os.path.getsize(os.path.join(run, "checkpoint.pt"))
    assert info["iteration"] == 2 and info["bytes"] < 0.6 * full
    fresh = str(tmp_path / "fresh")
    assert "restored at iteration 2" in runstate.restore(packed, fresh)
    a = torch.load(os.path.join(run, "checkpoint.pt"))
    b = torch.load(os.path.join(fresh, "checkpoint.pt"))
    for k, v in a["model"].items():
        if v.is_floating_point():
            assert torch.allclose(v, b["model"][k], rtol=1e-3, atol=1e-4), k
    for pid, s in a["optimizer"]["state"].items():
        sq, sq2 = s["exp_avg_sq"], b["optimizer"]["state"][pid]["exp_avg_sq"]
        assert ((sq > 0) <= (sq2 > 0)).all()  # bfloat16 keeps tiny second moments non-zero
    assert os.path.exists(os.path.join(fresh, "log.csv"))
    fresh_args = list(args)
    fresh_args[fresh_args.index(run)] = fresh
    assert train.main(fresh_args + ["--iterations", "4", "--stop-after", "3"]) == 0
    assert torch.load(os.path.join(fresh, "checkpoint.pt"))["iteration"] == 3
    assert "kept" in runstate.restore(packed, fresh)  # the run went further than the packed state
    assert torch.load(os.path.join(fresh, "checkpoint.pt"))["iteration"] == 3
    bad = tmp_path / "bad.pt"
    bad.write_bytes(b"not a checkpoint")
    assert runstate.main(["restore", "--packed", str(bad), "--run", str(tmp_path / "x")]) == 2


def test_side_loss_takes_the_nearer_side_and_the_logit_turns_the_pose():
    from dfgap.pose_net import PoseNet
    R = torch.eye(3)[None].repeat(2, 1, 1)
    turned = torch.diag(torch.tensor([-1.0, -1.0, 1.0]))[None].repeat(2, 1, 1)
    cls = torch.tensor([3, 4])  # a hinge door, a drawer
    logit = torch.zeros(2, requires_grad=True)
    r = pose_losses.side_resolved_rotation_loss(turned, R, cls, logit, [3])
    # the door's turned prediction costs nothing; the drawer's (not a side class) costs its error
    plain = pose_losses.symmetric_rotation_loss(turned, R, cls[1:])
    assert float(r["rot"]) == pytest.approx(float(plain) / 2)
    r["side"].backward()
    assert logit.grad[0] < 0 and logit.grad[1] == 0  # learns "turn" for the door only
    cfg = config.preset("gripper")["pose"]
    net = PoseNet(cfg).eval()
    with torch.no_grad():
        net.side_head[-1].weight.zero_()
        net.side_head[-1].bias.fill_(5.0)
        out = net(torch.zeros(2, 3, 112, 112), torch.tensor([[0.0, 0.0, 0.1, 0.1]] * 2), cls)
    assert torch.allclose(out["R"][0], out["R_raw"][0] @ turned[0], atol=1e-6)
    assert torch.allclose(out["R"][1], out["R_raw"][1])
