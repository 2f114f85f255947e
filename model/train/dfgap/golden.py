"""Golden inputs and outputs of every stage for the C++ parity tests:

    /usr/bin/python3 -m dfgap.golden --model FILE.dfgm --split DIR --views 2 --out DIR
        [--parts 3] [--other-parts 2] [--score-threshold T]

Writes DIR/golden.dfgm, one model-format file (docs/model-format.md) of named float32 / int32
tensors whose meta section says what each tensor is, for which view, and the tolerance a C++
float32 implementation must meet on it (meta.golden; docs/model-format.md, "ONNX exports and
golden tensors"). Names are '<stage>.view<i>.<what>', e.g. seg.view0.pyramid.p2.

View 0 (the split's first view) has every stage boundary: the network input, the backbone's
outputs, the mixture model's, the pyramid, the RPN's proposals, the detections, and for its
first --parts detected parts (the ground-truth parts if nothing is detected) the pose crops,
their geometry and class, the ViT's CLS and patch tokens, keypoints, depths, 3D keypoints, their
encodings, R, t and the log-variances. Later views have only the stage inputs (network input,
crops, geometry, class) and final outputs (detections, poses) for --other-parts parts.

--score-threshold replaces the RoI heads' detection score threshold (config seg.score_threshold)
for these runs, recorded in meta.golden.options.score_threshold: an early model's detections can
all score below the configured threshold, which leaves the heads nothing to compare.

Tolerances: the same inputs run three times, float32 with 1 thread (the recorded values), float32
with 2 threads (another summation order in the parallel kernels) and float64 (nearly exact). A
C++ float32 implementation differs from float64 by about as much as torch's float32 does, so from
torch by up to twice that: each tensor's tolerance is 4 x the larger of the two measured
differences, at least 2^-20 of its largest magnitude, rounded up to a power of two (so that the
file is the same bytes on every run). Selections (RPN proposals, detections, which parts get
posed) are compared where the three runs select the same set; the labels and classes exactly.

Deterministic: the same model file, split and options give the same bytes. Exit status: 0 done;
2 bad input (a missing or damaged model file, a missing view; one line); 1 the output could not be
written.
"""

import argparse
import copy
import math
import os
import sys
from typing import Any, Dict, List, Optional, Tuple

import numpy as np
import torch

from .crop import MIN_SIDE, crop_part, mask_box
from .model_file import ModelFileError, file_sha256, write_model
from .seg_data import dd, resize_view
from .seg_net import LEVELS, paste_masks

PRODUCER = "dfgap.golden"
PRODUCER_VERSION = "1.0"
FILE_NAME = "golden.dfgm"
REL_FLOOR = 2.0 ** -20

