"""The paper's ablation tables on our benchmark, each variant trained, predicted and scored:

    /usr/bin/python3 -m dfgap.ablate --table 3|4|5 --data data/gapart-synth --runs runs/ablations
        [--stop-after 1500] [--control-seg CKPT] [--control-pose CKPT] [--threads 2]
        [--seg-set train.lr=0.0005 --seg-iterations 10000] [--views N] [--tables docs/results/ablations]
        [--render]

Table 3: the mixture probability model on / off (segmentation AP). Table 4: self-supervised
keypoints (K.P), keypoint depth (D.E) and spherical-harmonic encoding (S.H.E) on / off; with
S.H.E off the 3D keypoints are encoded by an MLP on x, y, z (the paper's alternative), so that
depth still has a path to the pose branches. Table 5: the encodings MLP, cosine-XYZ,
cosine-spherical, SH-spherical. Pose tables pose the ground-truth parts (predict --gt-masks) so
that segmentation quality does not mix into them.

Every variant trains with the edge config's full schedule and stops at --stop-after: variants are
compared at the same point of the same schedule, the "all on" control included (a shipped run
started with --snapshot-at N on the same schedule can stand in for it: --control-seg /
--control-pose). --seg-set / --seg-iterations give the segmentation variants the schedule of a
shipped run that changed the config's (its train.lr, its --iterations), so that its snapshot is
a fair control. Each step is skipped when its output exists, so an interrupted call
resumes where it stopped (training itself resumes from its checkpoint). --views N scores N
evenly spaced views of each test split (dfgap.subset) instead of all of them.

The tables go to --tables (committed, docs/results/ablations/, where dfgap.report takes them
from), the runs to --runs (not committed). --render writes the tables from the variants scored so
far and trains nothing: a row not yet scored says so, and the same command without --render
resumes it.
"""

import argparse
import json
import os
import shlex
import subprocess
import sys
from typing import Dict, List, Optional

from .subset import subset_split, views_suffix

HERE = os.path.dirname(os.path.abspath(__file__))
TRAIN_DIR = os.path.dirname(HERE)
REPO = os.path.abspath(os.path.join(TRAIN_DIR, "..", ".."))
EVAL = os.path.join(REPO, "build", "eval", "dfgap-eval")

# name, stage, overrides, row label
TABLES: Dict[int, List] = {
    3: [("mpm_off", "seg", ["seg.mpm=false"], "without MPM"),
        ("mpm_on", "seg", [], "with MPM")],
    4: [("kp0_de0_she0", "pose", ["pose.keypoints=false", "pose.depth=false", 'pose.encoding="mlp"'], "✗ ✗ ✗"),
        ("kp1_de0_she0", "pose", ["pose.depth=false", 'pose.encoding="mlp"'], "✓ ✗ ✗"),
        ("enc_mlp", "pose", ['pose.encoding="mlp"'], "✓ ✓ ✗"),
        ("enc_sh", "pose", [], "✓ ✓ ✓")],
    5: [("enc_mlp", "pose", ['pose.encoding="mlp"'], "MLP"),
        ("enc_cos_xyz", "pose", ['pose.encoding="cos_xyz"'], "Cosine-XYZ"),
        ("enc_cos_spherical", "pose", ['pose.encoding="cos_spherical"'], "Cosine-spherical"),
        ("enc_sh", "pose", [], "SH-spherical")],
}
CONTROL = {"mpm_on", "enc_sh"}  # the shipped configuration


def run(cmd: List[str], log: str) -> None:
    print("+ " + " ".join(cmd), flush=True)
    with open(log, "a") as f:
        r = subprocess.run(cmd, cwd=TRAIN_DIR, stdout=f, stderr=subprocess.STDOUT)
    if r.returncode != 0:
        raise RuntimeError(f"{cmd[2] if len(cmd) > 2 else cmd[0]} failed (exit {r.returncode}); see {log}")


def variant_checkpoint(args, name: str, stage: str, overrides: List[str]) -> str:
    control = args.control_seg if stage == "seg" else args.control_pose
    if name in CONTROL and control:
        return control
    out = os.path.join(args.runs, name)
    final = os.path.join(out, "checkpoint.pt")
    batch = ["--set", "train.batch=32"] if stage == "pose" else []
    cmd = [sys.executable, "-m", "dfgap.train", "--stage", stage, "--config", "edge",
           "--train", os.path.join(args.data, "train"), "--out", out, "--quiet",
           "--threads", str(args.threads), "--stop-after", str(args.stop_after)] + batch
    if stage == "seg":
        for o in args.seg_set:
            cmd += ["--set", o]
        if args.seg_iterations:
            cmd += ["--iterations", str(args.seg_iterations)]
    for o in overrides:
        cmd += ["--set", o]
    os.makedirs(out, exist_ok=True)
    done = False
    if os.path.exists(final):
        import torch
        done = int(torch.load(final, map_location="cpu")["iteration"]) >= args.stop_after
    if not done:
        run(cmd, os.path.join(args.runs, name + ".log"))
    return final


def scored_path(args, name: str, what: str) -> str:
    """runs/NAME[-N-views]-WHAT: a variant's predictions or result, by the views it is scored on."""
    return os.path.join(args.runs, f"{name}{views_suffix(args.views)}-{what}")


def scored(args, name: str) -> Optional[Dict]:
    """The variant's result when it has been scored."""
    path = scored_path(args, name, "result.json")
    if not os.path.exists(path):
        return None
    with open(path) as f:
        return json.load(f)


