"""The full float pipeline on recorded views, writing the evaluator's predictions (JSON Lines):

    /usr/bin/python3 -m dfgap.predict --model model/dfgap-edge.dfgap --split DIR [--split DIR ...]
        --out preds.jsonl [--limit N] [--gt-masks] [--threads 2]
    (or --seg SEG_CHECKPOINT --pose POSE_CHECKPOINT instead of --model)

Per view: the RGB image resized to the segmentation input; Mask R-CNN detections pasted back at
the view's size; per detected part a segmentation confidence from the mixture model (the mean
part probability 1 - P_bg over the part's mask; absent with seg.mpm off); the pose stage on the
part's crop; R, t, the predicted rotation and translation RMS errors. --gt-masks skips
segmentation and poses the ground-truth parts (score 1): the pose stage alone, as the ablation
tables of the pose branch need.
"""

import argparse
import sys
import time
from typing import Dict, List, Optional, Tuple

import numpy as np
import torch
from torch.nn import functional as F

from . import train as train_mod
from .model_file import ModelFileError, read_model
from .pose_net import PoseNet
from .pose_stage import estimate_poses
from .seg_data import dd, resize_view
from .seg_net import SegmentationNet, paste_masks

from dfgap_dataset import evaluation as ev  # noqa: E402  (on sys.path through seg_data)


def _load_state(model: torch.nn.Module, tensors: Dict[str, np.ndarray], prefix: str, source: str) -> None:
    """Model-file tensors (stage-prefixed, without BatchNorm's step counters) into a module."""
    state = {}
    for k, v in model.state_dict().items():
        name = prefix + k
        if name in tensors:
            state[k] = torch.from_numpy(np.array(tensors[name], dtype=np.float32)).reshape(v.shape)
        elif k.endswith("num_batches_tracked"):
            state[k] = v
        else:
            raise ModelFileError(source, f"tensor '{name}' missing")
    extra = [n for n in tensors if n.startswith(prefix) and n[len(prefix):] not in state]
    if extra:
        raise ModelFileError(source, f"tensor '{extra[0]}' is not in the {prefix[:-1]} graph")
    model.load_state_dict(state)


def load_models(model_path: Optional[str] = None, seg_ckpt: Optional[str] = None,
                pose_ckpt: Optional[str] = None) -> Tuple[Dict, Optional[SegmentationNet], Optional[PoseNet]]:
    """(config, seg net or None, pose net or None), in eval mode, from a model file or checkpoints."""
    seg = pose = None
    if model_path:
        m = read_model(model_path)
        cfg = m.config
        if "seg" in m.stages:
            seg = SegmentationNet(cfg["seg"])
            _load_state(seg, m.tensors, "seg.", model_path)
        if "pose" in m.stages:
            pose = PoseNet(cfg["pose"])
            _load_state(pose, m.tensors, "pose.", model_path)
        m.close()
    else:
        cfg = None
        if seg_ckpt:
            s = train_mod.load_checkpoint(seg_ckpt, "seg")
            cfg = s["config"]
            seg = SegmentationNet(cfg["seg"])
            seg.load_state_dict(s["model"])
        if pose_ckpt:
            p = train_mod.load_checkpoint(pose_ckpt, "pose")
            cfg = {**(cfg or p["config"]), "pose": p["config"]["pose"]}
            pose = PoseNet(cfg["pose"])
            pose.load_state_dict(p["model"])
    for net in (seg, pose):
        if net is not None:
            net.eval()
    return cfg, seg, pose


