"""The mixture probability model of the segmentation stage (paper section 4.1.2, eqs 1-4).

From the backbone's global features, with normalised pixel coordinates appended (the
"coordinate encoding"), one branch per parameter predicts for K components: the centre mu
(through exp, so positive; coordinates are normalised to [0, 1]), the variance sigma^2 (through
a sigmoid, in (0, 1)), the correlation rho (through tanh, in (-1, 1)), per-pixel mixture weights
pi, and a per-pixel background probability P_bg. The density map P = [pi_k p_k(x, y)]_k ++ P_bg
goes through a convolution to probability features F_prob.
"""

import math
from typing import Dict

import torch
from torch import nn


def coordinate_grid(h: int, w: int, device=None, dtype=torch.float32) -> torch.Tensor:
    """Pixel-centre coordinates normalised to [0, 1]: (2, h, w) with x then y."""
    ys = (torch.arange(h, device=device, dtype=dtype) + 0.5) / h
    xs = (torch.arange(w, device=device, dtype=dtype) + 0.5) / w
    gy, gx = torch.meshgrid(ys, xs, indexing="ij")
    return torch.stack([gx, gy], dim=0)


def gaussian_log_density(grid: torch.Tensor, mu: torch.Tensor, sigma: torch.Tensor, rho: torch.Tensor) -> torch.Tensor:
    """Eqs 1-3 in log form. grid (2, H, W); mu, sigma (B, K, 2) as (x, y); rho (B, K).
    Returns log p (B, K, H, W):

    d_x = (x - mu_x) / sigma_x, d_y likewise (eq 1);
    z = (d_x^2 + d_y^2 - 2 rho d_x d_y) / (2 (1 - rho^2)) (eq 2);
    p = exp(-z) / (2 pi sigma_x sigma_y sqrt(1 - rho^2)) (eq 3).

    The log is what the pixel-label distribution of eq 7 needs: far from every centre all
    densities underflow to 0 in float32 and their ratios (and gradients) become 0/0.
    """
    x = grid[0][None, None]
    y = grid[1][None, None]
    mx, my = mu[..., 0, None, None], mu[..., 1, None, None]
    sx, sy = sigma[..., 0, None, None], sigma[..., 1, None, None]
    r = rho[..., None, None]
    dx = (x - mx) / sx
    dy = (y - my) / sy
    one_minus = 1.0 - r * r
    z = (dx * dx + dy * dy - 2.0 * r * dx * dy) / (2.0 * one_minus)
    return -z - torch.log(2.0 * math.pi * sx * sy * torch.sqrt(one_minus))


def gaussian_density(grid: torch.Tensor, mu: torch.Tensor, sigma: torch.Tensor, rho: torch.Tensor) -> torch.Tensor:
    """Eq 3's p (B, K, H, W): exp of gaussian_log_density."""
    return torch.exp(gaussian_log_density(grid, mu, sigma, rho))


class MixtureProbabilityModel(nn.Module):
    """Eqs 1-4 on top of the backbone's features (B, C, H, W) -> F_prob (B, C_prob, H, W)."""

    def __init__(self, in_channels: int, components: int = 16, hidden: int = 32, out_channels: int = 16,
                 rho_max: float = 0.95):
        super().__init__()
        self.k = components
        self.rho_max = rho_max
        self.encode = nn.Sequential(nn.Conv2d(in_channels + 2, hidden, 3, padding=1), nn.ReLU(inplace=True))
        self.mu = nn.Linear(hidden, 2 * components)
        self.sigma2 = nn.Linear(hidden, 2 * components)
        self.rho = nn.Linear(hidden, components)
        self.pi = nn.Conv2d(hidden, components, 1)
        self.bg = nn.Conv2d(hidden, 1, 1)
        self.fuse = nn.Sequential(nn.Conv2d(components + 1, out_channels, 3, padding=1), nn.ReLU(inplace=True))

    def forward(self, feats: torch.Tensor) -> Dict[str, torch.Tensor]:
        b, _, h, w = feats.shape
        grid = coordinate_grid(h, w, feats.device, feats.dtype)
        e = self.encode(torch.cat([feats, grid[None].expand(b, -1, -1, -1)], dim=1))
        pooled = e.mean(dim=(2, 3))
        # positive through exp; the argument is capped at 1 (centres lie in [0, 1]) so that a
        # diverging branch cannot reach inf, where the density's gradient is 0 * inf
        mu = torch.exp(torch.clamp(self.mu(pooled), max=1.0)).view(b, self.k, 2)
        sigma2 = torch.sigmoid(self.sigma2(pooled)).view(b, self.k, 2)  # (0, 1)
        sigma = torch.sqrt(sigma2 + 1e-6)
        rho = self.rho_max * torch.tanh(self.rho(pooled))  # (-1, 1), kept off the poles
        pi_logits = self.pi(e)
        pi = torch.softmax(pi_logits, dim=1)
        p_bg = torch.sigmoid(self.bg(e))
        log_density = gaussian_log_density(grid, mu, sigma, rho)
        density = torch.exp(log_density)
        p = pi * density  # eq 4
        prob_map = torch.cat([p, p_bg], dim=1)
        return {
            "features": self.fuse(prob_map),
            "density": density,
            "mixture": p,
            "log_mixture": torch.log_softmax(pi_logits, dim=1) + log_density,  # log p_{i,k}
            "background": p_bg,
            "mu": mu,
            "sigma": sigma,
            "rho": rho,
            "pi_logits": pi_logits,
        }
