"""dfgap.calibration on synthetic splits whose answer is known: a calibrated Gaussian pose
predictor, one overconfident by 2x, calibrated and miscalibrated detection confidences; the
evaluator's matching on hand-made cases and on the fixture split; malformed inputs."""

import json
import math
import os

import cv2
import numpy as np
import pytest

from dfgap import calibration as cal
from dfgap.calibration import dd
from dfgap_dataset import evaluation as ev

FIXTURE_VAL = os.path.join(os.path.dirname(__file__), "..", "..", "..", "tests", "fixtures", "tiny", "val")

# Synthetic split: 20 x 16 images, eight 2-row stripe parts (rows 0-15), rows 16-19 background.
H, W, STRIPES, N_VIEWS = 20, 16, 8, 150
# classes whose symmetry does not matter for errors below 90 deg (no 30-degree z steps)
STRIPE_CLASSES = [4, 3, 0, 8, 6, 4, 3, 0]


def rot(axis, deg):
    v = np.asarray(axis, float)
    v = v / np.linalg.norm(v) * math.radians(deg)
    return cv2.Rodrigues(v)[0]


def random_rotation(rng):
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


def write_split(root, views):
    """views: [(name, h, w, [(cls, mask, R, t), ...])] in the documented layout."""
    for sub in ("metafile", "bbox", "segmentation"):
        os.makedirs(os.path.join(root, sub), exist_ok=True)
    with open(os.path.join(root, "index.txt"), "w") as f:
        f.write("".join(v[0] + "\n" for v in views))
    for name, h, w, parts in views:
        meta = {"width": w, "height": h, "camera_intrinsic": [50.0, 0, w / 2, 0, 50.0, h / 2, 0, 0, 1],
                "world2camera_rotation": np.eye(3).reshape(-1).tolist(), "camera2world_translation": [0, 0, 0],
                "category": "Box"}
        with open(os.path.join(root, "metafile", name + ".json"), "w") as f:
            json.dump(meta, f)
        inst = np.full((h, w), -1, np.int32)
        sem = np.full((h, w), -1, np.int32)
        boxes = {}
        for i, (c, mask, R, t) in enumerate(parts):
            inst[mask] = i
            sem[mask] = c
            S = [0.1, 0.05, 0.02]
            boxes[f"link_{i}"] = {"category_id": int(c), "instance_id": i,
                                  "bbox": dd.canonical_corners(S).tolist(),
                                  "pose_RTS_param": {"R": np.eye(3).tolist(), "T": list(map(float, t)), "S": S},
                                  "pose_camera": {"R": np.asarray(R).tolist(), "t": list(map(float, t))}}
        with open(os.path.join(root, "bbox", name + ".json"), "w") as f:
            json.dump({"bbox_pose_dict": boxes}, f)
        np.savez(os.path.join(root, "segmentation", name + ".npz"), semantic_segmentation=sem,
                 instance_segmentation=inst)


def stripe(k):
    m = np.zeros((H, W), bool)
    m[2 * k:2 * k + 2] = True
    return m


@pytest.fixture(scope="module")
def synth(tmp_path_factory):
    """(split dir, [[(cls, mask, R_gt, t_gt)] per view])."""
    rng = np.random.default_rng(7)
    root = str(tmp_path_factory.mktemp("synth") / "val")
    views = []
    for v in range(N_VIEWS):
        parts = [(STRIPE_CLASSES[k], stripe(k), random_rotation(rng), rng.uniform([-0.5, -0.5, 2], [0.5, 0.5, 5]))
                 for k in range(STRIPES)]
        views.append((f"Box_{v}_0_0", H, W, parts))
    write_split(root, views)
    return root, [v[3] for v in views]


def perturbed(rng, R, t, s_rot_deg, s_t_m):
    """A pose whose rotation and translation errors are isotropic 3-D Gaussians with RMS s."""
    w = rng.normal(size=3) * math.radians(s_rot_deg) / math.sqrt(3)
    d = rng.normal(size=3) * s_t_m / math.sqrt(3)
    return R @ cv2.Rodrigues(w)[0], t + d


