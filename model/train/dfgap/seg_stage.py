"""The segmentation stage as the trainer sees it: model, data, and the loss sum of Mask R-CNN's
own terms with the mixture model's eqs 5-7 (weights seg.loss_mpm_*)."""

from typing import Dict

import torch

from . import balance, losses
from .seg_data import SegmentationDataset, collate, dd
from .seg_net import SegmentationNet


def pixel_label_distribution(log_mixture: torch.Tensor, background: torch.Tensor) -> torch.Tensor:
    """Eq 7's S: per pixel, the probability of each component and of background, from the
    mixture map P = [pi_k p_k] ++ P_bg: the part mass (1 - P_bg) shared in proportion to pi_k p_k
    (a softmax of log pi_k p_k, stable where every density underflows).
    log_mixture (B, K, H, W), background (B, 1, H, W) -> (B, K + 1, H, W), summing to 1."""
    share = torch.softmax(log_mixture, dim=1)
    return torch.cat([(1.0 - background) * share, background], dim=1)


def mpm_losses(feats: Dict[str, torch.Tensor], mpm: Dict[str, torch.Tensor], cfg: Dict) -> Dict[str, torch.Tensor]:
    out = {"mpm_param": cfg["loss_mpm_param"] * losses.mixture_param_loss(
        feats["mpm_mu"], feats["mpm_sigma"], mpm["centers"], mpm["valid"])}
    has_parts = mpm["valid"].sum(dim=1) > 0
    if has_parts.any():
        out["mpm_pi"] = cfg["loss_mpm_pi"] * losses.mixture_weight_loss(
            feats["mpm_pi_logits"][has_parts], mpm["pi_gt"][has_parts])
    prob = pixel_label_distribution(feats["mpm_log_mixture"], feats["mpm_background"])
    label = mpm["pixel_label"]
    keep = label >= 0
    focal = losses.focal_loss(prob, label.clamp(min=0), reduction="none")
    out["mpm_focal"] = cfg["loss_mpm_focal"] * (focal * keep).sum() / keep.sum().clamp(min=1)
    return out


class SegStage:
    name = "seg"

    def __init__(self, cfg: Dict):
        self.cfg = cfg
        self.seg = cfg["seg"]

    def build_model(self) -> torch.nn.Module:
        return SegmentationNet(self.seg)

    def dataset(self, split_dir: str, train: bool):
        return SegmentationDataset(split_dir, self.seg["image_size"], self.seg["components"], train,
                                   seed=self.cfg["train"]["seed"],
                                   train_crop=int(self.seg.get("train_crop", 0)) if train else 0)

    def collate(self, items):
        return collate(items)

    def autocast_forward(self, model):
        model.autocast_features = True
        return model

    def sample_classes(self, data) -> list:
        """The annotated part classes of each training view (annotation files only)."""
        return [[p.cls for p in dd.read_view(data.split_dir, n, rgb=False, depth=False, segmentation=False).parts
                 if p.pixels is None or p.pixels > 0] for n in data.names]

    def sample_weights(self, data, power: float):
        return balance.view_weights(self.sample_classes(data), power)

    def losses(self, model, batch) -> Dict[str, torch.Tensor]:
        images, targets, mpm, _ = batch
        det_losses, feats = model(images, targets)
        out = dict(det_losses)
        if model.use_mpm:
            out.update(mpm_losses(feats, mpm, self.seg))
        return out