# (name, what it is) of view 0's tensors, in pipeline order; later views have the ones marked
# True. {S} network size, {C} crop size, P posed parts, N keypoints, D ViT width, M detections.
DESCRIPTIONS: List[Tuple[str, bool, str]] = [
    ("seg.input", True, "(1, 3, S, S) the network input: the view's RGB resized to S x S by cv2.resize "
                        "INTER_AREA, / 255 as float32 (the net subtracts ImageNet's mean and divides by its std)"),
    ("seg.backbone.global_pool4", False, "(1, G, S/4, S/4) Rolling-UNet F_global average-pooled 4 x 4, the "
                                         "tensor the mixture model and the fusion read (the full-resolution map is "
                                         "read by nothing else)"),
    ("seg.backbone.stride4", False, "(1, w2, S/4, S/4) Rolling-UNet decoder stride-4 features"),
    ("seg.backbone.stride8", False, "(1, w3, S/8, S/8) Rolling-UNet decoder stride-8 features"),
    ("seg.mpm.mu", False, "(1, K, 2) mixture centres (x, y) in [0, 1] image coordinates"),
    ("seg.mpm.sigma", False, "(1, K, 2) mixture standard deviations"),
    ("seg.mpm.rho", False, "(1, K) mixture correlations"),
    ("seg.mpm.pi", False, "(1, K, S/4, S/4) per-pixel mixture weights (softmax over K)"),
    ("seg.mpm.background", False, "(1, 1, S/4, S/4) background probability"),
    ("seg.pyramid.p2", False, "(1, F, S/4, S/4) pyramid level P2"),
    ("seg.pyramid.p3", False, "(1, F, S/8, S/8) P3"),
    ("seg.pyramid.p4", False, "(1, F, S/16, S/16) P4"),
    ("seg.pyramid.p5", False, "(1, F, S/32, S/32) P5"),
    ("seg.rpn.proposals", False, "(R, 4) RPN proposals (x0, y0, x1, y1) at S, post-NMS, best first (R <= "
                                 "seg.rpn_post_nms_test)"),
    ("seg.det.boxes", True, "(M, 4) detections (x0, y0, x1, y1) at S, best first"),
    ("seg.det.labels", True, "(M,) int32 detection labels 1..9 (class + 1)"),
    ("seg.det.scores", True, "(M,) detection scores"),
    ("seg.det.masks", True, "(M, 28, 28) mask probabilities in each box"),
    ("pose.crop", True, "(P, 3, C, C) pose inputs: crop.crop_part of each posed part (normalised)"),
    ("pose.crop_box", True, "(P, 3) each crop's square in view pixels: centre u, v and side (crop.mask_box)"),
    ("pose.geometry", True, "(P, 4) crop geometry on the normalised camera plane (crop.CropBox.geometry)"),
    ("pose.cls", True, "(P,) int32 part class 0..8 (the pose net's class input)"),
    ("pose.vit.cls", False, "(P, D) ViT CLS token after the final LayerNorm"),
    ("pose.vit.patches", False, "(P, D, C/14, C/14) ViT patch tokens after the final LayerNorm"),
    ("pose.keypoints", True, "(P, N, 2) keypoints in crop coordinates [0, 1]^2"),
    ("pose.keypoint_depth", True, "(P, N) keypoint depths z_i, metres"),
    ("pose.points_3d", False, "(P, N, 3) 3D keypoints in the camera frame, metres"),
    ("pose.encoding", False, "(P, N, E) keypoint encodings (KeypointEncoding of points_3d)"),
    ("pose.R", True, "(P, 3, 3) rotations, p_cam = R p_part + t"),
    ("pose.t", True, "(P, 3) translations, metres"),
    ("pose.log_var_rot", True, "(P,) log-variance of the rotation error (radians^2)"),
    ("pose.log_var_t", True, "(P,) log-variance of the translation error (metres^2)"),
]
INT_TENSORS = ("seg.det.labels", "pose.cls")


class InputError(ValueError):
    pass


def network_input(rgb: np.ndarray, size: int) -> torch.Tensor:
    """(1, 3, S, S) float32: what predict.segment feeds the network."""
    img = resize_view(rgb, np.zeros(rgb.shape[:2], np.int32), size)[0]
    return torch.from_numpy(img).permute(2, 0, 1).float().unsqueeze(0) / 255.0


def _part_masks(view, det: Dict[str, torch.Tensor], size: int, limit: int) -> Tuple[List[np.ndarray], List[int], str]:
    """The masks and classes of the first `limit` detected parts with a non-empty pasted mask (as
    predict.segment), else of the ground-truth parts."""
    h, w = view.rgb.shape[:2]
    _, masks = paste_masks(det, size, h, w)
    out, classes = [], []
    for j in range(masks.shape[0]):
        m = masks[j].numpy()
        if m.any() and len(out) < limit:
            out.append(m)
            classes.append(int(det["labels"][j]) - 1)
    if out:
        return out, classes, "detections"
    for p in view.parts:
        m = dd.part_mask(view, p)
        if m.any() and len(out) < limit:
            out.append(m)
            classes.append(int(p.cls))
    return out, classes, "ground_truth"


def _crops(view, masks: List[np.ndarray], pose_cfg: Dict) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    crops, geoms, boxes = [], [], []
    for m in masks:
        box = mask_box(m, pose_cfg["crop_context"], pose_cfg.get("min_crop_side", MIN_SIDE))
        crops.append(crop_part(view.rgb, m, box, pose_cfg["crop_size"], pose_cfg["outside_mask_gain"])[0])
        geoms.append(box.geometry(np.asarray(view.meta.K, np.float64)))
        boxes.append([box.u, box.v, box.side])
    c = int(pose_cfg["crop_size"])
    return (np.stack(crops) if crops else np.zeros((0, 3, c, c), np.float32),
            np.stack(geoms) if geoms else np.zeros((0, 4), np.float32), np.asarray(boxes, np.float32).reshape(-1, 3))


