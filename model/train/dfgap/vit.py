"""The pose stage's backbone: a DINOv2-style vision transformer with 14-pixel patches (section
4.2.1 extracts the global feature F_k of the part image I_k with DINOv2 ViT-S/14).

Layout as in DINOv2: a stride-14 convolution embeds patches, a learned CLS token is prepended,
learned position embeddings are added (one per token of the configured input size, so no
interpolation is needed at run time), then pre-norm blocks x + ls1 * MHSA(LN(x)) and
x + ls2 * MLP(LN(x)) with exact GELU and LayerScale (a learned per-channel gain on each residual
branch), and a final LayerNorm (eps 1e-6 throughout). ViT-S/14 is dim 384, depth 12, heads 6,
MLP ratio 4.

No pretrained weights can be fetched on this project's machines, so the network trains from
scratch; LayerScale therefore starts at `layerscale` (0.1, CaiT's value for shallow networks)
rather than DINOv2's 1e-5, which only suits fine-tuning a pretrained model.

Attention is written out (linear q/k/v, matmul, softmax, matmul) with no fused kernels so the
graph exports to ONNX opset 13 with torch 1.13 and maps onto plain GEMMs in the C++ engine.
"""

import math
from typing import Tuple

import torch
from torch import nn
from torch.nn import functional as F

from .gelu import gelu


class Attention(nn.Module):
    def __init__(self, dim: int, heads: int):
        super().__init__()
        if dim % heads:
            raise ValueError(f"ViT dim {dim} is not divisible by {heads} heads")
        self.heads = heads
        self.head_dim = dim // heads
        self.scale = 1.0 / math.sqrt(self.head_dim)
        self.qkv = nn.Linear(dim, 3 * dim)
        self.proj = nn.Linear(dim, dim)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        b, n, d = x.shape
        qkv = self.qkv(x).reshape(b, n, 3, self.heads, self.head_dim).permute(2, 0, 3, 1, 4)
        q, k, v = qkv[0], qkv[1], qkv[2]  # (B, heads, N, head_dim)
        attn = F.softmax(torch.matmul(q * self.scale, k.transpose(-2, -1)), dim=-1)
        out = torch.matmul(attn, v).transpose(1, 2).reshape(b, n, d)
        return self.proj(out)


class LayerScale(nn.Module):
    def __init__(self, dim: int, init: float):
        super().__init__()
        self.gamma = nn.Parameter(torch.full((dim,), float(init)))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x * self.gamma


class Block(nn.Module):
    def __init__(self, dim: int, heads: int, mlp_ratio: float, layerscale: float):
        super().__init__()
        hidden = int(round(dim * mlp_ratio))
        self.norm1 = nn.LayerNorm(dim, eps=1e-6)
        self.attn = Attention(dim, heads)
        self.ls1 = LayerScale(dim, layerscale)
        self.norm2 = nn.LayerNorm(dim, eps=1e-6)
        self.fc1 = nn.Linear(dim, hidden)
        self.fc2 = nn.Linear(hidden, dim)
        self.ls2 = LayerScale(dim, layerscale)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        x = x + self.ls1(self.attn(self.norm1(x)))
        return x + self.ls2(self.fc2(gelu(self.fc1(self.norm2(x)))))


class ViT(nn.Module):
    """forward(images (B, 3, S, S)) -> (CLS feature (B, D), patch tokens (B, D, S/p, S/p)),
    both after the final LayerNorm. S must be a multiple of the patch size."""

    def __init__(self, image_size: int = 224, patch: int = 14, dim: int = 384, depth: int = 12,
                 heads: int = 6, mlp_ratio: float = 4.0, layerscale: float = 0.1):
        super().__init__()
        if image_size % patch:
            raise ValueError(f"ViT input {image_size} is not a multiple of the patch size {patch}")
        self.image_size, self.patch, self.dim = image_size, patch, dim
        self.grid = image_size // patch
        self.patch_embed = nn.Conv2d(3, dim, kernel_size=patch, stride=patch)
        self.cls_token = nn.Parameter(torch.zeros(1, 1, dim))
        self.pos_embed = nn.Parameter(torch.zeros(1, 1 + self.grid * self.grid, dim))
        self.blocks = nn.ModuleList([Block(dim, heads, mlp_ratio, layerscale) for _ in range(depth)])
        self.norm = nn.LayerNorm(dim, eps=1e-6)
        self._init()

    def _init(self) -> None:
        nn.init.trunc_normal_(self.pos_embed, std=0.02)
        nn.init.normal_(self.cls_token, std=1e-6)
        for m in self.modules():
            if isinstance(m, nn.Linear):
                nn.init.trunc_normal_(m.weight, std=0.02)
                nn.init.zeros_(m.bias)
        w = self.patch_embed.weight
        nn.init.trunc_normal_(w, std=math.sqrt(1.0 / (w.shape[1] * w.shape[2] * w.shape[3])))
        nn.init.zeros_(self.patch_embed.bias)

    def forward(self, images: torch.Tensor) -> Tuple[torch.Tensor, torch.Tensor]:
        b = images.shape[0]
        x = self.patch_embed(images).flatten(2).transpose(1, 2)  # (B, g*g, D), row-major patches
        x = torch.cat([self.cls_token.expand(b, -1, -1), x], dim=1) + self.pos_embed
        for blk in self.blocks:
            x = blk(x)
        x = self.norm(x)
        patches = x[:, 1:].transpose(1, 2).reshape(b, self.dim, self.grid, self.grid)
        return x[:, 0], patches
