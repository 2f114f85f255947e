"""docs/results.md from a model file, in one command:

    /usr/bin/python3 -m dfgap.report --model model/dfgap-edge.dfgap [--data data/gapart-synth-gripper]
        [--work runs/report] [--out docs/results.md] [--threads 2] [--views N]

It runs the float pipeline (dfgap.predict) on val, test-seen and test-unseen; scores the two test
splits with dfgap-eval (the paper's Tables 1 and 2); fits the uncertainty calibration on val and
applies it to the test splits (dfgap.calibration, reliability plots); adds the ablation tables
made by dfgap.ablate when they exist; and compares the result with the issue's targets. The data
must be the benchmark the model was trained for: `dfgap-synth generate --camera gripper --out
data/gapart-synth-gripper` makes the product model's bit for bit (docs/dataset.md). --views N
scores N evenly spaced views of each split instead of all of them (dfgap.subset), for a machine
that cannot give prediction its hour.
"""

import argparse
import json
import os
import shutil
import subprocess
import sys
from typing import Dict, List

from .model_file import ModelFileError, file_sha256, read_model
from .subset import subset_split, views_suffix

HERE = os.path.dirname(os.path.abspath(__file__))
TRAIN_DIR = os.path.dirname(HERE)
REPO = os.path.abspath(os.path.join(TRAIN_DIR, "..", ".."))
EVAL = os.path.join(REPO, "build", "eval", "dfgap-eval")
TARGETS = {"seen": {"ap50": 70.0, "rotation_deg": 10.0}, "unseen": {"ap50": 40.0, "rotation_deg": 20.0}}


def sh(cmd: List[str], log: str) -> None:
    with open(log, "a") as f:
        f.write("+ " + " ".join(cmd) + "\n")
        f.flush()
        r = subprocess.run(cmd, cwd=TRAIN_DIR, stdout=f, stderr=subprocess.STDOUT)
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd[:3])} failed (exit {r.returncode}); see {log}")


def rel(path: str) -> str:
    return os.path.relpath(os.path.abspath(path), REPO)


def predictions(args, split: str, log: str, gt_masks: bool = False) -> str:
    """The full pipeline's predictions, or with gt_masks the pose stage alone on the ground-truth
    parts (its errors do not depend on what segmentation found). They are kept under the model
    file's digest: predicting the three splits takes most of the report's hour on 2 cores, so a
    second report of the same model (new ablation tables) reuses them, and another model can never
    be scored with a previous model's predictions."""
    out = os.path.join(args.predictions, f"{split}{'-gt-masks' if gt_masks else ''}.jsonl")
    if not os.path.exists(out):
        sh([sys.executable, "-m", "dfgap.predict", "--model", args.model, "--split",
            args.split[split], "--out", out, "--threads", str(args.threads)]
           + (["--gt-masks"] if gt_masks else []), log)
    return out


def score(args, preds: Dict[str, str], name: str, log: str):
    combined = os.path.join(args.work, f"{name}.jsonl")
    with open(combined, "w") as f:
        for s in ("test-seen", "test-unseen"):
            with open(preds[s]) as g:
                shutil.copyfileobj(g, f)
    result_json = os.path.join(args.work, f"{name}-result.json")
    tables_md = os.path.join(args.work, f"{name}-tables.md")
    sh([EVAL, "--gt", args.split["test-seen"], "--gt", args.split["test-unseen"],
        "--predictions", combined, "--json", result_json, "--markdown", tables_md], log)
    with open(result_json) as f:
        result = json.load(f)
    with open(tables_md) as f:
        return result, f.read().strip()


