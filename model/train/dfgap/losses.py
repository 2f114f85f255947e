"""Losses of the paper's two self-supervised and probabilistic parts (eqs 5-13).

Conventions: image coordinates normalised to [0, 1]; mixture component k supervises ground-truth
part k (parts in instance order; components beyond the part count get no eq-5 term and are
driven to zero weight by eq 6).
"""

import torch
from torch.nn import functional as F


def mixture_param_loss(mu: torch.Tensor, sigma: torch.Tensor, centers: torch.Tensor, valid: torch.Tensor,
                       weight: torch.Tensor = None) -> torch.Tensor:
    """Eq 5: sum_k lambda_k |mu_k - c_k|^2 / (2 sigma_k^2) + log sigma_k, per axis.
    mu, sigma, centers (B, K, 2); valid (B, K) marks components that have a part."""
    lam = torch.ones_like(valid, dtype=mu.dtype) if weight is None else weight
    per = ((mu - centers) ** 2 / (2 * sigma ** 2) + torch.log(sigma)).sum(-1) * lam
    return (per * valid).sum() / valid.sum().clamp(min=1)


def mixture_weight_loss(pi_logits: torch.Tensor, pi_gt: torch.Tensor, temperature: float = 1.0) -> torch.Tensor:
    """Eq 6: KL between the ground-truth mixture ratios (each part's share of the part pixels) and
    softmax(spatially averaged pi / T). Written as KL(gt || pred): the paper's order diverges
    wherever a component has no part (gt 0). pi_logits (B, K, H, W); pi_gt (B, K) sums to 1."""
    log_pred = F.log_softmax(pi_logits.mean(dim=(2, 3)) / temperature, dim=1)
    return F.kl_div(log_pred, pi_gt, reduction="batchmean")


def focal_loss(prob: torch.Tensor, target: torch.Tensor, alpha: float = 0.25, gamma: float = 2.0,
               eps: float = 1e-6, reduction: str = "mean") -> torch.Tensor:
    """Eq 7: -alpha (1 - S)^gamma log S, S the probability given to each pixel's true label.
    prob (B, C, H, W) sums to 1 over C; target (B, H, W) integer labels. reduction "none" gives
    the (B, H, W) map (for masking ignored pixels)."""
    s = prob.gather(1, target[:, None]).squeeze(1).clamp(min=eps)
    per_pixel = -alpha * (1 - s) ** gamma * torch.log(s)
    return per_pixel if reduction == "none" else per_pixel.mean()


def sample_map(image_map: torch.Tensor, points: torch.Tensor) -> torch.Tensor:
    """Bilinear samples of (B, C, H, W) at points (B, N, 2) in [0, 1] (x, y): (B, N, C)."""
    grid = points[:, :, None, :] * 2 - 1
    out = F.grid_sample(image_map, grid, mode="bilinear", align_corners=False)
    return out[..., 0].permute(0, 2, 1)


def keypoint_gradient_loss(gradient_map: torch.Tensor, keypoints: torch.Tensor) -> torch.Tensor:
    """Eq 8: mean over keypoints of 1 - G(p), G the image gradient normalised to (0, 1)."""
    return (1 - sample_map(gradient_map, keypoints)).mean()


def _pairs(n: int, device):
    i, j = torch.triu_indices(n, n, offset=1, device=device)
    return i, j


def keypoint_spread_loss(keypoints: torch.Tensor, delta: float) -> torch.Tensor:
    """Eq 9: 1/(N(N-1)) sum_{i != j} max(0, delta - |p_i - p_j|)^2 (each pair counted twice)."""
    n = keypoints.shape[1]
    i, j = _pairs(n, keypoints.device)
    d = (keypoints[:, i] - keypoints[:, j]).norm(dim=-1)
    return (2 * F.relu(delta - d) ** 2).sum(-1).mean() / (n * (n - 1))


def geometry_loss(points_3d: torch.Tensor, plane_2d: torch.Tensor, eps: float = 1e-6) -> torch.Tensor:
    """Eqs 10-12: r_ij = |P_i - P_j| / (|n_i - n_j| + eps) against the mean keypoint depth,
    n the keypoints on the normalised camera plane; mean over pairs i < j."""
    n = points_3d.shape[1]
    i, j = _pairs(n, points_3d.device)
    r = (points_3d[:, i] - points_3d[:, j]).norm(dim=-1) / ((plane_2d[:, i] - plane_2d[:, j]).norm(dim=-1) + eps)
    zbar = points_3d[..., 2].mean(-1, keepdim=True)
    return (r - zbar).abs().mean()


def depth_smoothness_loss(depth: torch.Tensor, keypoints: torch.Tensor, delta: float = 1e-3,
                          tau: float = 0.01) -> torch.Tensor:
    """Eq 13: mean over pairs i < j of w_ij |log(z_i + delta) - log(z_j + delta)|, with
    w_ij = exp(-|p_i - p_j|^2 / tau) so that keypoints close in the image keep close depths."""
    n = depth.shape[1]
    i, j = _pairs(n, depth.device)
    ell = torch.log(depth + delta)
    w = torch.exp(-((keypoints[:, i] - keypoints[:, j]) ** 2).sum(-1) / tau)
    return (w * (ell[:, i] - ell[:, j]).abs()).mean()
