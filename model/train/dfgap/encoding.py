"""3D keypoint encodings of the pose branch (paper section 4.2.4, eqs 15-20) and the ablation
alternatives of Table 5.

A 3D keypoint p = (x, y, z) in the camera frame becomes spherical coordinates (eq 15); the radius
is encoded by Gaussian radial basis functions (eq 16) and a linear map (eq 17); the two angles
jointly by the 16 real spherical harmonics up to degree 3 (eq 18) and a linear map (eq 19); the
two are concatenated (eq 20).
"""

import math
from typing import Tuple

import torch
from torch import nn

from .gelu import GELU

L_MAX = 3
NUM_SH = (L_MAX + 1) ** 2  # 16


def spherical_coordinates(p: torch.Tensor, eps: float = 1e-9) -> Tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Eq 15: (rho, theta, phi) of points (..., 3); theta = arccos(z / rho) in [0, pi],
    phi = atan2(y, x) in (-pi, pi] (the quadrant-aware arctan(y / x))."""
    x, y, z = p.unbind(-1)
    rho = torch.sqrt(x * x + y * y + z * z + eps)
    theta = torch.acos(torch.clamp(z / rho, -1.0, 1.0))
    phi = torch.atan2(y, x)
    return rho, theta, phi


def rbf(rho: torch.Tensor, centers: torch.Tensor, sigma: float) -> torch.Tensor:
    """Eq 16: exp(-(rho - c_i)^2 / (2 sigma^2)) for every centre; output (..., N_rbf)."""
    d = rho.unsqueeze(-1) - centers
    return torch.exp(-(d * d) / (2.0 * sigma * sigma))


def _legendre(l: int, m: int, x: torch.Tensor) -> torch.Tensor:
    """Associated Legendre P_l^m(x) without the Condon-Shortley phase, m >= 0, by the standard
    recurrences: P_m^m = (2m-1)!! (1-x^2)^(m/2), P_{m+1}^m = x (2m+1) P_m^m, then
    (l-m) P_l^m = x (2l-1) P_{l-1}^m - (l+m-1) P_{l-2}^m."""
    # clamped above 0: at the poles (cos theta rounds to 1 in float32 within ~3e-4 rad of the
    # optical axis) sqrt's gradient at 0 is infinite, and times the clamp's zero gives NaN
    s = torch.sqrt(torch.clamp(1.0 - x * x, min=1e-12))
    pmm = torch.ones_like(x)
    for i in range(1, m + 1):
        pmm = pmm * (2 * i - 1) * s
    if l == m:
        return pmm
    pm1 = x * (2 * m + 1) * pmm
    if l == m + 1:
        return pm1
    for ll in range(m + 2, l + 1):
        pll = (x * (2 * ll - 1) * pm1 - (ll + m - 1) * pmm) / (ll - m)
        pmm, pm1 = pm1, pll
    return pm1


def _norm(l: int, m: int) -> float:
    """N_l^m = sqrt((2l + 1) / (4 pi) * (l - m)! / (l + m)!)."""
    return math.sqrt((2 * l + 1) / (4 * math.pi) * math.factorial(l - m) / math.factorial(l + m))


def real_spherical_harmonics(theta: torch.Tensor, phi: torch.Tensor, l_max: int = L_MAX) -> torch.Tensor:
    """Eq 18: the (l_max + 1)^2 real spherical harmonics, ordered by l then m = -l..l; (..., 16).
    Y_l^m = sqrt(2) N P_l^m(cos theta) cos(m phi) for m > 0, Y_l^-m = sqrt(2) N P_l^m sin(m phi),
    Y_l^0 = N P_l^0(cos theta)."""
    ct = torch.cos(theta)
    out = []
    for l in range(l_max + 1):
        row = {}
        for m in range(0, l + 1):
            p = _legendre(l, m, ct)
            if m == 0:
                row[0] = _norm(l, 0) * p
            else:
                k = math.sqrt(2.0) * _norm(l, m) * p
                row[m] = k * torch.cos(m * phi)
                row[-m] = k * torch.sin(m * phi)
        out.extend(row[m] for m in range(-l, l + 1))
    return torch.stack(out, dim=-1)


class KeypointEncoding(nn.Module):
    """Eqs 15-20 and the Table 5 alternatives.

    kind: "sh" (RBF radius + spherical harmonics, the paper's), "cos_spherical" (cosine
    features of (rho, theta, phi)), "cos_xyz" (cosine features of x, y, z) or "mlp" (an MLP on
    x, y, z). Output: (..., d_rho + d_ang) with d_rho = 32 and d_ang = d_theta + d_phi = 64 by
    default (the paper's 96).
    """

    def __init__(self, kind: str = "sh", n_rbf: int = 16, rbf_range: Tuple[float, float] = (0.0, 10.0),
                 rbf_sigma: float = 1.0, d_rho: int = 32, d_ang: int = 64, n_freq: int = 8):
        super().__init__()
        if kind not in ("sh", "cos_spherical", "cos_xyz", "mlp"):
            raise ValueError(f"unknown keypoint encoding '{kind}'")
        self.kind = kind
        self.out_dim = d_rho + d_ang
        self.rbf_sigma = rbf_sigma
        self.register_buffer("centers", torch.linspace(rbf_range[0], rbf_range[1], n_rbf))
        self.register_buffer("freqs", 2.0 ** torch.arange(n_freq, dtype=torch.float32))
        if kind == "sh":
            self.w_rho = nn.Linear(n_rbf, d_rho, bias=False)  # eq 17
            self.w_sh = nn.Linear(NUM_SH, d_ang, bias=False)  # eq 19
        elif kind in ("cos_spherical", "cos_xyz"):
            self.proj = nn.Linear(3 * 2 * n_freq, self.out_dim)
        else:
            self.mlp = nn.Sequential(nn.Linear(3, 64), GELU(), nn.Linear(64, self.out_dim))

    def _cosine(self, v: torch.Tensor) -> torch.Tensor:
        a = v.unsqueeze(-1) * self.freqs  # (..., 3, F)
        return torch.cat([torch.cos(a), torch.sin(a)], dim=-1).flatten(-2)

    def forward(self, p: torch.Tensor) -> torch.Tensor:
        if self.kind == "sh":
            rho, theta, phi = spherical_coordinates(p)
            f_rho = self.w_rho(rbf(rho, self.centers, self.rbf_sigma))
            f_ang = self.w_sh(real_spherical_harmonics(theta, phi))
            return torch.cat([f_rho, f_ang], dim=-1)  # eq 20
        if self.kind == "cos_spherical":
            rho, theta, phi = spherical_coordinates(p)
            return self.proj(self._cosine(torch.stack([rho, theta, phi], dim=-1)))
        if self.kind == "cos_xyz":
            return self.proj(self._cosine(p))
        return self.mlp(p)
