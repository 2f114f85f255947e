"""The benchmark's tables (docs/performance.md) from dfgap-bench --json and the peers' JSON:

    /usr/bin/python3 model/bench/report.py --ours OURS.json ... [--peer TORCH.json ...] [--peer ORT.json ...]
    /usr/bin/python3 model/bench/report.py --splice REPORT.md --into docs/performance.md

The first prints one markdown section (a config at a thread count): the engine's stages, arena
and weight bytes, then every span with each peer's median and its ratio to ours (peer / ours:
above 1, the engine is faster). A ratio is given only where the spans compute the same thing;
SPANS says what each covers. Each file given more than once (one per round) is pooled. --splice puts REPORT.md between the benchmark markers of the doc.
"""

import argparse
import json
import os
import sys

# span -> (what it covers, ours covers it when ours has the span, the graph each peer runs)
SPANS = {
    "backbone": ("image normalised, Rolling-UNet to F_global, stride 4 and 8 (ours also pools F_global 4x4)",
                 "seg_backbone_opencv.onnx"),
    "features": ("backbone, MPM, fusion conv, pyramid P2-P5 (+ MPM outputs)", "seg_features.onnx"),
    "proposals": ("features, then the RPN to its 200 proposals (NMS included)", "none exported"),
    "seg_full": ("the whole segmentation stage: features, RPN, box and mask heads to the 28x28 mask probabilities "
                 "(ours without pasting them at the view's size: stage part masks)", "seg_full.onnx"),
    "pose_vit": ("the ViT on one part's crop", "pose_vit.onnx"),
    "pose_full": ("one part's whole pose network from its crop (ViT, keypoints, depth, encodings, R, t)",
                  "pose_full.onnx"),
}
PEERS = (("pytorch", "PyTorch"), ("opencv", "OpenCV DNN"), ("onnxruntime", "ONNX Runtime"))
BEGIN, END = "<!-- dfgap-bench:begin -->", "<!-- dfgap-bench:end -->"


def _ms(v):
    return "-" if v is None else f"{v:.1f}"


def _ratio(peer, ours):
    return "-" if peer is None or ours is None or ours <= 0 else f"{peer / ours:.2f}"


