"""Validation curves of a training run: every snapshot RUN_DIR/checkpoint-N.pt not yet scored is
scored on an evenly spaced sample of a validation split by the evaluator (dfgap-eval), appended to
a CSV, and the curve is drawn.

    /usr/bin/python3 -m dfgap.curve --run RUN_DIR --val SPLIT [--views 100] --csv FILE.csv --png FILE.png

seg snapshots: mask AP50 of the segmentation alone (all groups). pose snapshots: the rotation and
translation errors of the ground-truth parts (--gt-masks), so the curve measures the pose network
and not the segmentation it would be paired with. Scoring runs beside training, in its own
process, so a slow evaluation never holds a training step back.
"""

import argparse
import csv
import os
import re
import sys
import tempfile
import time
from typing import Dict, List

import cv2
import numpy as np
import torch

from . import predict as pred_mod
from .calibration import Axes, _legend
from .subset import subset_split

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "..", "dataset", "python"))
import dfgap_dataset as dd  # noqa: E402
from dfgap_dataset import evaluation as ev  # noqa: E402

FIELDS = ("iteration", "stage", "views", "ap50", "ap", "rotation_deg", "translation_3d_cm", "seconds")
_SNAPSHOT = re.compile(r"checkpoint-(\d+)\.pt$")


def snapshots(run_dir: str) -> Dict[int, str]:
    out = {}
    for name in os.listdir(run_dir):
        m = _SNAPSHOT.match(name)
        if m:
            out[int(m.group(1))] = os.path.join(run_dir, name)
    return dict(sorted(out.items()))


def read_rows(path: str) -> List[Dict]:
    if not os.path.exists(path):
        return []
    with open(path) as f:
        return list(csv.DictReader(f))


def score_snapshot(path: str, split: str) -> Dict:
    state = torch.load(path, map_location="cpu")
    stage = state.get("stage")
    seg_ckpt, pose_ckpt = (path, None) if stage == "seg" else (None, path)
    cfg, seg, pose = pred_mod.load_models(seg_ckpt=seg_ckpt, pose_ckpt=pose_ckpt)
    views = []
    for name in dd.list_views(split):
        v = dd.read_view(split, name, depth=False, segmentation=stage == "pose")
        views.append(pred_mod.predict_view(v, seg, pose, cfg, gt_masks=stage == "pose"))
    with tempfile.TemporaryDirectory() as tmp:
        preds = os.path.join(tmp, "preds.jsonl")
        ev.write_predictions(preds, views)
        result = ev.evaluate([split], preds)
    return {"iteration": int(state["iteration"]), "stage": stage, **result["groups"]["all"]}


def plot(rows: List[Dict], stage: str, title: str, png: str) -> None:
    it = [int(r["iteration"]) for r in rows]
    img = np.full((470, 520, 3), 255, np.uint8)
    key, label = ("ap50", "mask AP50 (%)") if stage == "seg" else ("rotation_deg", "rotation error (deg)")
    ys = [float(r[key]) for r in rows if r[key] not in ("", None)]
    xs = [int(r["iteration"]) for r in rows if r[key] not in ("", None)]
    top = max(ys + [1.0]) * 1.15
    ax = Axes(img, (78, 48, 78 + 400, 48 + 360), (0, max(it + [1000])), (0, top))
    ax.frame(title, "iteration", label)
    ax.line(xs, ys, (200, 80, 0))
    ax.markers(xs, ys, (200, 80, 0))
    _legend(img, [(f"{len(xs)} snapshot{'s' if len(xs) != 1 else ''}", (200, 80, 0), "marker")], 330, 72)
    cv2.imwrite(png, img)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="dfgap.curve", description=__doc__.split("\n\n")[0])
    ap.add_argument("--run", required=True, help="run directory with checkpoint-N.pt snapshots")
    ap.add_argument("--val", required=True, help="validation split directory")
    ap.add_argument("--views", type=int, default=100, help="evenly spaced views of the split")
    ap.add_argument("--csv", required=True)
    ap.add_argument("--png", required=True)
    ap.add_argument("--work", default=os.path.join(tempfile.gettempdir(), "dfgap-curve"))
    ap.add_argument("--threads", type=int, default=1)
    args = ap.parse_args(sys.argv[1:] if argv is None else argv)
    torch.set_num_threads(args.threads)
    try:
        split = subset_split(args.val, args.views, args.work)
        rows = read_rows(args.csv)
        done = {int(r["iteration"]) for r in rows}
        for n, path in snapshots(args.run).items():
            if n in done:
                continue
            t0 = time.time()
            r = score_snapshot(path, split)
            row = {k: r.get(k) for k in FIELDS}
            row.update({"iteration": n, "views": args.views, "seconds": round(time.time() - t0, 1)})
            rows.append({k: "" if v is None else v for k, v in row.items()})
            rows.sort(key=lambda x: int(x["iteration"]))
            os.makedirs(os.path.dirname(os.path.abspath(args.csv)), exist_ok=True)
            with open(args.csv, "w", newline="") as f:
                w = csv.DictWriter(f, FIELDS)
                w.writeheader()
                w.writerows(rows)
            print(f"{path}: {row}", flush=True)
        if rows:
            plot(rows, rows[0]["stage"], f"{os.path.basename(os.path.normpath(args.run))}: "
                 f"{os.path.basename(os.path.normpath(args.val))}, {args.views} views", args.png)
        return 0
    except (ValueError, RuntimeError, OSError, ev.EvaluationError) as e:
        print(f"dfgap.curve: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
