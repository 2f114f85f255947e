"""docs/quantization.md from one run of deploy/quantize.sh: the quantizer's report (dfgap-quantize
--report) and, when given, the evaluator's reports (dfgap-eval --json) of the float and the int8
model on the same views, side by side.

    /usr/bin/python3 quantize/quantization_report.py --quantize report.json \
        [--float-eval float.json --int8-eval int8.json] --command "bash deploy/quantize.sh" > docs/quantization.md

Only the standard library; exit status 2 with one line naming the file on a bad input.
"""
import argparse
import json
import sys


def load(path):
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    except (OSError, ValueError) as e:
        sys.exit(f"quantization_report: error: {path}: {e}")


def mb(n):
    return f"{n / 1e6:.2f} MB"


def num(v, digits=2):
    return "-" if v is None else f"{round(v, digits) + 0.0:.{digits}f}"  # + 0.0: no "-0.00"


def accuracy(lines, f, q, every):
    lines += ["## Accuracy: float and int8 on the same views", "",
              "`dfgap-edge replay` of each model on "
              + ("every view" if every == 1 else f"one view in {every}") + " of the gripper benchmark's test splits, "
              "scored by the evaluator (`dfgap-eval`, docs/evaluation.md), with the application's settings (score "
              "threshold 0.05, at most 16 parts a frame). AP in %, rotation error in degrees, translation error in cm (true positives at IoU 0.50); "
              "delta = int8 - float. The issue's target: int8 within 1.0 AP50 and 0.5 degree of float.", "",
              "| Split | Views | AP50 float | AP50 int8 | delta | AP float | AP int8 | rotation float | rotation int8 "
              "| delta | translation 3D float | translation 3D int8 |",
              "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for group, name in (("seen", "test-seen"), ("unseen", "test-unseen"), ("all", "both")):
        a, b = f["groups"].get(group), q["groups"].get(group)
        if a is None or b is None:
            continue
        d50 = None if a["ap50"] is None or b["ap50"] is None else b["ap50"] - a["ap50"]
        drot = None if a["rotation_deg"] is None or b["rotation_deg"] is None else b["rotation_deg"] - a["rotation_deg"]
        lines.append(f"| {name} | {a.get('views', '-')} | {num(a['ap50'])} | {num(b['ap50'])} | {num(d50)} | {num(a['ap'])} "
                     f"| {num(b['ap'])} | {num(a['rotation_deg'])} | {num(b['rotation_deg'])} | {num(drot)} "
                     f"| {num(a['translation_3d_cm'])} | {num(b['translation_3d_cm'])} |")
    lines.append("")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quantize", required=True)
    ap.add_argument("--float-eval")
    ap.add_argument("--int8-eval")
    ap.add_argument("--command", required=True)
    ap.add_argument("--every", type=int, default=1, help="the replays scored every Nth view of each test split")
    a = ap.parse_args()
    r = load(a.quantize)
    layers = r["layers"]
    n8 = sum(1 for l in layers if l["int8"])
    cal = r["calibration"]
    pose = cal.get("pose", {})
    lines = ["# int8 quantization", "",
             "The shipped int8 model `model/weights/dfgap-edge-int8.dfgap` is made from the shipped float model "
             "and the shipped calibration frames (`model/weights/calibration/`: views of the gripper benchmark's val split with their part annotations, made by `deploy/make-calibration.sh`) "
             "by `dfgap-quantize` (`quantize/`). Every figure on this page comes from one run of", "",
             f"    {a.command}", "",
             "which rewrites this file. The same inputs give the same bytes (`quantize_test`'s "
             "`Int8Model.SameInputsSameBytes`; `cmp` two runs).", "",
             "## What is quantized, and how", "",
             "- Weights: symmetric per output channel, int8 in [-127, 127]; biases int32 in units of input scale x "
             "weight scale; batch norms folded first. Every layer's requantization scales are kept inside "
             "[2^-32, 256) (XNNPACK's limits; the engine checks them again when it builds the graph).",
             "- Activations: per tensor, int8 with a zero point, the range chosen from a histogram of the "
             f"calibration frames by `{cal['method']}` ({cal['frames']} frames, {cal['bins']} bins).",
             f"- Sensitivity: each layer alone in int8 against float on {cal['sqnr_frames']} frames (SQNR); layers below "
             f"{cal['min_sqnr_db']} dB stay float. {n8} of {len(layers)} layers are int8.",
             "- In the graph an int8 layer is three steps: quantize its input, the int8 kernel (XNNPACK qc8, or the "
             "int8 reference kernel), dequantize; everything else (LayerNorm, GELU, the rolls, the density map, "
             "softmax, RoIAlign, NMS) stays float32.",
             "- The pose stage is calibrated on its own float graph (crop step, ViT, heads) with each frame's parts: "
             + (f"the ground-truth part masks of the calibration views ({pose['posed_parts']} parts over the frames, at "
                f"most {pose['max_parts']} per frame)" if pose.get("parts") == "ground_truth" else
                f"the float segmentation's own part masks ({pose.get('posed_parts', 0)} parts over the frames)")
             + "; its layers run int8 over the live parts (reference kernels, or XNNPACK operators set up again per "
             "part count). A layer no frame reached stays float with that reason. On the golden view's crops the "
             "int8 stage against float is checked by `quantize_pose_int8_test` (`ctest -R PoseInt8` prints the "
             "rotation angle, translation and keypoint SQNR).",
             "- The Rolling-UNet's `lo2_*.out` linears stay float by the SQNR rule: their input batch norm, folded "
             "into the weight columns, spreads each row's range over channels that one per-row scale cannot serve; "
             "the other layers below the threshold are listed with their SQNR below.", ""]
    if a.float_eval and a.int8_eval:
        accuracy(lines, load(a.float_eval), load(a.int8_eval), a.every)
    else:
        lines += ["## Accuracy", "", "Not measured in this run (no evaluator reports given).", ""]
    by = r["int8_bytes_by_dtype"]
    lines += ["## Size", "",
              "| model | bytes | vs float as f32 |", "|---|---:|---:|",
              f"| float, as the engine holds it (f32) | {mb(r['float32_bytes'])} | 100 % |",
              f"| float file (f16) | {mb(r['float_bytes'])} | {100 * r['float_bytes'] / r['float32_bytes']:.1f} % |",
              f"| int8 file | {mb(r['int8_bytes'])} | {100 * r['int8_bytes'] / r['float32_bytes']:.1f} % |", "",
              "The int8 file by dtype: " + ", ".join(f"{k} {mb(v)}" for k, v in sorted(by.items())) + ".", "",
              "## Layers", "",
              "| layer | kind | weights | int8 | SQNR (dB) | why float |", "|---|---|---:|---|---:|---|"]
    for l in layers:
        s = l["sqnr_db"]
        lines.append(f"| `{l['layer']}` | {l['kind']} | {l['weights']} | {'yes' if l['int8'] else 'no'} "
                     f"| {s if isinstance(s, str) else f'{s:.1f}'} | {l['reason']} |")
    lines.append("")
    sys.stdout.write("\n".join(lines))


if __name__ == "__main__":
    main()