def _median(values):
    v = sorted(values)
    n = len(v)
    if not n:
        return None
    return v[n // 2] if n % 2 else (v[n // 2 - 1] + v[n // 2]) / 2


def _pooled(dicts):
    """{key: every round's samples} -> {key: median}."""
    keys = []
    for d in dicts:
        keys += [k for k in d if k not in keys]
    return {k: _median([x for d in dicts for x in d.get(k, [])]) for k in keys}


def pool(results):
    """One peer's rounds (run at different times, so that the machine's load falls on every peer
    alike) as one result: every frame's figure pooled and the medians taken again."""
    first = dict(results[0])
    for r in results[1:]:
        for key in ("threads", "peer", "label", "image_size"):
            if r.get(key) != first.get(key):
                raise ValueError(f"rounds differ in {key}: {first.get(key)} and {r.get(key)}")
    first["iterations"] = sum(r["iterations"] for r in results)
    first["rounds"] = len(results)
    if "peer" in first:  # a peer script's result
        first["spans"] = _pooled([r["samples"] for r in results])
        return first
    stages = _pooled([r["samples"]["stages"] for r in results])
    first["stages"] = [dict(s, ms=stages[s["name"]]) for s in first["stages"]]
    first["whole_ms"] = _median([x for r in results for x in r["samples"]["whole"]])
    first["spans"] = _pooled([r["samples"]["spans"] for r in results])
    first["opencv"] = dict(first["opencv"], spans=_pooled([r["opencv"].get("samples", {}) for r in results]))
    return first


def section(ours, peers):
    by_name = {"opencv": ours.get("opencv", {}).get("spans", {})}
    versions = {"opencv": ours.get("opencv", {}).get("version", "")}
    by_det = {}
    for p in peers:
        by_name[p["peer"]] = p["spans"]
        by_det[p["peer"]] = p.get("detections")
        versions[p["peer"]] = p["version"] + (f", {p['blas']}" if p.get("blas") else "")
        if p["threads"] != ours["threads"]:
            raise ValueError(f"{p['peer']} ran {p['threads']} threads, ours {ours['threads']}")
    t = ours["threads"]
    lines = [f"### {ours['label']} config, {ours['image_size']} px, {t} thread{'s' if t != 1 else ''}", ""]
    lines.append(f"Frame: {ours['frame']}; {ours['iterations']} timed frames per peer ({ours.get('rounds', 1)} "
                 f"round{'s' if ours.get('rounds', 1) != 1 else ''}, the peers in turn, {ours['warmup']} warm-up "
                 f"frames each), medians. "
                 f"Peers: " + ", ".join(f"{label} {versions[k]}" for k, label in PEERS if k in by_name and by_name[k]) + ".")
    counts = [f"ours {ours['detections']}"] if "detections" in ours else []
    counts += [f"{label} {by_det[k]}" for k, label in PEERS if by_det.get(k) is not None]
    if counts:
        lines.append(f"Detections on the frame (seg_full): {', '.join(counts)}; the pose spans run one part's crop"
                     + (f" (ours: {ours.get('pose_parts_live', 1)} live of {ours['pose_parts_planned']} planned)." if "pose_parts_planned" in ours
                        else "."))
    lines += ["", "| engine stage | steps | median ms |", "|---|---:|---:|"]
    for s in ours["stages"]:
        lines.append(f"| {s['name']} | {s['steps']} | {_ms(s['ms'])} |")
    lines.append(f"| whole frame | {ours['steps']} | {_ms(ours['whole_ms'])} |")
    lines.append(f"| segmentation arena / weights | | {ours['arena_bytes']:,} / {ours['weight_bytes']:,} bytes |")
    if "pose_arena_bytes" in ours:
        lines.append(f"| pose arena | | {ours['pose_arena_bytes']:,} bytes |")
    head = "| span | covers | ours ms |" + "".join(f" {label} ms | {label} / ours |" for _, label in PEERS)
    lines += ["", head, "|---|---|---:|" + "---:|---:|" * len(PEERS)]
    for span, (covers, graph) in SPANS.items():
        o = ours["spans"].get(span)
        row = [span, f"{covers} (ONNX: {graph})", _ms(o)]
        for key, _ in PEERS:
            v = by_name.get(key, {}).get(span)
            row += [_ms(v), _ratio(v, o)]
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines) + "\n"


def splice(report_path, doc_path):
    with open(report_path) as f:
        body = f.read().strip("\n")
    with open(doc_path) as f:
        doc = f.read()
    if BEGIN not in doc or END not in doc:
        raise ValueError(f"{doc_path}: no {BEGIN} ... {END} markers")
    head, rest = doc.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    tmp = doc_path + ".tmp"
    with open(tmp, "w") as f:
        f.write(f"{head}{BEGIN}\n{body}\n{END}{tail}")
    os.replace(tmp, doc_path)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="report.py", description=__doc__.split("\n\n")[0])
    ap.add_argument("--ours", action="append", default=[], help="dfgap-bench --json (repeat: one per round)")
    ap.add_argument("--peer", action="append", default=[], help="a peer's JSON (repeat: peers and rounds)")
    ap.add_argument("--splice")
    ap.add_argument("--into")
    a = ap.parse_args(argv)
    try:
        if a.splice:
            if not a.into:
                ap.error("--splice needs --into")
            splice(a.splice, a.into)
            return 0
        if not a.ours:
            ap.error("--ours is required")
        def load(paths):
            out = []
            for path in paths:
                with open(path) as f:
                    out.append(json.load(f))
            return out
        peers = {}
        for r in load(a.peer):
            peers.setdefault(r["peer"], []).append(r)
        sys.stdout.write(section(pool(load(a.ours)), [pool(rounds) for rounds in peers.values()]))
    except (OSError, ValueError, KeyError) as e:
        print(f"report.py: error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
