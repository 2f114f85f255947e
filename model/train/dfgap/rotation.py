"""Rotation from the x-axis and y-axis branches (Zhou et al.'s 6D representation, Gram-Schmidt):
x = a1 / |a1|, y = normalise(a2 - (x . a2) x), z = x cross y, R = [x y z] as columns."""

import torch


def gram_schmidt(a1: torch.Tensor, a2: torch.Tensor, eps: float = 1e-8) -> torch.Tensor:
    """(..., 3), (..., 3) -> (..., 3, 3) rotation matrices whose columns are x, y, z."""
    x = a1 / torch.clamp(a1.norm(dim=-1, keepdim=True), min=eps)
    y = a2 - (x * a2).sum(-1, keepdim=True) * x
    y = y / torch.clamp(y.norm(dim=-1, keepdim=True), min=eps)
    z = torch.cross(x, y, dim=-1)
    return torch.stack([x, y, z], dim=-1)
