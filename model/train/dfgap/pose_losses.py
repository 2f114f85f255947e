"""Losses of the pose stage that losses.py does not already have: eq 14 (edge-aware depth term),
the symmetry-aware rotation loss, the translation loss, the uncertainty NLL, and the gradient map
G_k of eq 8.

Eq 14, L_edge = 1/N sum_i omega_i (|d_x z_i| + |d_y z_i|). The paper names omega_i "an edge
weight" and alpha "the rate of edge weight decay" without writing omega_i out; the reading taken
here is the edge-aware smoothness weight of self-supervised depth estimation,
omega_i = exp(-alpha G(p_i)), G the normalised image gradient map of eq 8 sampled at keypoint i:
depth may change freely across image edges (omega -> e^-alpha) and is asked to be smooth inside
flat image regions (omega -> 1). The depth gradient (d_x z_i, d_y z_i) at a keypoint is not
observed (keypoints are sparse), so it is estimated from the neighbouring keypoints as the
weighted least-squares slope of a plane through z_i: minimise
sum_j w_ij (z_j - z_i - g . (p_j - p_i))^2 over g, with eq 13's neighbour weight
w_ij = exp(-|p_i - p_j|^2 / tau) (tau = 0.01 in crop units), solved in closed form as a 2x2
system with a small ridge (a keypoint without neighbours gets g ~ 0, no penalty). g is in metres
per crop width. Keypoint positions are detached: eq 14 trains the depth, and letting it move
keypoints would reward spreading them apart to flatten the slope estimate.

Rotation: min over the class's symmetry set S of |x_pred - (R_gt S)_x|^2 + |y_pred - (R_gt S)_y|^2
with x_pred, y_pred the first two columns of the Gram-Schmidt rotation (so the loss is 0 exactly
when R_pred is some R_gt S); the minimum matches the evaluator's symmetric rotation error. The
12-step sets of the rotationally symmetric classes are used as listed (discrete), as the
evaluator does.

Translation: smooth-L1 (beta 0.01) on the crop-relative targets (du, dv, log(z / ref)) of
crop.translation_targets, summed over the three. They are scale-free (a unit of du is one crop
side, a unit of log z is a factor e of depth), so small and large parts and near and far ones
weigh alike, unlike an error in metres which would be dominated by the far, large parts.

Uncertainty: the error e >= 0 is treated as the magnitude of a zero-mean Gaussian residual of
variance sigma^2 = exp(s); NLL = 1/2 (e^2 exp(-s) + s), minimised at s = log e^2, so sigma
estimates the RMS error. e is detached: the head rates the pose, it does not change it.
"""

from typing import Dict

import cv2
import numpy as np
import torch
from torch.nn import functional as F

from .losses import sample_map
from .symmetry import padded_sets, symmetric_geodesic

NEIGHBOUR_TAU = 0.01
RIDGE = 1e-3
TRANS_BETA = 0.01
_GRAY = np.array([0.299, 0.587, 0.114], np.float32)


def gradient_map(image: np.ndarray, eps: float = 1e-6) -> np.ndarray:
    """Eq 8's G_k: the Sobel (3x3) gradient magnitude of the masked crop's luminance, divided by
    its maximum, so in [0, 1] (all zero for a flat crop). image (S, S, 3) float in [0, 1]
    (crop.crop_part's second output) -> (S, S) float32."""
    gray = np.ascontiguousarray(image @ _GRAY, dtype=np.float32)
    gx = cv2.Sobel(gray, cv2.CV_32F, 1, 0, ksize=3, borderType=cv2.BORDER_REPLICATE)
    gy = cv2.Sobel(gray, cv2.CV_32F, 0, 1, ksize=3, borderType=cv2.BORDER_REPLICATE)
    mag = np.sqrt(gx * gx + gy * gy)
    return mag / (float(mag.max()) + eps)


def keypoint_depth_gradient(depth: torch.Tensor, keypoints: torch.Tensor, tau: float = NEIGHBOUR_TAU,
                            ridge: float = RIDGE) -> torch.Tensor:
    """(B, N) depths at (B, N, 2) keypoints -> (B, N, 2) weighted least-squares slopes
    (d_x z_i, d_y z_i) from the neighbours j != i (see the module docstring)."""
    n = depth.shape[1]
    d = keypoints[:, None, :, :] - keypoints[:, :, None, :]  # [b, i, j] = p_j - p_i
    dz = depth[:, None, :] - depth[:, :, None]  # [b, i, j] = z_j - z_i
    w = torch.exp(-(d * d).sum(-1) / tau) * (1 - torch.eye(n, dtype=depth.dtype, device=depth.device))
    a = (w * d[..., 0] * d[..., 0]).sum(-1)
    b = (w * d[..., 0] * d[..., 1]).sum(-1)
    c = (w * d[..., 1] * d[..., 1]).sum(-1)
    lam = ridge * 0.5 * (a + c) + 1e-12
    a, c = a + lam, c + lam
    rx = (w * d[..., 0] * dz).sum(-1)
    ry = (w * d[..., 1] * dz).sum(-1)
    det = a * c - b * b
    return torch.stack([(c * rx - b * ry) / det, (a * ry - b * rx) / det], dim=-1)


