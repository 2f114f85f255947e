"""Training and model configurations: "paper" (the paper's sizes) and "edge" (what trains on this
project's 2-core CPU machines in hours and runs on an arm64 board).

A config is a plain dict of three sections, "seg", "pose" and "train"; it is stored inside every
checkpoint and exported model file, so a model is always rebuilt with the sizes it was trained
with. Ablation switches live in the sections they change (seg.mpm; pose.keypoints, pose.depth,
pose.encoding) and are set from the command line with --set section.key=value.
"""

import copy
import json
from typing import Any, Dict

SEG_PAPER = {
    "image_size": 800,  # the square network input; views are resized to it
    "widths": [16, 32, 64, 128, 256],  # Rolling-UNet S
    "global_channels": 8,  # F_global
    "norm_eps": 1e-3,  # the backbone's LayerNorm epsilon (rolling_unet.py says why not 1e-5)
    "mpm": True,  # Table 3: mixture probability model on/off
    "components": 32,  # K: Gaussian components (a view's parts beyond K get no MPM term)
    "mpm_hidden": 32,
    "prob_channels": 16,  # F_prob
    "fused_channels": 32,  # conv over F_global ++ F_prob
    "fpn_channels": 64,  # the Mask R-CNN pyramid (strides 4, 8, 16, 32)
    "anchor_sizes": [[16, 24], [32, 48], [64, 96], [128, 192]],  # pixels at image_size 256
    "anchor_ratios": [0.5, 1.0, 2.0],  # height / width of the anchors at every level
    "train_crop": 0,  # training on random square crops of this side of the resized view; 0: whole view
    "rpn_pre_nms_train": 1000, "rpn_post_nms_train": 500,
    "rpn_pre_nms_test": 500, "rpn_post_nms_test": 200,
    "box_batch_per_image": 128,
    "box_head_dim": 256,
    "mask_head_layers": [64, 64],
    "detections_per_image": 48,
    "score_threshold": 0.05,
    "loss_mpm_param": 0.05, "loss_mpm_pi": 0.5, "loss_mpm_focal": 5.0,
}

POSE_PAPER = {
    "crop_size": 224,  # ViT input; crops are square boxes around the part, expanded
    "crop_context": 1.3,  # the crop side / the part box's larger side
    "min_crop_side": 8.0,  # pixels of the view: the smallest crop, so that small parts keep context
    "outside_mask_gain": 0.3,  # pixels outside the part mask are dimmed, not removed
    "patch": 14,
    "vit_dim": 384, "vit_depth": 12, "vit_heads": 6, "vit_mlp_ratio": 4.0,  # ViT-S/14
    "vit_layerscale": 0.1,  # LayerScale start (trained from scratch; DINOv2's 1e-5 suits fine-tuning)
    "keypoints": True,  # Table 4 K.P
    "depth": True,  # Table 4 D.E
    "encoding": "sh",  # Table 4 S.H.E / Table 5: "sh", "cos_spherical", "cos_xyz", "mlp"; "none" = off
    "num_keypoints": 16,
    "reference_depth": 4.0,  # metres; keypoint depth and translation depth are predicted relative to it
    "n_rbf": 16, "rbf_range": [0.0, 10.0], "rbf_sigma": 1.0,
    "d_rho": 32, "d_ang": 64,
    "geom_dim": 64,  # the crop-geometry (and class) MLP, part of the global feature
    "class_input": True,  # the part class (from segmentation) enters the global feature
    "depth_hidden": 128,
    "enc_proj": 128,  # the flattened keypoint encodings are projected to this width
    "branch_hidden": 256,
    "uncertainty_hidden": 64,
    "min_pixels": 10,  # parts with fewer visible pixels are not training samples
    "aug_shift": 0.08, "aug_scale": 0.15,  # crop jitter: centre +- shift * side, side * e^(+-scale)
    "aug_colour": True,  # per-channel gain / offset jitter and 1-px mask erosion / dilation
    "crop_cache": "auto",  # "auto": SPLIT/pose_windows.npz if present; "off"; or a path to one
    "loss_rot": 1.0, "loss_trans": 1.0, "loss_kp_grad": 0.1, "loss_kp_spread": 1.0, "kp_delta": 0.15,
    "loss_geometry": 0.1, "loss_smooth": 0.1, "loss_edge": 0.1, "edge_alpha": 10.0,
    "loss_uncertainty": 0.1,
    "depth_target": "self",  # "self": eqs 10-14 only (the paper); "gt": also the rendered depth at the keypoints
    "loss_depth_gt": 1.0,
    "side_classes": [],  # classes whose hinge side is learned as a choice (pose_net.py); gripper: hinge_door
    "loss_side": 0.2,
    "window_oversample": 0.0,  # > 0: cache windows of large parts at this x the crop's scale (pose_data)
}

