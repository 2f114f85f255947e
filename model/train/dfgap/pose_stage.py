"""The pose stage as the trainer sees it (model, data, weighted loss terms), and pose inference
for the full pipeline (estimate_poses: one image, its part masks and classes in, poses out).

Loss terms, each times its pose.loss_* weight:
  rot          symmetry-aware rotation loss (pose_losses)
  trans        smooth-L1 on the crop-relative translation targets (pose_losses)
  kp_grad      eq 8, keypoints on image edges          } only with pose.keypoints (a fixed grid
  kp_spread    eq 9, keypoints at least kp_delta apart } has nothing to learn)
  geometry     eqs 10-12, 3D / 2D distance ratio = mean depth }
  smooth       eq 13, close keypoints, close log depths       } only with pose.depth
  edge         eq 14, edge-aware depth slope (pose_losses)    }
  uncertainty  Gaussian NLL of the rotation (radians) and translation (metres) errors
"""

import math
from typing import Dict, List

import numpy as np
import torch

from . import balance, losses
from .autocast import Autocast
from . import pose_losses as pl
from .crop import MIN_SIDE, crop_part, crop_to_pixels, mask_box
from .pose_data import PosePartDataset, collate
from .pose_net import PoseNet


class PoseStage:
    name = "pose"

    def __init__(self, cfg: Dict):
        self.cfg = cfg
        self.pose = cfg["pose"]
        if self.pose.get("depth_target", "self") not in ("self", "gt"):
            raise ValueError(f"pose.depth_target '{self.pose['depth_target']}': self or gt")

    def build_model(self) -> torch.nn.Module:
        return PoseNet(self.pose)

    def dataset(self, split_dir: str, train: bool) -> PosePartDataset:
        return PosePartDataset(split_dir, self.pose, train, seed=self.cfg["train"]["seed"])

    def collate(self, items: List[Dict[str, torch.Tensor]]) -> Dict[str, torch.Tensor]:
        return collate(items)

    def autocast_forward(self, model):
        return Autocast(model)

    def sample_classes(self, data: PosePartDataset) -> list:
        return [[int(c)] for c in data.windows.a["cls"]]

    def sample_weights(self, data: PosePartDataset, power: float):
        return balance.part_weights(data.windows.a["cls"], power)

    def losses(self, model, batch) -> Dict[str, torch.Tensor]:
        c = self.pose
        dev = next(model.parameters()).device
        b = {k: v.to(dev) for k, v in batch.items()}
        out = model(b["crop"], b["geometry"], b["cls"])
        if "side_logit" in out:
            r = pl.side_resolved_rotation_loss(out["R_raw"], b["R"], b["cls"], out["side_logit"], model.side_classes)
            terms = {"rot": c["loss_rot"] * r["rot"], "side": c["loss_side"] * r["side"]}
        else:
            terms = {"rot": c["loss_rot"] * pl.symmetric_rotation_loss(out["R"], b["R"], b["cls"])}
        terms["trans"] = c["loss_trans"] * pl.translation_loss(out["trans"], b["trans_target"])
        kp = out["keypoints"]
        if model.use_keypoints:
            terms["kp_grad"] = c["loss_kp_grad"] * losses.keypoint_gradient_loss(b["gradient"], kp)
            terms["kp_spread"] = c["loss_kp_spread"] * losses.keypoint_spread_loss(kp, c["kp_delta"])
        if model.use_depth:
            z = out["keypoint_depth"]
            terms["geometry"] = c["loss_geometry"] * losses.geometry_loss(out["points_3d"], out["keypoint_plane"])
            terms["smooth"] = c["loss_smooth"] * losses.depth_smoothness_loss(z, kp)
            terms["edge"] = c["loss_edge"] * pl.edge_aware_depth_loss(z, kp, b["gradient"], c["edge_alpha"])
            if c.get("depth_target", "self") == "gt":
                terms["depth_gt"] = c["loss_depth_gt"] * pl.depth_target_loss(z, kp, b["depth"])
        e_rot, e_t = pl.pose_errors(out["R"], out["t"], b["R"], b["t"], b["cls"])
        terms["uncertainty"] = c["loss_uncertainty"] * (pl.uncertainty_nll(out["log_var_rot"], e_rot)
                                                        + pl.uncertainty_nll(out["log_var_t"], e_t))
        return terms


def estimate_poses(model: PoseNet, rgb: np.ndarray, K: np.ndarray, masks: List[np.ndarray], classes: List[int],
                   cfg: Dict, batch: int = 32) -> List[Dict]:
    """One pose per mask, in order: R (3x3) and t (3, metres) with p_cam = R p_part + t, the
    predicted RMS errors sigma_rot_deg and sigma_t_m, the keypoints in image pixels (N x 2) and
    their depths (N, metres). cfg is the full config or its pose section. Every mask must be
    non-empty (HxW bool, the image's size). The model is switched to eval mode."""
    c = cfg["pose"] if "pose" in cfg else cfg
    if len(masks) != len(classes):
        raise ValueError(f"{len(masks)} masks but {len(classes)} classes")
    K = np.asarray(K, np.float64)
    crops, geoms, boxes = [], [], []
    for i, m in enumerate(masks):
        m = np.asarray(m, bool)
        if m.shape != rgb.shape[:2]:
            raise ValueError(f"mask {i} is {m.shape}, the image {rgb.shape[:2]}")
        if not m.any():
            raise ValueError(f"mask {i} is empty: no part to pose")
        box = mask_box(m, c["crop_context"], c.get("min_crop_side", MIN_SIDE))
        crops.append(crop_part(rgb, m, box, c["crop_size"], c["outside_mask_gain"])[0])
        geoms.append(box.geometry(K))
        boxes.append(box)
    model.eval()
    dev = next(model.parameters()).device
    results = []
    for s in range(0, len(crops), batch):
        with torch.no_grad():
            out = model(torch.from_numpy(np.stack(crops[s:s + batch])).to(dev),
                        torch.from_numpy(np.stack(geoms[s:s + batch])).to(dev),
                        torch.tensor([int(k) for k in classes[s:s + batch]], dtype=torch.long, device=dev))
        out = {k: v.double().cpu().numpy() for k, v in out.items()}
        for j in range(out["R"].shape[0]):
            results.append({
                "R": out["R"][j], "t": out["t"][j],
                "sigma_rot_deg": math.degrees(math.exp(0.5 * float(out["log_var_rot"][j]))),
                "sigma_t_m": math.exp(0.5 * float(out["log_var_t"][j])),
                "keypoints_px": crop_to_pixels(out["keypoints"][j], boxes[s + j]),
                "keypoint_depth": out["keypoint_depth"][j],
            })
    return results