def pose_predictions(path, gt_views, seed, report_factor=1.0, conf=False):
    """Every GT part, perturbed by its drawn sigmas; sigmas reported x report_factor. With conf,
    each detection is a TP with probability c (its mixture_confidence); otherwise an FP mask in
    the background rows; score = sigmoid(3 logit c), overconfident."""
    rng = np.random.default_rng(seed)
    views = []
    for v, parts in enumerate(gt_views):
        out = []
        for k, (c, mask, R, t) in enumerate(parts):
            s_rot = math.exp(rng.uniform(math.log(0.5), math.log(8.0)))
            s_t = math.exp(rng.uniform(math.log(0.005), math.log(0.1)))
            Rp, tp = perturbed(rng, R, t, s_rot, s_t)
            unc = {"rotation_deg": s_rot * report_factor, "translation_m": s_t * report_factor}
            score = float(rng.uniform(0.5, 1.0))
            m = mask
            if conf:
                p = float(rng.uniform(0.02, 0.98))
                unc["mixture_confidence"] = p
                score = 1.0 / (1.0 + math.exp(-3.0 * math.log(p / (1 - p))))
                if rng.uniform() >= p:  # a false positive: a blob in the background rows
                    m = np.zeros((H, W), bool)
                    x = int(rng.integers(0, W - 3))
                    m[16:19, x:x + 3] = True
            out.append(ev.prediction_part(c, score, m, Rp, tp, uncertainty=unc))
        views.append({"name": f"Box_{v}_0_0", "parts": out})
    ev.write_predictions(path, views)


def run_cli(*args):
    return cal.main([str(a) for a in args])


def load(out, name):
    with open(os.path.join(out, name)) as f:
        return json.load(f)


def test_expected_coverage_constants():
    assert cal.expected_within(1.0)["one_d"] == pytest.approx(0.6827, abs=1e-4)
    assert cal.expected_within(2.0)["one_d"] == pytest.approx(0.9545, abs=1e-4)
    assert cal.expected_within(1.0)["isotropic_3d"] == pytest.approx(0.6084, abs=1e-4)
    assert cal.expected_within(2.0)["isotropic_3d"] == pytest.approx(0.9926, abs=1e-4)
    # the 3-D reference by sampling: |N(0, I/3)| <= k
    z = np.linalg.norm(np.random.default_rng(0).normal(size=(200000, 3)) / math.sqrt(3), axis=1)
    assert np.mean(z <= 1) == pytest.approx(0.6084, abs=0.005)


def test_calibrated_gaussian_predictor(synth, tmp_path):
    split, gt = synth
    preds = tmp_path / "preds.jsonl"
    pose_predictions(preds, gt, seed=1)
    out = tmp_path / "out"
    assert run_cli("--gt", split, "--predictions", preds, "--out", out, "--fit") == 0
    c = load(out, "calibration.json")
    assert c["rotation_scale"] == pytest.approx(1.0, abs=0.05)
    assert c["translation_scale"] == pytest.approx(1.0, abs=0.05)
    assert c["parts"] == N_VIEWS * STRIPES and c["fitted_on"] == "val"
    r = load(out, "calibration_report.json")
    assert r["counts"]["pose_pairs"] == N_VIEWS * STRIPES
    assert r["counts"]["true_positives"] == N_VIEWS * STRIPES
    for key in ("rotation", "translation"):
        raw = r[key]["raw"]
        assert len(raw["bins"]) == 10 and all(b["n"] == 120 for b in raw["bins"])
        for b in raw["bins"]:  # along the diagonal
            assert b["observed_rms"] / b["predicted_rms"] == pytest.approx(1.0, abs=0.2)
        assert raw["ence"] < 0.12
        assert raw["within_1sigma"] == pytest.approx(0.608, abs=0.05)
        assert raw["within_2sigma"] == pytest.approx(0.993, abs=0.02)
        rej = r[key]["rejection"]
        # refusing by sigma helps (sigma spans 16x), the oracle helps more
        assert rej["mean_error"][0] == pytest.approx(rej["random_mean_error"])
        assert rej["oracle_mean_error"][3] < rej["mean_error"][3] < 0.8 * rej["mean_error"][0]
    for name in ("reliability_rotation.png", "reliability_translation.png", "reliability_confidence.png",
                 "rejection.png"):
        img = cv2.imread(str(out / name))
        assert img is not None and img.shape == (480, 640, 3) and img.min() < 100
    md = (out / "calibration.md").read_text()
    assert "### Rotation (deg)" in md and "### Translation 3D (cm)" in md and "### Detection confidence" in md


