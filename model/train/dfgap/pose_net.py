"""The pose network of section 4.2: one part crop I_k in, its 6D pose (R_k, T_k) out.

Data flow (B crops, N keypoints, D the ViT width, G = pose.geom_dim):

* Global feature F_k (4.2.1): the ViT's CLS feature concatenated with a small MLP of the crop
  geometry g = (x_c, y_c, s_x, s_y) on the normalised camera plane (crop.py) fed as
  (x_c, y_c, log s_x, log s_y), plus a learned embedding of the part class when
  pose.class_input (the segmentation stage gives the class, and the canonical frame conventions
  are defined per class, e.g. +x is a door's hinge axis but a drawer's pull-out axis). Resizing
  crops to one size removes the apparent size that carries depth, so F_k needs g.
* Keypoints (4.2.2): an MLP on F_k gives N points in [0, 1]^2 crop coordinates through a
  sigmoid (trained by eqs 8-9). Its last layer starts at a 4x4 grid (bias = logit of the grid,
  near-zero weights), so keypoints start spread out and the geometry term (eq 12), whose
  denominator is the keypoints' distance, starts well conditioned. pose.keypoints False: the
  keypoints are that fixed 4x4 grid.
* Keypoint depth (4.2.3): ViT patch features sampled bilinearly at the keypoints
  (losses.sample_map), with F_k and the keypoint's own position, through an MLP to a relative
  depth dz_i; z_i = reference_depth * exp(dz_i), dz_i = 3 tanh(raw / 3). The exponential keeps
  depth positive and makes the head predict a ratio to the predetermined depth (the paper's
  "relative distance to a predetermined depth") whose error matters proportionally at any
  distance; the soft bound keeps z_i in [ref e^-3, ref e^3] (0.2-80 m for ref 4 m) so no
  early-training output overflows. The last layer starts at zero: every keypoint at reference
  depth. pose.depth False: no head, every keypoint at reference depth.
* 3D keypoints: P_i = z_i (x_n, y_n, 1), (x_n, y_n) the keypoint on the normalised camera plane.
* Encoding (4.2.4): KeypointEncoding (eqs 15-20, or a Table 5 variant) of each P_i, then the
  N encodings are flattened in keypoint order and projected by a linear layer + GELU to
  pose.enc_proj. Flatten, not mean: keypoint slot i is the same learned keypoint in every crop,
  so the flattened vector keeps which keypoint sits where and at what depth, i.e. the
  arrangement that carries the orientation; a mean of the encodings equals the encoding map
  applied to the mean harmonics, blind to that arrangement. pose.encoding "none": left out.
* Branches: three MLPs on [F_k, encoding]: x axis (3), y axis (3) -> Gram-Schmidt R
  (rotation.py); translation (du, dv, log(z / reference_depth)) relative to the crop, lifted to
  t in metres by crop.lift_translation (its last layer starts at zero: the crop centre at
  reference depth).
* Uncertainty: an MLP on the detached branch input gives log-variances of the rotation error
  (radians^2) and of the translation error (metres^2); trained by a Gaussian NLL on detached
  errors (pose_losses.uncertainty_nll) it learns to rate a pose without reshaping the features.

forward(crops (B, 3, S, S), geometry (B, 4), classes (B,) long, unused and optional when
pose.class_input is False) -> dict; geometry carries all the intrinsics the network needs
(crop.CropBox.geometry). The full graph needs grid_sample (ONNX opset 16); the ViT alone exports
at opset 13.
"""

import math
from typing import Dict, Optional

import torch
from torch import nn

from .crop import crop_to_plane, lift_translation
from .encoding import KeypointEncoding
from .gelu import GELU
from .losses import sample_map
from .rotation import gram_schmidt
from .symmetry import NUM_CLASSES
from .vit import ViT

GRID = 4  # the fixed / initial keypoint grid is GRID x GRID
DEPTH_BOUND = 3.0


def keypoint_grid(n: int = GRID) -> torch.Tensor:
    """(n*n, 2) crop coordinates of an n x n grid of cell centres, row-major (x fastest)."""
    c = (torch.arange(n, dtype=torch.float32) + 0.5) / n
    yy, xx = torch.meshgrid(c, c, indexing="ij")
    return torch.stack([xx.reshape(-1), yy.reshape(-1)], dim=-1)


def mlp(i: int, h: int, o: int) -> nn.Sequential:
    return nn.Sequential(nn.Linear(i, h), GELU(), nn.Linear(h, h), GELU(), nn.Linear(h, o))


