import csv
import os
from types import SimpleNamespace

import numpy as np
import pytest
import torch

from dfgap import config, train
from dfgap.seg_data import MPM_STRIDE, SegmentationDataset, segmentation_targets
from dfgap.seg_net import SegmentationNet, paste_masks
from dfgap.seg_stage import SegStage, pixel_label_distribution

FIXTURE = os.path.join(os.path.dirname(__file__), "..", "..", "..", "tests", "fixtures", "tiny")


def part(instance_id, cls):
    return SimpleNamespace(instance_id=instance_id, cls=cls)


def test_targets_by_hand():
    inst = np.full((8, 8), -1, np.int32)
    inst[0:2, 0:4] = 5  # 8 pixels, class 3
    inst[4:8, 4:8] = 9  # 16 pixels, class 0
    inst[6, 0] = -2  # object body: background for eq 7
    t = segmentation_targets(inst, [part(5, 3), part(7, 1), part(9, 0)], components=1)
    assert t["boxes"].tolist() == [[0, 0, 4, 2], [4, 4, 8, 8]]  # the invisible part 7 is dropped
    assert t["labels"].tolist() == [4, 1]
    assert t["masks"].shape == (2, 8, 8) and t["masks"][0].sum() == 8
    assert np.allclose(t["centers"][0], [2.0 / 8, 1.0 / 8])  # mean pixel centre (1.5, 0.5) + 0.5
    assert t["valid"].tolist() == [1.0] and t["pi_gt"].tolist() == [1.0]
    full = np.full((8, 8), 1, np.int64)  # K = 1: background label is 1
    full[0:2, 0:4] = 0
    full[4:8, 4:8] = -1  # a part beyond K: ignored
    assert np.array_equal(t["pixel_label"], full[MPM_STRIDE // 2::MPM_STRIDE, MPM_STRIDE // 2::MPM_STRIDE])


def test_pixel_label_distribution_sums_to_one():
    mix = torch.randn(2, 5, 4, 4) * 1000  # log densities far below float32's smallest normal
    bg = torch.rand(2, 1, 4, 4)
    p = pixel_label_distribution(mix, bg)
    assert torch.isfinite(p).all()
    assert p.shape == (2, 6, 4, 4)
    assert torch.allclose(p.sum(1), torch.ones(2, 4, 4), atol=1e-6)


def test_network_shapes_and_input_check():
    cfg = config.preset("edge")["seg"]
    net = SegmentationNet(cfg).eval()
    with torch.no_grad():
        dets, feats = net(torch.rand(1, 3, 256, 256))
    assert feats["p2"].shape == (1, cfg["fpn_channels"], 64, 64)
    assert feats["p5"].shape[-1] == 8
    assert feats["mpm_mixture"].shape == (1, cfg["components"], 64, 64)
    d = dets[0]
    assert set(d) >= {"boxes", "labels", "scores", "masks"}
    boxes, masks = paste_masks(d, 256, 320, 320)
    assert masks.shape == (len(d["boxes"]), 320, 320)
    with pytest.raises(ValueError, match="expects"):
        net(torch.rand(1, 3, 224, 224))


def test_mpm_off_trains_without_mixture_terms():
    cfg = config.preset("edge")
    cfg["seg"]["mpm"] = False
    stage = SegStage(cfg)
    model = stage.build_model().train()
    ds = stage.dataset(os.path.join(FIXTURE, "train"), train=True)
    terms = stage.losses(model, stage.collate([ds[0], ds[1]]))
    assert not any(k.startswith("mpm") for k in terms)
    assert "loss_mask" in terms and all(torch.isfinite(v) for v in terms.values())


def test_dataset_item():
    ds = SegmentationDataset(os.path.join(FIXTURE, "val"), 256, 32, train=False)
    image, target, mpm, name = ds[0]
    assert image.shape == (3, 256, 256) and 0 <= image.min() and image.max() <= 1
    assert target["masks"].shape[1:] == (256, 256) and len(target["labels"]) == len(target["boxes"])
    assert mpm["pixel_label"].shape == (64, 64)


def read_log(run):
    with open(os.path.join(run, "log.csv")) as f:
        return list(csv.DictReader(f))


def test_train_two_iterations_then_resume(tmp_path):
    """The edge config trains on the fixture; a second call resumes where the first stopped."""
    run = str(tmp_path / "run")
    args = ["--stage", "seg", "--config", "edge", "--train", os.path.join(FIXTURE, "train"), "--out", run,
            "--quiet", "--set", "train.log_every=1", "--set", "train.workers=0", "--set", "train.batch=2"]
    assert train.main(args + ["--iterations", "2"]) == 0
    first = torch.load(os.path.join(run, "checkpoint.pt"))
    assert first["iteration"] == 2 and first["stage"] == "seg"
    rows = read_log(run)
    assert [r["iteration"] for r in rows] == ["1", "2"]
    assert all(np.isfinite(float(r["loss"])) for r in rows)
    assert train.main(args + ["--iterations", "5", "--stop-after", "3", "--snapshot-at", "3"]) == 0
    second = torch.load(os.path.join(run, "checkpoint.pt"))
    assert second["iteration"] == 3
    assert torch.load(os.path.join(run, "checkpoint-3.pt"))["iteration"] == 3
    assert second["config"]["train"]["iterations"] == 5  # the schedule, not the stopping point
    assert [r["iteration"] for r in read_log(run)] == ["1", "2", "3"]
    changed = [k for k, v in first["model"].items()
               if v.dtype.is_floating_point and not torch.equal(v, second["model"][k])]
    assert changed


def test_train_rejects_bad_input(tmp_path, capsys):
    base = ["--stage", "seg", "--train", os.path.join(FIXTURE, "train"), "--out", str(tmp_path / "r")]
    assert train.main(base + ["--set", "seg.no_such_key=1"]) == 2
    assert "no setting seg.no_such_key" in capsys.readouterr().err
    assert train.main(base + ["--set", "seg.mpm=3"]) == 2
    assert train.main(base[:3] + [str(tmp_path), "--out", str(tmp_path / "r2")]) == 2
    assert "index.txt" in capsys.readouterr().err
    bad = tmp_path / "bad"
    bad.mkdir()
    torch.save({"format": "something-else"}, bad / "checkpoint.pt")
    assert train.main(base[:5] + [str(bad)]) == 2
    assert "not a DFGAP checkpoint" in capsys.readouterr().err
