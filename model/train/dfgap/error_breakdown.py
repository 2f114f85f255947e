"""Where the pose errors come from, per class, on matched parts (the evaluator's matching and
symmetric rotation error, dfgap.calibration.collect):

    /usr/bin/python3 -m dfgap.error_breakdown --gt SPLIT [--gt SPLIT] --predictions P.jsonl

Rotation: the median, the share within 10 deg, and the share beyond 150 deg (a frame turned
about an axis, which an averaging loss cannot fix). Translation: the 3D error's median, the
ratio of predicted to true depth (median and the 10-90 % range: the absolute scale), and the
error left when the predicted centre is moved along its ray to the true depth (what a metric
depth scale could not remove).
"""

import argparse
import sys
from typing import Dict, List

import numpy as np

from .calibration import Collected, InputError, collect, dd


def breakdown(col: Collected) -> List[Dict[str, float]]:
    """One row per class that has matched parts, then "all"."""
    cls_a = np.asarray(col.cls, int)
    cols = {k: np.asarray(v, float) for k, v in
            (("rot", col.err_rot_deg), ("t", col.err_t_m), ("zp", col.z_pred_m), ("zg", col.z_gt_m),
             ("lat", col.lateral_m))}
    rows = []
    for c in list(range(len(dd.CLASS_NAMES))) + [-1]:
        sel = np.ones(len(cls_a), bool) if c < 0 else cls_a == c
        n = int(sel.sum())
        if n == 0:
            continue
        rot, ratio = cols["rot"][sel], cols["zp"][sel] / cols["zg"][sel]
        rows.append({"class": "all" if c < 0 else dd.CLASS_NAMES[c], "parts": n,
                     "rot_median": float(np.median(rot)), "rot_within_10": float(np.mean(rot <= 10.0) * 100),
                     "rot_beyond_150": float(np.mean(rot > 150.0) * 100),
                     "t_median_cm": float(np.median(cols["t"][sel]) * 100),
                     "depth_ratio_median": float(np.median(ratio)),
                     "depth_ratio_p10": float(np.percentile(ratio, 10)),
                     "depth_ratio_p90": float(np.percentile(ratio, 90)),
                     "lateral_median_cm": float(np.median(cols["lat"][sel]) * 100)})
    return rows


def markdown(rows: List[Dict[str, float]]) -> str:
    out = ["| class | parts | rotation median (deg) | <= 10 deg | > 150 deg | translation 3D median (cm) "
           "| depth predicted / true: median (10-90 %) | error at the true depth, median (cm) |",
           "|---|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        out.append(f"| {r['class']} | {r['parts']} | {r['rot_median']:.1f} | {r['rot_within_10']:.0f} % "
                   f"| {r['rot_beyond_150']:.0f} % | {r['t_median_cm']:.1f} | {r['depth_ratio_median']:.2f} "
                   f"({r['depth_ratio_p10']:.2f}-{r['depth_ratio_p90']:.2f}) | {r['lateral_median_cm']:.1f} |")
    return "\n".join(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="dfgap.error_breakdown", description=__doc__.split("\n\n")[0])
    ap.add_argument("--gt", action="append", required=True)
    ap.add_argument("--predictions", required=True)
    args = ap.parse_args(argv)
    try:
        col = collect(args.gt, args.predictions)
    except (InputError, OSError, ValueError) as e:
        print(f"dfgap.error_breakdown: {e}", file=sys.stderr)
        return 2
    if not col.cls:
        print("dfgap.error_breakdown: no matched part with a pose", file=sys.stderr)
        return 2
    print(markdown(breakdown(col)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
