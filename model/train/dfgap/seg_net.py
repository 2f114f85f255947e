"""The segmentation stage (paper section 4.1): Rolling-UNet -> F_global; the mixture probability
model -> F_prob; the two concatenated through a convolution; a Mask R-CNN head for instance masks
of the nine GAPart classes.

The Mask R-CNN pieces are torchvision's (RPN, RoIAlign, box and mask heads), composed here rather
than through torchvision's MaskRCNN class because the backbone's auxiliary outputs (the mixture
parameters) must reach the losses, and because the input is already the network's square size:
there is no resize transform, only a fixed normalisation, which the C++ engine repeats.

The heads read features at strides 4 to 32 only (RoIAlign and the RPN), so the mixture model and
the fusion conv run on F_global average-pooled to stride 4: the density of eqs 1-4 is evaluated
on that grid (K x S/4 x S/4) and eq 7 supervises it there. Computed at full resolution, the
density and the two full-resolution convolutions took 80% of a training step on 2 cores for
features the heads would only see pooled.

The pyramid is built from the U-Net itself (its decoder is already top-down): P2 (stride 4)
from the decoder's stride-4 features and the fused map; P3 from the stride-8 features and the
fused map pooled by 2; P4 a stride-2 conv of P3; P5 a max-pool of P4. Small parts (buttons are a
few pixels at 256 px) are pooled from P2.
"""

from collections import OrderedDict
from typing import Dict, List, Optional

import torch
from torch import nn
from torch.nn import functional as F
from torchvision.models.detection.anchor_utils import AnchorGenerator
from torchvision.models.detection.image_list import ImageList
from torchvision.models.detection.mask_rcnn import MaskRCNNHeads, MaskRCNNPredictor
from torchvision.models.detection.faster_rcnn import FastRCNNPredictor, TwoMLPHead
from torchvision.models.detection.roi_heads import RoIHeads, paste_masks_in_image
from torchvision.models.detection.rpn import RegionProposalNetwork, RPNHead
from torchvision.ops import MultiScaleRoIAlign

from .mixture import MixtureProbabilityModel
from .rolling_unet import RollingUNet

NUM_CLASSES = 9  # GAPart classes; detection labels are 1..9 (0 is background)
IMAGE_MEAN = (0.485, 0.456, 0.406)
IMAGE_STD = (0.229, 0.224, 0.225)
LEVELS = ("p2", "p3", "p4", "p5")