def test_overconfident_predictor_fit_then_apply(synth, tmp_path):
    split, gt = synth
    val_preds, test_preds = tmp_path / "val.jsonl", tmp_path / "test.jsonl"
    pose_predictions(val_preds, gt, seed=2, report_factor=0.5)
    pose_predictions(test_preds, gt, seed=3, report_factor=0.5)
    fit_out, apply_out = tmp_path / "fit", tmp_path / "apply"
    assert run_cli("--gt", split, "--predictions", val_preds, "--out", fit_out, "--fit") == 0
    c = load(fit_out, "calibration.json")
    assert c["rotation_scale"] == pytest.approx(2.0, rel=0.05)
    assert c["translation_scale"] == pytest.approx(2.0, rel=0.05)
    assert run_cli("--gt", split, "--predictions", test_preds, "--out", apply_out,
                   "--apply", fit_out / "calibration.json") == 0
    r = load(apply_out, "calibration_report.json")
    assert r["inputs"]["mode"] == "apply" and r["inputs"]["fitted_on"] == "val"
    for key in ("rotation", "translation"):
        raw, calib = r[key]["raw"], r[key]["calibrated"]
        assert raw["rms_z"] == pytest.approx(2.0, rel=0.06)
        assert raw["within_1sigma"] < 0.3 and raw["ence"] > 0.8
        for b in raw["bins"]:  # observed about twice the predicted
            assert b["observed_rms"] / b["predicted_rms"] == pytest.approx(2.0, rel=0.2)
        assert calib["scale"] == c[f"{key}_scale"]
        assert calib["rms_z"] == pytest.approx(1.0, abs=0.06) and calib["ence"] < 0.15
        assert calib["within_1sigma"] == pytest.approx(0.608, abs=0.05)
        assert calib["nll"] < raw["nll"]
    # thresholds in the table: calibrated = scale x raw
    md = (apply_out / "calibration.md").read_text()
    assert "applied" in md and "refuse if sigma_rot" in md


def test_confidence_calibration(synth, tmp_path):
    split, gt = synth
    preds = tmp_path / "preds.jsonl"
    pose_predictions(preds, gt, seed=4, conf=True)
    out = tmp_path / "out"
    assert run_cli("--gt", split, "--predictions", preds, "--out", out, "--fit") == 0
    r = load(out, "calibration_report.json")
    conf = r["confidence"]
    n = N_VIEWS * STRIPES
    assert r["counts"]["detections"] == n
    assert 0.4 * n < r["counts"]["true_positives"] < 0.6 * n
    assert r["counts"]["pose_pairs"] == r["counts"]["true_positives"]
    mix, score = conf["mixture_confidence"], conf["score"]
    assert mix["raw"]["ece"] < 0.05  # TP probability = confidence
    assert score["raw"]["ece"] > 0.09  # sigmoid(3 logit p): overconfident
    assert score["calibrated"]["ece"] < 0.05 < score["raw"]["ece"]
    assert score["calibrated"]["nll"] < score["raw"]["nll"]
    c = load(out, "calibration.json")["confidence"]
    assert c["score"]["a"] == pytest.approx(1 / 3, abs=0.08) and abs(c["score"]["b"]) < 0.25
    assert c["mixture_confidence"]["a"] == pytest.approx(1.0, abs=0.25)
    assert "product" in c and conf["product"]["raw"]["n"] == n
    # the most confident detections are mostly true positives
    rej = mix["rejection"]
    assert rej[-1]["precision"] > rej[0]["precision"] + 0.3


