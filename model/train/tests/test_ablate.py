"""dfgap.ablate's tables: every row of the paper's layout, one not yet scored marked as such."""

import json

from dfgap import ablate


def result(ap50, rot):
    return {"groups": {"seen": {"ap": ap50 / 2, "ap50": ap50, "rotation_deg": rot, "translation_3d_cm": 40.0},
                       "unseen": {"ap": ap50 / 4, "ap50": ap50 / 2, "rotation_deg": 2 * rot,
                                  "translation_3d_cm": 50.0}}}


def test_seg_table_rows_and_a_missing_row():
    md = ablate.table_markdown(3, ablate.TABLES[3], {"mpm_on": result(30.0, 0)}, 600, "the edge schedule", 100)
    assert md.startswith("Trained 600 iterations of the edge schedule each; 100 evenly spaced views of "
                         "test-seen / test-unseen.")
    assert "| without MPM | not trained yet | | | |" in md
    assert "| with MPM | 15.00 | 30.00 | 7.50 | 15.00 |" in md


def test_pose_tables_and_render_from_scored_results(tmp_path):
    runs, tables = tmp_path / "runs", tmp_path / "tables"
    runs.mkdir()
    (runs / "enc_sh-100-views-result.json").write_text(json.dumps(result(0, 25.0)))
    (runs / "enc_mlp-100-views-result.json").write_text(json.dumps(result(0, 30.0)))
    rc = ablate.main(["--table", "5", "--runs", str(runs), "--tables", str(tables), "--views", "100",
                      "--stop-after", "300", "--render"])
    assert rc == 0
    md = (tables / "table5.md").read_text()
    assert "| MLP | 30.00 | 40.00 | 60.00 | 50.00 |" in md
    assert "| SH-spherical | 25.00 | 40.00 | 50.00 | 50.00 |" in md
    assert "| Cosine-XYZ | not trained yet | | | |" in md
    assert "--render" not in md and "dfgap.ablate --table 5" in md
    assert not any(runs.glob("*/checkpoint.pt"))  # --render trains nothing