def target_rows(result: Dict) -> List[str]:
    rows = ["| Split | AP50 (%) | target | Rotation (deg) | target | Translation 3D (cm) |",
            "|---|---:|---:|---:|---:|---:|"]
    for g, t in TARGETS.items():
        r = result["groups"].get(g, {})
        ap50, rot, tr = r.get("ap50"), r.get("rotation_deg"), r.get("translation_3d_cm")

        def f(v, fmt="{:.1f}"):
            return "-" if v is None else fmt.format(v)

        ok_ap = "" if ap50 is None else (" (met)" if ap50 >= t["ap50"] else " (missed)")
        ok_rot = "" if rot is None else (" (met)" if rot <= t["rotation_deg"] else " (missed)")
        rows.append(f"| {g} | {f(ap50)}{ok_ap} | >= {t['ap50']:.0f} | {f(rot)}{ok_rot} | <= {t['rotation_deg']:.0f} | "
                    f"{f(tr)} |")
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="dfgap.report", description=__doc__.split("\n\n")[0])
    ap.add_argument("--model", required=True)
    ap.add_argument("--data", default=os.path.join(REPO, "data", "gapart-synth-gripper"))
    ap.add_argument("--work", default=os.path.join(REPO, "runs", "report"))
    ap.add_argument("--out", default=os.path.join(REPO, "docs", "results.md"))
    ap.add_argument("--ablations", default=os.path.join(REPO, "docs", "results", "ablations"),
                    help="the tables dfgap.ablate wrote")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--views", type=int, metavar="N", help="score N evenly spaced views of each split (default: all)")
    args = ap.parse_args(sys.argv[1:] if argv is None else argv)
    for k in ("model", "data", "work", "out", "ablations"):
        setattr(args, k, os.path.abspath(getattr(args, k)))
    os.makedirs(args.work, exist_ok=True)
    log = os.path.join(args.work, "report.log")
    assets = os.path.join(os.path.dirname(args.out), "results")
    os.makedirs(assets, exist_ok=True)
    try:
        with read_model(args.model) as m:
            meta, cfg = m.meta, m.config
        digest = file_sha256(args.model)
        args.split = {s: os.path.join(args.data, s) for s in ("val", "test-seen", "test-unseen")}
        if args.views is not None:
            args.split = {s: subset_split(d, args.views, os.path.join(args.work, "splits")) for s, d in args.split.items()}
        args.predictions = os.path.join(args.work, "predictions-" + digest[:16] + views_suffix(args.views))
        os.makedirs(args.predictions, exist_ok=True)
        preds = {s: predictions(args, s, log) for s in ("val", "test-seen", "test-unseen")}
        gt_preds = {s: predictions(args, s, log, gt_masks=True) for s in ("val", "test-seen", "test-unseen")}
        result, tables = score(args, preds, "test", log)
        _, pose_tables = score(args, gt_preds, "test-gt-masks", log)
        pose_tables = pose_tables[pose_tables.index("## Part pose errors"):]

        calib_dir = os.path.join(args.work, "calibration")
        sh([sys.executable, "-m", "dfgap.calibration", "--gt", args.split["val"],
            "--predictions", gt_preds["val"], "--out", os.path.join(calib_dir, "val"), "--fit"], log)
        fitted = os.path.join(calib_dir, "val", "calibration.json")
        calib_sections = []
        for s in ("val", "test-seen", "test-unseen"):
            d = os.path.join(calib_dir, s)
            if s != "val":
                sh([sys.executable, "-m", "dfgap.calibration", "--gt", args.split[s],
                    "--predictions", gt_preds[s], "--out", d, "--apply", fitted], log)
            for png in sorted(os.listdir(d)):
                if png.endswith(".png"):
                    shutil.copyfile(os.path.join(d, png), os.path.join(assets, f"{s}-{png}"))
            with open(os.path.join(d, "calibration.md")) as f:
                calib_sections.append((s, f.read().strip()))

        ablation = []
        for t, title in ((3, "Table 3: mixture probability model"), (4, "Table 4: pose components"),
                         (5, "Table 5: keypoint encodings")):
            p = os.path.join(args.ablations, f"table{t}.md")
            if os.path.exists(p):
                with open(p) as f:
                    ablation.append(f"### {title}\n\n{f.read().strip()}")
            else:
                ablation.append(f"### {title}\n\nNot run at this model's schedule: `/usr/bin/python3 -m dfgap.ablate "
                                f"--table {t}` (from model/train). The earlier edge model's table (short runs on "
                                f"benchmark v1): docs/results/ablations-edge-v1/table{t}.md.")

        it = meta.get("iteration", {})
        cmds = meta.get("command", {})
        lines = [
            "# Results of the shipped model",
            "",
            f"Model file `{rel(args.model)}` (sha256 `{digest[:16]}…`), weights {meta.get('weights_dtype', 'f32')}; "
            f"segmentation at {cfg['seg']['image_size']} px after {it.get('seg', '?')} iterations, pose crops of "
            f"{cfg['pose']['crop_size']} px after {it.get('pose', '?')} iterations.",
            "",
            f"Made by (from model/train, on the benchmark in `{rel(args.data)}`; "
            "`build/dataset/synth/dfgap-synth generate --camera gripper --out data/gapart-synth-gripper` makes "
            "the product's):",
            "",
            "```sh",
            f"/usr/bin/python3 -m dfgap.report --model {os.path.relpath(args.model, TRAIN_DIR)} "
            f"--data {os.path.relpath(args.data, TRAIN_DIR)}"
            + ("" if args.views is None else f" --views {args.views}"),
            "```",
            "",
            "Training commands (recorded in the model file):",
            "",
            "```sh",
            *[f"{cmds[s]}  # {s}" for s in ("seg", "pose") if s in cmds],
            "```",
            "",
            "## Against the targets",
            "",
            *target_rows(result),
            "",
            "What these numbers mean for this model and what would reach the targets: model/weights/README.md.",
            "",
            "## Tables 1 and 2 on test-seen and test-unseen",
            "",
            tables.replace("\n# ", "\n### ").replace("\n## ", "\n### "),
            "",
            "## The pose stage alone, on the ground-truth part masks",
            "",
            "`dfgap.predict --gt-masks`: every annotated part posed, so these errors do not depend on what "
            "segmentation found.",
            "",
            pose_tables.replace("## ", "### "),
            "",
            "## Uncertainty calibration",
            "",
            "The pose stage's predicted errors, on the ground-truth part masks: fitted on val, applied to the "
            "test splits (dfgap.calibration); plots in docs/results/.",
            "",
        ]
        for s, md in calib_sections:
            lines += [f"### {s}", "", md.replace("\n# ", "\n#### ").replace("\n## ", "\n#### "), ""]
        lines += ["## Ablations", ""]
        for table in ablation:
            lines += [table, ""]
        tmp = args.out + ".tmp"
        with open(tmp, "w") as f:
            f.write("\n".join(lines))
        os.replace(tmp, args.out)
        print(f"wrote {args.out}")
        return 0
    except (RuntimeError, OSError, ModelFileError, KeyError, ValueError) as e:
        print(f"dfgap.report: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