def test_platt_and_ece_direct():
    rng = np.random.default_rng(5)
    p = rng.uniform(0.01, 0.99, 20000)
    y = rng.uniform(size=p.size) < p
    z = np.log(p / (1 - p))
    a, b = cal.platt_fit(1 / (1 + np.exp(-(2.0 * z - 1.0))), y)  # confidence = sigmoid(2 logit p - 1)
    assert a == pytest.approx(0.5, abs=0.03) and b == pytest.approx(0.5, abs=0.06)
    assert cal.confidence_reliability(p, y, 10)["ece"] < 0.02
    # separable labels stay finite (the prior)
    a, b = cal.platt_fit(np.array([0.2, 0.3, 0.7, 0.8]), np.array([0, 0, 1, 1], bool))
    assert math.isfinite(a) and a > 1


def test_greedy_match_rules():
    iou = np.array([[0.9, 0.55, 0.0], [0.6, 0.7, 0.0], [0.0, 0.0, 0.45]])
    # pred 1 goes first (higher score) and takes part 1 (its best); pred 0 then part 0; 0.45 < 0.5
    assert cal.greedy_match([0, 0, 1], [0.8, 0.9, 0.7], [0, 0, 1], iou) == [0, 1, -1]
    # greedy, not optimal: the first takes part 0, the second is left with 0.3
    assert cal.greedy_match([0, 0], [0.9, 0.8], [0, 0], np.array([[0.8, 0.6], [0.7, 0.3]])) == [0, -1]
    # class must agree; IoU exactly 0.5 is a TP; equal scores keep the file order
    assert cal.greedy_match([1], [0.9], [0], np.array([[1.0]])) == [-1]
    assert cal.greedy_match([0], [0.9], [0], np.array([[0.5]])) == [0]
    assert cal.greedy_match([0, 0], [0.5, 0.5], [0], np.array([[0.6], [0.9]])) == [0, -1]
    # equal IoUs: the first part in instance order
    assert cal.greedy_match([0], [0.5], [0, 0], np.array([[0.7, 0.7]])) == [0]


def test_rotation_error_symmetries():
    R = random_rotation(np.random.default_rng(0))
    flip_z = rot([0, 0, 1], 180)
    assert cal.rotation_error_deg(R @ flip_z, R, 0) == pytest.approx(0.0, abs=1e-9)  # line_fixed_handle
    assert cal.rotation_error_deg(R @ flip_z, R, 4) == pytest.approx(180.0, abs=1e-9)  # slider_drawer
    assert cal.rotation_error_deg(R @ rot([0, 1, 0], 180), R, 3) == pytest.approx(0.0, abs=1e-9)  # hinge_door
    assert cal.rotation_error_deg(R @ rot([1, 0, 0], 10), R, 4) == pytest.approx(10.0, abs=1e-9)
    assert cal.rotation_error_deg(R @ rot([0, 0, 1], 40), R, 1) == pytest.approx(10.0, abs=1e-9)  # 30-deg steps
    assert cal.rotation_error_deg(R, R, 7) == 0.0


def test_matching_hand_made_split(tmp_path):
    """One 10x10 view: a hinge_door (rows 0-4) and a slider_drawer (rows 5-9)."""
    door, drawer = np.zeros((10, 10), bool), np.zeros((10, 10), bool)
    door[:5], drawer[5:] = True, True
    R0, t0 = rot([1, 2, 3], 50), np.array([0.1, 0.2, 3.0])
    split = str(tmp_path / "split")
    write_split(split, [("Box_1_0_0", 10, 10, [(3, door, R0, t0), (4, drawer, np.eye(3), np.array([0, 0, 2.0]))])])
    part_of_door = np.zeros((10, 10), bool)
    part_of_door[:3] = True  # IoU 30/50 = 0.6
    sliver = np.zeros((10, 10), bool)
    sliver[:2] = True  # IoU 20/50 = 0.4
    unc = {"rotation_deg": 5.0, "translation_m": 0.02, "mixture_confidence": 0.7}
    parts = [ev.prediction_part("hinge_door", 0.6, part_of_door, R0 @ rot([1, 0, 0], 10), t0 + [0.03, 0, 0.04], unc),
             ev.prediction_part("hinge_door", 0.9, sliver, R0, t0, unc),  # first, but IoU 0.4: FP, takes nothing
             ev.prediction_part("hinge_lid", 0.8, drawer, np.eye(3), [0, 0, 2.0], unc)]  # wrong class: FP
    preds = tmp_path / "p.jsonl"
    ev.write_predictions(preds, [{"name": "Box_1_0_0", "parts": parts}])
    col = cal.collect([split], str(preds))
    assert col.gt_parts == 2 and col.det_tp == [True, False, False]
    assert col.det_iou == pytest.approx([0.6, 0.4, 0.0])
    assert col.err_rot_deg == pytest.approx([10.0]) and col.err_t_m == pytest.approx([0.05])
    assert col.sig_rot_deg == [5.0] and col.sig_t_m == [0.02]
    assert run_cli("--gt", split, "--predictions", preds, "--out", tmp_path / "o") == 0
    r = load(tmp_path / "o", "calibration_report.json")
    assert r["counts"] == {"views": 1, "gt_parts": 2, "detections": 3, "true_positives": 1, "pose_pairs": 1,
                           "true_positives_without_pose": 0}
    assert r["rotation"]["calibrated"] is None and r["inputs"]["mode"] == "raw"


