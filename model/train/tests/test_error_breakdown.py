"""dfgap.error_breakdown: the per-class shares and depth ratios on hand-made errors, and a split
whose predictions are exact but for a depth scale (all of the translation error is scale)."""

import numpy as np

from dfgap import error_breakdown as eb
from dfgap.calibration import Collected
from dfgap_dataset import evaluation as ev

from test_calibration import H, W, stripe, write_split


def test_shares_and_ratios_per_class():
    rows = eb.breakdown(Collected(cls=[0, 0, 0, 3], err_rot_deg=[5.0, 170.0, 20.0, 8.0],
                                  err_t_m=[0.1, 0.2, 0.3, 0.05], z_pred_m=[2.0, 1.0, 1.5, 0.9],
                                  z_gt_m=[1.0, 1.0, 1.0, 1.0], lateral_m=[0.0, 0.01, 0.02, 0.03]))
    by = {r["class"]: r for r in rows}
    assert set(by) == {"line_fixed_handle", "hinge_door", "all"}
    h = by["line_fixed_handle"]
    assert h["parts"] == 3 and h["rot_median"] == 20.0
    assert abs(h["rot_within_10"] - 100 / 3) < 1e-9 and abs(h["rot_beyond_150"] - 100 / 3) < 1e-9
    assert h["depth_ratio_median"] == 1.5 and abs(h["t_median_cm"] - 20.0) < 1e-9
    assert by["all"]["parts"] == 4
    assert "| hinge_door | 1 | 8.0 | 100 % | 0 % |" in eb.markdown(rows)


def test_a_depth_scale_alone_leaves_no_error_at_the_true_depth(tmp_path, capsys):
    split = str(tmp_path / "val")
    R = np.eye(3)
    parts = [(4, stripe(0), R, np.array([0.1, -0.05, 2.0])), (3, stripe(1), R, np.array([-0.2, 0.1, 3.0]))]
    write_split(split, [("Box_0_0_0", H, W, parts)])
    preds = str(tmp_path / "p.jsonl")
    out = [ev.prediction_part(c, 0.9, m, R, 1.25 * t, uncertainty={"rotation_deg": 1.0, "translation_m": 0.1})
           for c, m, R, t in parts]
    ev.write_predictions(preds, [{"name": "Box_0_0_0", "parts": out}])
    assert eb.main(["--gt", split, "--predictions", preds]) == 0
    table = capsys.readouterr().out
    row = [l for l in table.splitlines() if l.startswith("| all |")][0].split("|")
    assert row[2].strip() == "2" and row[3].strip() == "0.0"
    assert row[7].strip().startswith("1.25") and row[8].strip() == "0.0"


def test_no_matched_part_is_an_error(tmp_path, capsys):
    split = str(tmp_path / "val")
    write_split(split, [("Box_0_0_0", H, W, [(4, stripe(0), np.eye(3), np.array([0.0, 0.0, 2.0]))])])
    preds = str(tmp_path / "p.jsonl")
    ev.write_predictions(preds, [{"name": "Box_0_0_0", "parts": []}])
    assert eb.main(["--gt", split, "--predictions", preds]) == 2
    assert "no matched part" in capsys.readouterr().err