def _conv_bn_relu(cin: int, cout: int, k: int = 3, stride: int = 1) -> nn.Sequential:
    return nn.Sequential(nn.Conv2d(cin, cout, k, stride=stride, padding=k // 2, bias=False),
                         nn.BatchNorm2d(cout), nn.ReLU(inplace=True))


class SegmentationNet(nn.Module):
    def __init__(self, cfg: Dict):
        super().__init__()
        self.cfg = cfg
        # train.autocast "bf16": the backbone, mixture model and pyramid under bfloat16 autocast;
        # the RPN and RoI heads stay float32 (torchvision's NMS has no bfloat16 kernel)
        self.autocast_features = False
        self.image_size = int(cfg["image_size"])
        if self.image_size % 32:
            raise ValueError(f"seg.image_size must be a multiple of 32, got {self.image_size}")
        widths = cfg["widths"]
        g = cfg["global_channels"]
        self.backbone = RollingUNet(widths, out_channels=g, norm_eps=cfg["norm_eps"])
        self.use_mpm = bool(cfg["mpm"])
        fused_in = g
        if self.use_mpm:
            self.mpm = MixtureProbabilityModel(g, cfg["components"], cfg["mpm_hidden"], cfg["prob_channels"])
            fused_in += cfg["prob_channels"]
        c = cfg["fused_channels"]
        self.fuse = _conv_bn_relu(fused_in, c)
        f = cfg["fpn_channels"]
        self.lateral2 = _conv_bn_relu(widths[2] + c, f)
        self.lateral3 = _conv_bn_relu(widths[3] + c, f)
        self.down4 = _conv_bn_relu(f, f, stride=2)
        self.register_buffer("mean", torch.tensor(IMAGE_MEAN).view(1, 3, 1, 1), persistent=False)
        self.register_buffer("std", torch.tensor(IMAGE_STD).view(1, 3, 1, 1), persistent=False)

        sizes = tuple(tuple(s) for s in cfg["anchor_sizes"])
        scale = self.image_size / 256.0  # anchor_sizes are given for a 256 px input
        sizes = tuple(tuple(int(round(x * scale)) for x in s) for s in sizes)
        ratios = tuple(float(r) for r in cfg.get("anchor_ratios", (0.5, 1.0, 2.0)))
        anchors = AnchorGenerator(sizes, (ratios,) * len(sizes))
        self.rpn = RegionProposalNetwork(
            anchors, RPNHead(f, anchors.num_anchors_per_location()[0]),
            fg_iou_thresh=0.7, bg_iou_thresh=0.3, batch_size_per_image=256, positive_fraction=0.5,
            pre_nms_top_n={"training": cfg["rpn_pre_nms_train"], "testing": cfg["rpn_pre_nms_test"]},
            post_nms_top_n={"training": cfg["rpn_post_nms_train"], "testing": cfg["rpn_post_nms_test"]},
            nms_thresh=0.7)
        box_pool = MultiScaleRoIAlign(["p2", "p3", "p4"], output_size=7, sampling_ratio=2)
        mask_pool = MultiScaleRoIAlign(["p2", "p3", "p4"], output_size=14, sampling_ratio=2)
        hd = cfg["box_head_dim"]
        layers = tuple(cfg["mask_head_layers"])
        self.roi_heads = RoIHeads(
            box_pool, TwoMLPHead(f * 7 * 7, hd), FastRCNNPredictor(hd, NUM_CLASSES + 1),
            fg_iou_thresh=0.5, bg_iou_thresh=0.5, batch_size_per_image=cfg["box_batch_per_image"],
            positive_fraction=0.25, bbox_reg_weights=None, score_thresh=cfg["score_threshold"],
            nms_thresh=0.5, detections_per_img=cfg["detections_per_image"],
            mask_roi_pool=mask_pool, mask_head=MaskRCNNHeads(f, layers, 1),
            mask_predictor=MaskRCNNPredictor(layers[-1], layers[-1], NUM_CLASSES + 1))

    def features(self, images: torch.Tensor) -> Dict[str, torch.Tensor]:
        """images (B, 3, S, S) RGB in [0, 1] -> the pyramid plus the mixture model's outputs."""
        x = (images - self.mean) / self.std
        b = self.backbone(x)
        g4 = F.avg_pool2d(b["global"], 4)
        parts = [g4]
        out: Dict[str, torch.Tensor] = {}
        if self.use_mpm:
            m = self.mpm(g4)
            parts.append(m["features"])
            out.update({"mpm_" + k: v for k, v in m.items() if k != "features"})
        fused = self.fuse(torch.cat(parts, dim=1))  # stride 4
        p2 = self.lateral2(torch.cat([b["stride4"], fused], dim=1))
        p3 = self.lateral3(torch.cat([b["stride8"], F.avg_pool2d(fused, 2)], dim=1))
        p4 = self.down4(p3)
        p5 = F.max_pool2d(p4, 2)
        out.update({"p2": p2, "p3": p3, "p4": p4, "p5": p5})
        return out

    def forward(self, images: torch.Tensor, targets: Optional[List[Dict[str, torch.Tensor]]] = None):
        """Training (targets given): (losses dict, features). Inference: a list of detections per
        image, each {boxes (N, 4) pixels, labels (N,) 1..9, scores (N,), masks (N, 1, 28, 28)
        probabilities in each box}; paste_masks() turns them into image masks."""
        s = images.shape[-1]
        # training may run on square crops of the input (seg.train_crop): same pixel scale
        if images.shape[-2] != s or (s != self.image_size and not (self.training and s % 32 == 0)):
            raise ValueError(f"SegmentationNet expects (B, 3, {self.image_size}, {self.image_size}), got "
                             f"{tuple(images.shape)}")
        if self.autocast_features:
            with torch.autocast("cpu", dtype=torch.bfloat16):
                feats = self.features(images)
            feats = {k: v.float() for k, v in feats.items()}
        else:
            feats = self.features(images)
        pyramid = OrderedDict((k, feats[k]) for k in LEVELS)
        image_list = ImageList(images, [(s, s)] * images.shape[0])
        proposals, rpn_losses = self.rpn(image_list, pyramid, targets)
        detections, roi_losses = self.roi_heads(pyramid, proposals, image_list.image_sizes, targets)
        if self.training:
            return {**rpn_losses, **roi_losses}, feats
        return detections, feats


def paste_masks(detection: Dict[str, torch.Tensor], net_size: int, height: int, width: int,
                threshold: float = 0.5):
    """Detections at the network's size -> boxes scaled to the view's (height, width) and boolean
    masks there (the 28x28 mask probabilities pasted into their boxes, then thresholded)."""
    boxes = detection["boxes"] * torch.tensor([width / net_size, height / net_size] * 2)
    if boxes.numel() == 0:
        return boxes, torch.zeros((0, height, width), dtype=torch.bool)
    return boxes, paste_masks_in_image(detection["masks"], boxes, (height, width))[:, 0] > threshold