def run_view(seg, pose, cfg: Dict, view, full: bool, parts: int, dtype=torch.float32,
             posed: Optional[Tuple[np.ndarray, np.ndarray, np.ndarray, List[int], str]] = None) -> Tuple[Dict[str, np.ndarray], Tuple]:
    """One view through both stages in `dtype`, capturing the stage boundaries (all of them when
    full). posed: the crops, geometry, boxes, classes and source to pose instead of those this
    run's detections give (so the float64 run poses the same parts). Returns (tensors, posed)."""
    size = seg.image_size
    out: Dict[str, np.ndarray] = {}
    captured: Dict[str, Any] = {}
    hooks = []
    if full:
        hooks.append(seg.backbone.register_forward_hook(lambda m, i, o: captured.__setitem__("backbone", o)))
        hooks.append(seg.rpn.register_forward_hook(lambda m, i, o: captured.__setitem__("rpn", o)))
        hooks.append(pose.vit.register_forward_hook(lambda m, i, o: captured.__setitem__("vit", o)))
        if getattr(pose, "use_encoding", False):
            hooks.append(pose.encoding.register_forward_hook(lambda m, i, o: captured.__setitem__("encoding", o)))
    try:
        x = network_input(view.rgb, size)
        out["seg.input"] = x.numpy()
        with torch.no_grad():
            dets, feats = seg(x.to(dtype))
        det = {k: v.float() if v.is_floating_point() else v for k, v in dets[0].items()}
        if full:
            b = captured["backbone"]
            out["seg.backbone.global_pool4"] = torch.nn.functional.avg_pool2d(b["global"], 4).numpy()
            out["seg.backbone.stride4"] = b["stride4"].numpy()
            out["seg.backbone.stride8"] = b["stride8"].numpy()
            if "mpm_mu" in feats:
                for k in ("mu", "sigma", "rho", "background"):
                    out[f"seg.mpm.{k}"] = feats[f"mpm_{k}"].numpy()
                out["seg.mpm.pi"] = torch.softmax(feats["mpm_pi_logits"], dim=1).numpy()
            for k in LEVELS:
                out[f"seg.pyramid.{k}"] = feats[k].numpy()
            out["seg.rpn.proposals"] = captured["rpn"][0][0].numpy()
        out["seg.det.boxes"] = det["boxes"].numpy()
        out["seg.det.labels"] = det["labels"].numpy()
        out["seg.det.scores"] = det["scores"].numpy()
        out["seg.det.masks"] = det["masks"][:, 0].numpy()
        if posed is None:
            masks, classes, source = _part_masks(view, det, size, parts)
            crops, geoms, boxes = _crops(view, masks, cfg["pose"])
            posed = (crops, geoms, boxes, classes, source)
        crops, geoms, boxes, classes, _ = posed
        out["pose.crop"], out["pose.geometry"], out["pose.crop_box"] = crops, geoms, boxes
        out["pose.cls"] = np.asarray(classes, np.int64)
        if len(classes):
            with torch.no_grad():
                p = pose(torch.from_numpy(crops).to(dtype), torch.from_numpy(geoms).to(dtype),
                         torch.tensor(classes, dtype=torch.long))
            for k in ("keypoints", "keypoint_depth", "R", "t", "log_var_rot", "log_var_t"):
                out[f"pose.{k}"] = p[k].numpy()
            if full:
                out["pose.points_3d"] = p["points_3d"].numpy()
                out["pose.vit.cls"], out["pose.vit.patches"] = (v.numpy() for v in captured["vit"])
                if "encoding" in captured:
                    out["pose.encoding"] = captured["encoding"].numpy()
    finally:
        for h in hooks:
            h.remove()
    return out, posed


SELECTIONS = ("seg.rpn.", "seg.det.")
SELECTION_PIXELS = 1.0 / 16  # boxes that moved less than this are the same selection