def test_fixture_split_matches_evaluator(tmp_path):
    """GT of the fixture val split with known rotation / translation offsets; the errors are the
    offsets, and agree with dfgap-eval's per-class means where the evaluator is built."""
    rng = np.random.default_rng(11)
    views, expect_rot, expect_t = [], [], []
    for name in dd.list_views(FIXTURE_VAL):
        v = dd.read_view(FIXTURE_VAL, name, rgb=False, depth=False)
        parts = []
        for p in v.parts:
            m = dd.part_mask(v, p)
            if not m.any():
                continue
            theta = float(rng.uniform(2, 14))  # below 15: the 30-degree z steps of slider_button don't help
            d = rng.normal(size=3) * 0.02
            expect_rot.append(theta)
            expect_t.append(float(np.linalg.norm(d)))
            parts.append(ev.prediction_part(p.cls, 1.0, m, p.pose_camera.R @ rot([1, 0, 0], theta),
                                            p.pose_camera.t + d, {"rotation_deg": 8.0, "translation_m": 0.03}))
        views.append({"name": name, "parts": parts})
    preds = tmp_path / "p.jsonl"
    ev.write_predictions(preds, views)
    col = cal.collect([FIXTURE_VAL], str(preds))
    assert all(col.det_tp) and len(col.cls) == len(expect_rot) == 14
    assert col.err_rot_deg == pytest.approx(expect_rot, abs=1e-6)
    assert col.err_t_m == pytest.approx(expect_t, abs=1e-9)
    # --gt-masks style input (no mixture_confidence, score 1): pose calibration works, confidences n/a
    out = tmp_path / "o"
    assert run_cli("--gt", FIXTURE_VAL, "--predictions", preds, "--out", out, "--fit") == 0
    r = load(out, "calibration_report.json")
    assert r["confidence"]["mixture_confidence"]["raw"] is None
    assert "mixture_confidence" not in load(out, "calibration.json")["confidence"]
    if not ev.default_binary().is_file():
        return
    res = ev.evaluate([FIXTURE_VAL], str(preds))
    cls = np.asarray(col.cls)
    for name, c in res["groups"]["all"]["classes"].items():
        k = dd.class_from_name(name)
        if c["num_gt"] == 0:
            continue
        assert c["tp"][0] == int(np.sum(cls == k))
        assert c["pose"]["rotation_deg"]["mean"] == pytest.approx(np.mean(np.asarray(col.err_rot_deg)[cls == k]), abs=1e-6)
        assert c["pose"]["translation_3d_cm"]["mean"] == pytest.approx(
            100 * np.mean(np.asarray(col.err_t_m)[cls == k]), abs=1e-6)


def _bad(tmp_path, capsys, argv, *needles):
    out = tmp_path / "bad_out"
    assert run_cli(*argv, "--out", out) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0, err
    for n in needles:
        assert n in err, err
    assert not (out / "calibration_report.json").exists()