def edge_aware_depth_loss(depth: torch.Tensor, keypoints: torch.Tensor, gradient: torch.Tensor,
                          alpha: float) -> torch.Tensor:
    """Eq 14. depth (B, N) metres, keypoints (B, N, 2) crop coordinates, gradient (B, 1, S, S)
    the map of eq 8."""
    kp = keypoints.detach()
    omega = torch.exp(-alpha * sample_map(gradient, kp)[..., 0])
    g = keypoint_depth_gradient(depth, kp)
    return (omega * g.abs().sum(-1)).mean()


def depth_target_loss(depth: torch.Tensor, keypoints: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """pose.depth_target "gt": smooth-L1 on log(z / z_gt) at the keypoints that fall on geometry,
    z_gt read from the crop's ground-truth depth (B, 1, S, S; 0 where no surface) at the nearest
    pixel, since a bilinear read would blend surface and void. A training-only target: inference
    stays depth-free; it removes the constant-depth minimum that eqs 10-14 leave."""
    b, n = keypoints.shape[:2]
    s = target.shape[-1]
    ij = (keypoints * s).long().clamp(0, s - 1)
    flat = target.reshape(b, -1)
    z_gt = torch.gather(flat, 1, ij[..., 1] * s + ij[..., 0])
    valid = z_gt > 0
    if not bool(valid.any()):
        return depth.sum() * 0.0
    err = torch.log(depth[valid]) - torch.log(z_gt[valid])
    return F.smooth_l1_loss(err, torch.zeros_like(err), beta=0.05)


def symmetric_rotation_loss(R_pred: torch.Tensor, R_gt: torch.Tensor, cls: torch.Tensor) -> torch.Tensor:
    """(B, 3, 3), (B, 3, 3), (B,) long -> scalar: mean over the batch of the minimum over the
    class's symmetry set of the squared distance of the x and y columns."""
    sets = padded_sets(R_gt.dtype).to(R_gt.device)[cls]  # (B, 24, 3, 3)
    target = torch.matmul(R_gt[:, None], sets)
    diff = R_pred[:, None, :, :2] - target[..., :2]
    return (diff * diff).sum(dim=(-2, -1)).min(dim=1).values.mean()


def side_resolved_rotation_loss(R_pred: torch.Tensor, R_gt: torch.Tensor, cls: torch.Tensor,
                                logit: torch.Tensor, side_classes) -> Dict[str, torch.Tensor]:
    """pose.side_classes: for those classes the rotation loss is the smaller of the losses to the
    truth and to the truth turned 180 deg about z, and the side logit learns which one the
    prediction matched (BCE, target detached): positive = take R Rz(pi)."""
    sets = padded_sets(R_gt.dtype).to(R_gt.device)[cls]
    turned_gt = torch.cat([-R_gt[..., :2], R_gt[..., 2:]], dim=-1)

    def per_sample(target_R):
        target = torch.matmul(target_R[:, None], sets)
        diff = R_pred[:, None, :, :2] - target[..., :2]
        return (diff * diff).sum(dim=(-2, -1)).min(dim=1).values

    plain, turned = per_sample(R_gt), per_sample(turned_gt)
    sided = torch.isin(cls, torch.tensor(list(side_classes), device=cls.device))
    rot = torch.where(sided, torch.minimum(plain, turned), plain).mean()
    if bool(sided.any()):
        want = (turned < plain).to(logit.dtype).detach()
        side = F.binary_cross_entropy_with_logits(logit[sided], want[sided])
    else:
        side = logit.sum() * 0.0
    return {"rot": rot, "side": side}


def translation_loss(trans_pred: torch.Tensor, trans_target: torch.Tensor, beta: float = TRANS_BETA) -> torch.Tensor:
    """(B, 3), (B, 3) -> scalar: smooth-L1 summed over (du, dv, dz), mean over the batch."""
    return F.smooth_l1_loss(trans_pred, trans_target, beta=beta, reduction="none").sum(-1).mean()


def uncertainty_nll(log_var: torch.Tensor, error: torch.Tensor) -> torch.Tensor:
    """(B,), (B,) -> scalar: mean of 1/2 (e^2 exp(-s) + s) with e detached."""
    e = error.detach()
    return (0.5 * (e * e * torch.exp(-log_var) + log_var)).mean()


def pose_errors(R_pred: torch.Tensor, t_pred: torch.Tensor, R_gt: torch.Tensor, t_gt: torch.Tensor,
                cls: torch.Tensor):
    """The evaluator's errors, detached: symmetric rotation angle (radians) and |t_pred - t_gt|
    (metres), each (B,)."""
    with torch.no_grad():
        return symmetric_geodesic(R_pred, R_gt, cls), (t_pred - t_gt).norm(dim=-1)