def _selection_differs(ref: Dict[str, np.ndarray], other: Dict[str, np.ndarray]) -> List[str]:
    """The selection groups (SELECTIONS) for which `other` chose other boxes, or another order."""
    out = []
    for group, boxes, labels in (("seg.rpn.", "seg.rpn.proposals", None), ("seg.det.", "seg.det.boxes", "seg.det.labels")):
        if boxes not in ref:
            continue
        a, b = ref[boxes], other.get(boxes)
        same = b is not None and a.shape == b.shape and (a.size == 0 or float(np.abs(a - b).max()) <= SELECTION_PIXELS)
        if same and labels is not None:
            same = np.array_equal(ref[labels], other[labels])
        if not same:
            out.append(group)
    return out


def _pow2_ceil(v: float) -> float:
    return 0.0 if v <= 0 else 2.0 ** math.ceil(math.log2(v))


def tolerance(ref: np.ndarray, others: List[np.ndarray]) -> Dict[str, Any]:
    """The absolute tolerance of one tensor from its differences to the other runs (module doc)."""
    scale = float(np.abs(ref).max()) if ref.size else 0.0
    diffs = []
    for o in others:
        if o is None or o.shape != ref.shape:
            diffs.append(None)
        else:
            diffs.append(float(np.abs(ref.astype(np.float64) - o.astype(np.float64)).max()) if ref.size else 0.0)
    measured = max([d for d in diffs if d is not None], default=0.0)
    atol = _pow2_ceil(max(4.0 * measured, REL_FLOOR * scale, 2.0 ** -40))
    return {"atol": atol, "scale_pow2": _pow2_ceil(scale),
            "threads_diff_pow2": None if diffs[0] is None else _pow2_ceil(diffs[0]),
            "float64_diff_pow2": None if diffs[1] is None else _pow2_ceil(diffs[1])}


def build(cfg: Dict, seg, pose, split: str, views: int, parts: int = 3, other_parts: int = 2,
          log=None) -> Tuple[Dict[str, np.ndarray], Dict[str, Any]]:
    """(tensors, meta.golden) for the first `views` views of split."""
    names = dd.list_views(split)
    if len(names) < views:
        raise InputError(f"{split}: {len(names)} views, {views} asked for")
    seg64, pose64 = copy.deepcopy(seg).double().eval(), copy.deepcopy(pose).double().eval()
    tensors: Dict[str, np.ndarray] = {}
    described = {n: (on_later, text) for n, on_later, text in DESCRIPTIONS}
    entries: Dict[str, Any] = {}
    view_meta = []
    threads = torch.get_num_threads()
    for i, name in enumerate(names[:views]):
        view = dd.read_view(split, name, depth=False, segmentation=True)
        full = i == 0
        limit = parts if full else other_parts
        torch.set_num_threads(1)
        ref, posed = run_view(seg, pose, cfg, view, full, limit)
        torch.set_num_threads(2)
        two, _ = run_view(seg, pose, cfg, view, full, limit, posed=posed)
        torch.set_num_threads(1)
        f64, _ = run_view(seg64, pose64, cfg, view, full, limit, dtype=torch.float64, posed=posed)
        torch.set_num_threads(threads)
        view_meta.append({"index": i, "name": name, "height": int(view.rgb.shape[0]), "width": int(view.rgb.shape[1]),
                          "all_stages": full, "posed_parts": len(posed[3]), "pose_source": posed[4]})
        others = {"2 threads": two, "float64": f64}
        differs = {run: _selection_differs(ref, o) for run, o in others.items()}
        for key, value in ref.items():
            full_name = key.replace(".", f".view{i}.", 1)
            if key in INT_TENSORS:
                tensors[full_name] = value.astype(np.int32)
                entries[full_name] = {"what": described[key][1], "exact": True}
                continue
            tensors[full_name] = value.astype(np.float32)
            entry = {"what": described[key][1]}
            if key in ("seg.input", "pose.crop", "pose.geometry", "pose.crop_box"):
                entry["exact"] = True  # preprocessing: the C++ engine reproduces it bit for bit
            else:
                group = next((g for g in SELECTIONS if key.startswith(g)), None)
                runs = [o.get(key) if not (group and group in differs[run]) else None for run, o in others.items()]
                entry.update(tolerance(value, runs))
                skipped = [run for run in others if group and group in differs[run]]
                if skipped:
                    entry["selection_differs_in"] = skipped
            entries[full_name] = entry
        if log:
            log(f"view {i} {name}: {len(ref['seg.det.scores'])} detections, {len(posed[3])} parts posed "
                f"({posed[4]})")
    meta = {
        "views": view_meta, "tensors": entries, "torch": torch.__version__,
        "preprocessing": {
            "seg.input": "rgb (H, W, 3) uint8 RGB -> cv2.resize(rgb, (S, S), interpolation=cv2.INTER_AREA) -> "
                         "CHW float32 / 255; SegmentationNet.features then does (x - mean) / std with ImageNet's "
                         "mean (0.485, 0.456, 0.406) and std (0.229, 0.224, 0.225)",
            "pose.crop": "crop.py steps 1-6 on the part mask (the detection's 28x28 mask pasted into its box at "
                         "the view's size by torchvision's paste_masks_in_image and thresholded at 0.5, or the "
                         "ground-truth mask), normalisation included"},
        "tolerance_rule": "atol = 2^ceil(log2(max(4 * max(|f32 1 thread - f32 2 threads|, |f32 - f64|), "
                          "2^-20 * max|x|))); 'exact': must match bit for bit (integers, preprocessing)",
        "selections": "seg.rpn.proposals and seg.det.* are sets chosen by thresholds, top-k and NMS: compare "
                      "them element-wise only where the C++ run selects the same boxes in the same order "
                      "(feed it the recorded pyramid to test the heads alone)",
    }
    return tensors, meta