def segment(seg: SegmentationNet, rgbs: List[np.ndarray]) -> List[List[Dict]]:
    """Per image, the detected parts: class (0-8), score, mask (HxW bool at the image's size),
    box (pixels), mixture_confidence (or None)."""
    s = seg.image_size
    batch = torch.stack([torch.from_numpy(resize_view(rgb, np.zeros(rgb.shape[:2], np.int32), s)[0])
                         .permute(2, 0, 1).float() / 255.0 for rgb in rgbs])
    with torch.no_grad():
        dets, feats = seg(batch)
    out = []
    for i, (rgb, d) in enumerate(zip(rgbs, dets)):
        h, w = rgb.shape[:2]
        boxes, masks = paste_masks(d, s, h, w)
        part_prob = None
        if "mpm_background" in feats:
            bg = F.interpolate(feats["mpm_background"][i:i + 1], size=(h, w), mode="bilinear", align_corners=False)
            part_prob = (1.0 - bg)[0, 0].numpy()
        parts = []
        for j in range(len(boxes)):
            m = masks[j].numpy()
            if not m.any():
                continue
            parts.append({"cls": int(d["labels"][j]) - 1, "score": float(d["scores"][j]), "mask": m,
                          "box": boxes[j].numpy(),
                          "mixture_confidence": float(part_prob[m].mean()) if part_prob is not None else None})
        out.append(parts)
    return out


def predict_view(view, seg, pose, cfg, gt_masks: bool) -> Dict:
    if gt_masks:
        parts = [{"cls": p.cls, "score": 1.0, "mask": dd.part_mask(view, p), "mixture_confidence": None}
                 for p in view.parts]
        parts = [p for p in parts if p["mask"].any()]
    else:
        parts = segment(seg, [view.rgb])[0]
    poses = estimate_poses(pose, view.rgb, view.meta.K, [p["mask"] for p in parts],
                           [p["cls"] for p in parts], cfg) if (pose is not None and parts) else [None] * len(parts)
    out = []
    for p, q in zip(parts, poses):
        unc = {}
        if p["mixture_confidence"] is not None:
            unc["mixture_confidence"] = p["mixture_confidence"]
        if q is not None:
            unc["rotation_deg"] = q["sigma_rot_deg"]
            unc["translation_m"] = q["sigma_t_m"]
        out.append(ev.prediction_part(
            p["cls"], p["score"], p["mask"], None if q is None else q["R"], None if q is None else q["t"],
            uncertainty=unc or None))
    return {"name": view.name, "parts": out}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="dfgap.predict", description=__doc__.split("\n\n")[0])
    ap.add_argument("--model", help="model file (docs/model-format.md)")
    ap.add_argument("--seg", help="segmentation checkpoint (instead of --model)")
    ap.add_argument("--pose", help="pose checkpoint (instead of --model)")
    ap.add_argument("--split", action="append", required=True, help="split directory; repeatable")
    ap.add_argument("--out", required=True, help="predictions, JSON Lines")
    ap.add_argument("--limit", type=int, help="first N views of each split")
    ap.add_argument("--gt-masks", action="store_true", help="pose the ground-truth parts (no segmentation)")
    ap.add_argument("--threads", type=int, default=2)
    args = ap.parse_args(sys.argv[1:] if argv is None else argv)
    torch.set_num_threads(args.threads)
    try:
        if bool(args.model) == bool(args.seg or args.pose):
            raise ValueError("give --model, or --seg and/or --pose checkpoints")
        cfg, seg, pose = load_models(args.model, args.seg, args.pose)
        if seg is None and not args.gt_masks:
            raise ValueError("no segmentation stage: give one, or --gt-masks")
        t0, n = time.time(), 0
        views = []
        for split in args.split:
            names = dd.list_views(split)[:args.limit] if args.limit else dd.list_views(split)
            for name in names:
                v = dd.read_view(split, name, depth=False, segmentation=args.gt_masks)
                views.append(predict_view(v, seg, pose, cfg, args.gt_masks))
                n += 1
                if n % 50 == 0:
                    print(f"{n} views, {(time.time() - t0) / n:.2f} s/view", file=sys.stderr, flush=True)
        ev.write_predictions(args.out, views)
        print(f"{n} views -> {args.out} ({time.time() - t0:.0f} s)", file=sys.stderr)
        return 0
    except (ValueError, RuntimeError, OSError) as e:
        print(f"dfgap.predict: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