def test_bad_inputs(tmp_path, capsys):
    split = str(tmp_path / "split")
    m = np.zeros((10, 10), bool)
    m[:5] = True
    write_split(split, [("Box_1_0_0", 10, 10, [(3, m, np.eye(3), np.array([0, 0, 2.0]))])])
    good = {"rotation_deg": 5.0, "translation_m": 0.02}

    def preds(name, views):
        p = tmp_path / name
        ev.write_predictions(p, views)
        return p

    missing = tmp_path / "nope.jsonl"
    _bad(tmp_path, capsys, ["--gt", split, "--predictions", missing], "nope.jsonl", "missing file")
    _bad(tmp_path, capsys, ["--gt", str(tmp_path / "no_split"), "--predictions", missing], "no_split")
    p = preds("unknown.jsonl", [{"name": "Box_9_0_0", "parts": []}])
    _bad(tmp_path, capsys, ["--gt", split, "--predictions", p], "unknown.jsonl:1.name", "not in the ground truth")
    p = preds("repeat.jsonl", [{"name": "Box_1_0_0", "parts": []}] * 2)
    _bad(tmp_path, capsys, ["--gt", split, "--predictions", p], "repeat.jsonl:2.name", "repeats")
    p = preds("nounc.jsonl", [{"name": "Box_1_0_0", "parts": [
        ev.prediction_part(3, 0.9, m, np.eye(3), [0, 0, 2.0], {"translation_m": 0.02})]}])
    _bad(tmp_path, capsys, ["--gt", split, "--predictions", p], "nounc.jsonl:1: parts[0].uncertainty.rotation_deg")
    p = preds("size.jsonl", [{"name": "Box_1_0_0", "parts": [
        ev.prediction_part(3, 0.9, np.ones((8, 10), bool), np.eye(3), [0, 0, 2.0], good)]}])
    _bad(tmp_path, capsys, ["--gt", split, "--predictions", p], "size.jsonl:1: parts[0].mask.size", "[10, 10]")
    p = preds("mixed.jsonl", [{"name": "Box_1_0_0", "parts": [
        ev.prediction_part(3, 0.9, m, np.eye(3), [0, 0, 2.0], {**good, "mixture_confidence": 0.5}),
        ev.prediction_part(4, 0.8, m, np.eye(3), [0, 0, 2.0], good)]}])
    _bad(tmp_path, capsys, ["--gt", split, "--predictions", p], "mixed.jsonl:1: parts[1].uncertainty.mixture_confidence")
    p = tmp_path / "json.jsonl"
    p.write_text('{"name": "Box_1_0_0", "parts": []}\n{"name": oops}\n')
    _bad(tmp_path, capsys, ["--gt", split, "--predictions", p], "json.jsonl:2", "not valid JSON")
    p = tmp_path / "rle.jsonl"
    p.write_text(json.dumps({"name": "Box_1_0_0", "parts": [{"class": "hinge_door", "score": 1,
                                                             "mask": {"size": [10, 10], "counts": [50, 49]}}]}))
    _bad(tmp_path, capsys, ["--gt", split, "--predictions", p], "rle.jsonl:1: parts[0].mask.counts", "sum to 99")
    ok = preds("ok.jsonl", [{"name": "Box_1_0_0", "parts": [ev.prediction_part(3, 0.9, m, np.eye(3), [0, 0, 2.0], good)]}])
    _bad(tmp_path, capsys, ["--gt", split, "--predictions", ok, "--apply", tmp_path / "nocal.json"],
         "nocal.json", "missing file")
    bad_cal = tmp_path / "cal.json"
    bad_cal.write_text(json.dumps({"translation_scale": 1.0}))
    _bad(tmp_path, capsys, ["--gt", split, "--predictions", ok, "--apply", bad_cal], "cal.json", "rotation_scale")
    # no pose at all: nothing to fit
    p = preds("nopose.jsonl", [{"name": "Box_1_0_0", "parts": [ev.prediction_part(3, 0.9, m)]}])
    _bad(tmp_path, capsys, ["--gt", split, "--predictions", p, "--fit"], "R and t")
    # the same file without --fit is fine: a segmentation-only report
    assert run_cli("--gt", split, "--predictions", p, "--out", tmp_path / "segonly") == 0
    assert load(tmp_path / "segonly", "calibration_report.json")["rotation"] is None