def write(out_dir: str, tensors: Dict[str, np.ndarray], cfg: Dict, golden: Dict[str, Any],
          model_path: str, split: str, options: Dict[str, Any]) -> str:
    os.makedirs(out_dir, exist_ok=True)
    path = os.path.join(out_dir, FILE_NAME)
    meta = {"name": "golden-" + os.path.splitext(os.path.basename(model_path))[0], "producer": PRODUCER,
            "producer_version": PRODUCER_VERSION, "stages": [s for s in ("seg", "pose")
                                                              if any(n.startswith(s + ".") for n in tensors)],
            "golden": {**golden, "model_file": os.path.basename(model_path), "model_sha256": file_sha256(model_path),
                       "split": os.path.basename(os.path.normpath(split)), "options": options}}
    write_model(path, tensors, cfg, meta)
    return path


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(prog="dfgap.golden", description=__doc__.split("\n\n")[0])
    ap.add_argument("--model", required=True, help="model file with both stages (docs/model-format.md)")
    ap.add_argument("--split", required=True, help="split directory (dataset layout)")
    ap.add_argument("--views", type=int, default=2, help="first N views of the split")
    ap.add_argument("--out", required=True, help="output directory (created); the file is golden.dfgm")
    ap.add_argument("--parts", type=int, default=3, help="parts posed on view 0")
    ap.add_argument("--other-parts", type=int, default=2, help="parts posed on the other views")
    ap.add_argument("--score-threshold", type=float, default=None,
                    help="detection score threshold for these runs (default: the model's seg.score_threshold)")
    args = ap.parse_args(argv)
    torch.set_num_threads(1)
    from .onnx_export import load
    try:
        if args.views < 1 or args.parts < 0 or args.other_parts < 0:
            raise InputError("--views must be >= 1, --parts and --other-parts >= 0")
        cfg, seg, pose = load(args.model)
        if seg is None or pose is None:
            raise InputError(f"{args.model}: golden tensors need both stages, the file has "
                             f"{'seg' if seg is not None else 'pose'} only")
        if args.score_threshold is not None:
            seg.roi_heads.score_thresh = args.score_threshold
        tensors, golden = build(cfg, seg, pose, args.split, args.views, args.parts, args.other_parts,
                                log=lambda m: print(m, file=sys.stderr))
    except (ModelFileError, InputError, ValueError) as e:  # dataset errors are ValueErrors
        print(f"dfgap.golden: error: {str(e).splitlines()[0]}", file=sys.stderr)
        return 2
    try:
        path = write(args.out, tensors, cfg, golden, args.model, args.split,
                     {"views": args.views, "parts": args.parts, "other_parts": args.other_parts,
                      "score_threshold": float(seg.roi_heads.score_thresh)})
    except OSError as e:
        print(f"dfgap.golden: error: {args.out}: cannot write ({e.strerror or e})", file=sys.stderr)
        return 1
    print(f"wrote {path}: {len(tensors)} tensors, {os.path.getsize(path):,} bytes")
    return 0


if __name__ == "__main__":
    sys.exit(main())