TRAIN_PAPER = {
    "seed": 0,
    "batch": 16,
    "lr": 1e-3, "weight_decay": 1e-4, "warmup": 200,
    "iterations": 100000,
    "checkpoint_every": 200,  # iterations
    "log_every": 10,
    "threads": 2,
    "workers": 1,  # data-loading processes (decoding PNG/npz overlaps the step)
    "autocast": "off",  # "bf16": the forward under bfloat16 autocast (autocast.py); "off": float32
    "balance": "none",  # "class": class-balanced sampling (balance.py); "none": every sample alike
    "balance_power": 1.0,  # the exponent p of balance.py
}

PRESETS: Dict[str, Dict[str, Dict[str, Any]]] = {
    "paper": {"seg": SEG_PAPER, "pose": POSE_PAPER, "train": TRAIN_PAPER},
    "edge": {
        "seg": {**SEG_PAPER, "image_size": 256},
        "pose": {**POSE_PAPER, "crop_size": 112, "vit_dim": 192, "vit_depth": 6, "vit_heads": 3,
                 "branch_hidden": 192, "enc_proj": 96},  # 3.4 M parameters
        "train": {**TRAIN_PAPER, "batch": 4, "iterations": 8000},
    },
}
# The product's model: the edge sizes with the fixes for the gripper benchmark (640x480 views of
# life-size objects at 0.3-1.5 m). Each fix is a switch that the ablations turn back off:
# seg.image_size 320 + train_crop (buttons are ~12 px at 640: ~6 px at 320, 5 at 256), small and
# thin anchors (line handles ~27x4 px), class-balanced sampling, a 40 px minimum crop (context
# for small parts), depth supervised by the rendered depth, the reference depth and the distance
# encoding at arm's length.
PRESETS["gripper"] = {
    "seg": {**PRESETS["edge"]["seg"], "image_size": 320, "train_crop": 256,
            "anchor_sizes": [[6, 12], [20, 32], [48, 72], [112, 176]],
            "anchor_ratios": [0.25, 0.5, 1.0, 2.0, 4.0]},
    "pose": {**PRESETS["edge"]["pose"], "min_crop_side": 40.0, "reference_depth": 0.8,
             "rbf_range": [0.0, 2.5], "rbf_sigma": 0.2, "depth_target": "gt", "window_oversample": 1.0,
             "side_classes": [3]},
    "train": {**PRESETS["edge"]["train"], "balance": "class", "balance_power": 0.5, "iterations": 20000},
}


class ConfigError(ValueError):
    pass


def preset(name: str) -> Dict[str, Dict[str, Any]]:
    if name not in PRESETS:
        raise ConfigError(f"unknown config '{name}' (known: {', '.join(PRESETS)})")
    return copy.deepcopy(PRESETS[name])


def apply_override(cfg: Dict[str, Dict[str, Any]], text: str) -> None:
    """section.key=value, the value parsed as JSON (so 'false', '3', '[1,2]', '"mlp"'; a bare
    word is taken as a string). The key must exist: a typo is an error, not a silent no-op."""
    if "=" not in text or "." not in text.split("=", 1)[0]:
        raise ConfigError(f"override '{text}' is not section.key=value")
    path, raw = text.split("=", 1)
    section, key = path.split(".", 1)
    if section not in cfg or key not in cfg[section]:
        raise ConfigError(f"override '{text}': no setting {section}.{key}")
    try:
        value = json.loads(raw)
    except json.JSONDecodeError:
        value = raw
    old = cfg[section][key]
    if isinstance(old, bool) != isinstance(value, bool) or (
            isinstance(old, (int, float)) and not isinstance(value, (int, float))):
        raise ConfigError(f"override '{text}': {section}.{key} is a {type(old).__name__}")
    cfg[section][key] = value