class PoseNet(nn.Module):
    def __init__(self, cfg: Dict):
        super().__init__()
        self.cfg = dict(cfg)
        self.use_keypoints = bool(cfg["keypoints"])
        self.use_depth = bool(cfg["depth"])
        self.use_encoding = cfg["encoding"] != "none"
        self.reference_depth = float(cfg["reference_depth"])
        d, gd, hid = int(cfg["vit_dim"]), int(cfg["geom_dim"]), int(cfg["branch_hidden"])
        self.vit = ViT(cfg["crop_size"], cfg["patch"], d, cfg["vit_depth"], cfg["vit_heads"],
                       cfg["vit_mlp_ratio"], cfg["vit_layerscale"])
        self.geom_in = nn.Linear(4, gd)
        self.class_embed = nn.Embedding(NUM_CLASSES, gd) if cfg["class_input"] else None
        self.geom_out = nn.Sequential(GELU(), nn.Linear(gd, gd), GELU())
        gdim = d + gd
        if self.use_keypoints:
            self.num_keypoints = int(cfg["num_keypoints"])
            self.kp_head = nn.Sequential(nn.Linear(gdim, hid), GELU(), nn.Linear(hid, 2 * self.num_keypoints))
            self._init_keypoints()
        else:
            self.num_keypoints = GRID * GRID
            self.register_buffer("grid", keypoint_grid())
        if self.use_depth:
            dh = int(cfg["depth_hidden"])
            self.depth_head = nn.Sequential(nn.Linear(d + gdim + 2, dh), GELU(), nn.Linear(dh, dh), GELU(),
                                            nn.Linear(dh, 1))
            nn.init.zeros_(self.depth_head[-1].weight)
            nn.init.zeros_(self.depth_head[-1].bias)
        feat = gdim
        if self.use_encoding:
            self.encoding = KeypointEncoding(cfg["encoding"], cfg["n_rbf"], tuple(cfg["rbf_range"]), cfg["rbf_sigma"],
                                             cfg["d_rho"], cfg["d_ang"])
            self.enc_proj = nn.Sequential(nn.Linear(self.num_keypoints * self.encoding.out_dim, cfg["enc_proj"]),
                                          GELU())
            feat += int(cfg["enc_proj"])
        self.x_branch = mlp(feat, hid, 3)
        self.y_branch = mlp(feat, hid, 3)
        self.t_branch = mlp(feat, hid, 3)
        nn.init.zeros_(self.t_branch[-1].weight)
        nn.init.zeros_(self.t_branch[-1].bias)
        # pose.side_classes: which side a door's hinge is on is a 180 deg turn about z that an
        # L2 loss averages into in-between answers; the rotation branches learn the pose up to
        # that turn and this logit says whether to take the turned one
        self.side_classes = [int(c) for c in cfg.get("side_classes", [])]
        self.side_head = mlp(feat, hid, 1) if self.side_classes else None
        uh = int(cfg["uncertainty_hidden"])
        self.uncertainty = nn.Sequential(nn.Linear(feat, uh), GELU(), nn.Linear(uh, 2))
        with torch.no_grad():  # start near typical errors: 0.3 rad, 0.1 m
            self.uncertainty[-1].weight.mul_(0.1)
            self.uncertainty[-1].bias.copy_(torch.tensor([2 * math.log(0.3), 2 * math.log(0.1)]))

    def _init_keypoints(self) -> None:
        n = self.num_keypoints
        side = max(1, int(math.ceil(math.sqrt(n))))
        start = keypoint_grid(side)[:n]
        last = self.kp_head[-1]
        with torch.no_grad():
            last.weight.mul_(0.01)
            last.bias.copy_(torch.logit(start).reshape(-1))

    def forward(self, crops: torch.Tensor, geometry: torch.Tensor,
                classes: Optional[torch.Tensor] = None) -> Dict[str, torch.Tensor]:
        b = crops.shape[0]
        if self.class_embed is not None and classes is None:
            raise ValueError("this PoseNet takes the part classes (pose.class_input)")
        cls_feat, patches = self.vit(crops)
        g_in = torch.cat([geometry[:, :2], torch.log(geometry[:, 2:4])], dim=1)
        g = self.geom_in(g_in)
        if self.class_embed is not None:
            g = g + self.class_embed(classes)
        global_feat = torch.cat([cls_feat, self.geom_out(g)], dim=1)
        n = self.num_keypoints
        if self.use_keypoints:
            kp = torch.sigmoid(self.kp_head(global_feat)).reshape(b, n, 2)
        else:
            kp = self.grid.unsqueeze(0).expand(b, n, 2)
        plane = crop_to_plane(kp, geometry)
        if self.use_depth:
            f = sample_map(patches, kp)
            inp = torch.cat([f, global_feat.unsqueeze(1).expand(b, n, global_feat.shape[1]), kp], dim=-1)
            dz = DEPTH_BOUND * torch.tanh(self.depth_head(inp).squeeze(-1) / DEPTH_BOUND)
        else:
            dz = torch.zeros_like(kp[..., 0])
        z = self.reference_depth * torch.exp(dz)
        points = torch.cat([plane * z.unsqueeze(-1), z.unsqueeze(-1)], dim=-1)
        feat = global_feat
        if self.use_encoding:
            enc = self.encoding(points).reshape(b, -1)
            feat = torch.cat([global_feat, self.enc_proj(enc)], dim=1)
        x_axis, y_axis = self.x_branch(feat), self.y_branch(feat)
        trans = self.t_branch(feat)
        log_var = self.uncertainty(feat.detach())
        R_raw = gram_schmidt(x_axis, y_axis)
        side = {}
        R = R_raw
        if self.side_head is not None:
            logit = self.side_head(feat).squeeze(-1)
            if classes is None:
                raise ValueError("pose.side_classes needs the part classes")
            # a comparison against each side class, not torch.isin: ONNX has no isin (the bench's pose_full)
            sided = (classes[:, None] == torch.tensor(self.side_classes, device=classes.device)[None, :]).any(-1)
            turn = (logit > 0) & sided
            sign = torch.where(turn, -1.0, 1.0).to(R_raw.dtype)
            R = torch.cat([R_raw[..., :2] * sign[:, None, None], R_raw[..., 2:]], dim=-1)  # R Rz(pi) where turned
            side = {"side_logit": logit}
        return {
            **side, "R_raw": R_raw,
            "R": R, "x_axis": x_axis, "y_axis": y_axis,
            "trans": trans, "t": lift_translation(trans, geometry, self.reference_depth),
            "keypoints": kp, "keypoint_plane": plane, "keypoint_dz": dz, "keypoint_depth": z, "points_3d": points,
            "log_var_rot": log_var[:, 0], "log_var_t": log_var[:, 1],
        }