def score(args, name: str, stage: str, ckpt: str) -> Dict:
    done = scored(args, name)
    if done is not None:
        return done
    out = scored_path(args, name, "result.json")
    preds = scored_path(args, name, "preds.jsonl")
    splits = [os.path.join(args.data, s) for s in ("test-seen", "test-unseen")]
    if args.views is not None:
        splits = [subset_split(s, args.views, os.path.join(args.runs, "splits")) for s in splits]
    cmd = [sys.executable, "-m", "dfgap.predict", "--out", preds, "--threads", str(args.threads)]
    cmd += ["--seg", ckpt] if stage == "seg" else ["--pose", ckpt, "--gt-masks"]
    for s in splits:
        cmd += ["--split", s]
    run(cmd, os.path.join(args.runs, name + ".log"))
    ev = [EVAL]
    for s in splits:
        ev += ["--gt", s]
    run(ev + ["--predictions", preds, "--json", out], os.path.join(args.runs, name + ".log"))
    return scored(args, name)


def _group(result: Dict, group: str) -> Dict:
    return result.get("groups", {}).get(group, {})


def _fmt(v: Optional[float]) -> str:
    return "-" if v is None else f"{v:.2f}"


def schedule_text(args, table: int) -> str:
    if table != 3 or not (args.seg_set or args.seg_iterations):
        return "the edge schedule"
    changes = list(args.seg_set) + ([f"train.iterations={args.seg_iterations}"] if args.seg_iterations else [])
    return "the edge schedule with " + ", ".join(f"`{c}`" for c in changes)


def table_markdown(table: int, rows: List, results: Dict[str, Dict], stop_after: int, schedule: str,
                   views: Optional[int] = None) -> str:
    scored = "test-seen / test-unseen" if views is None else f"{views} evenly spaced views of test-seen / test-unseen"
    lines = [f"Trained {stop_after} iterations of {schedule} each; {scored}."]
    if table == 3:
        lines += ["", "| Variant | Seen AP | Seen AP50 | Unseen AP | Unseen AP50 |", "|---|---:|---:|---:|---:|"]
        for name, _, _, label in rows:
            if name not in results:
                lines.append(f"| {label} | not trained yet | | | |")
                continue
            s, u = _group(results[name], "seen"), _group(results[name], "unseen")
            lines.append(f"| {label} | {_fmt(s.get('ap'))} | {_fmt(s.get('ap50'))} | {_fmt(u.get('ap'))} | "
                         f"{_fmt(u.get('ap50'))} |")
    else:
        head = "| K.P D.E S.H.E |" if table == 4 else "| Encoding |"
        lines += ["", head + " Seen rot (deg) | Seen trans 3D (cm) | Unseen rot (deg) | Unseen trans 3D (cm) |",
                  "|---|---:|---:|---:|---:|"]
        for name, _, _, label in rows:
            if name not in results:
                lines.append(f"| {label} | not trained yet | | | |")
                continue
            s, u = _group(results[name], "seen"), _group(results[name], "unseen")
            lines.append(f"| {label} | {_fmt(s.get('rotation_deg'))} | {_fmt(s.get('translation_3d_cm'))} | "
                         f"{_fmt(u.get('rotation_deg'))} | {_fmt(u.get('translation_3d_cm'))} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="dfgap.ablate", description=__doc__.split("\n\n")[0])
    ap.add_argument("--table", type=int, choices=sorted(TABLES), action="append", required=True)
    ap.add_argument("--data", default=os.path.join(REPO, "data", "gapart-synth"))
    ap.add_argument("--runs", default=os.path.join(REPO, "runs", "ablations"))
    ap.add_argument("--stop-after", type=int, default=1500)
    ap.add_argument("--control-seg", help="checkpoint of the shipped seg run at --stop-after")
    ap.add_argument("--control-pose", help="checkpoint of the shipped pose run at --stop-after")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--seg-set", action="append", default=[], metavar="KEY=VALUE",
                    help="config override for the segmentation variants (as dfgap.train --set)")
    ap.add_argument("--seg-iterations", type=int, help="schedule length of the segmentation variants")
    ap.add_argument("--views", type=int, metavar="N", help="score N evenly spaced views of each test split")
    ap.add_argument("--tables", default=os.path.join(REPO, "docs", "results", "ablations"),
                    help="where the tables are written (dfgap.report reads them there)")
    ap.add_argument("--render", action="store_true", help="write the tables from what is scored; train nothing")
    argv = sys.argv[1:] if argv is None else argv
    args = ap.parse_args(argv)
    command = "/usr/bin/python3 -m dfgap.ablate " + " ".join(shlex.quote(a) for a in argv)
    args.runs = os.path.abspath(args.runs)
    args.data = os.path.abspath(args.data)
    args.tables = os.path.abspath(args.tables)
    os.makedirs(args.runs, exist_ok=True)
    try:
        for table in args.table:
            results = {}
            for name, stage, overrides, _ in TABLES[table]:
                if args.render:
                    done = scored(args, name)
                    if done is not None:
                        results[name] = done
                    continue
                ckpt = variant_checkpoint(args, name, stage, overrides)
                results[name] = score(args, name, stage, ckpt)
            md = table_markdown(table, TABLES[table], results, args.stop_after, schedule_text(args, table), args.views)
            md += f"\nMade by (from model/train): `{command.replace(' --render', '')}`\n"
            os.makedirs(args.tables, exist_ok=True)
            path = os.path.join(args.tables, f"table{table}.md")
            with open(path, "w") as f:
                f.write(md)
            print(md)
        return 0
    except (RuntimeError, OSError) as e:
        print(f"dfgap.ablate: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
