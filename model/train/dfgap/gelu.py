"""Exact GELU whose backward is safe on Debian's torch 1.13 CPU build.

torch 1.13's CPU GeluBackward reads memory outside the gradient when the incoming gradient's
strides differ from its input's (a contiguous input with a channels-last gradient, which
`F.gelu(conv(x)).permute(0, 2, 3, 1)` feeding a LayerNorm produces). It returned different
gradients for the same input on every call, from 1e-40 to 1e36 and NaN, and was the cause of the
"non-finite gradient in backbone.conv1" steps skipped in training and of a failed CI run. Every
GELU in the package goes through here, so the gradient reaching torch's kernel always has its
input's layout. tests/test_gelu.py holds the reproduction."""

import torch
from torch import nn
from torch.nn import functional as F


def gelu(x: torch.Tensor) -> torch.Tensor:
    y = F.gelu(x)
    if y.requires_grad:
        # The hook must not hold y: y -> its grad_fn -> the hook -> y would be a reference
        # cycle, and every step's activations would wait for Python's cycle collector (we
        # measured a training process at 15 GB).
        size, strides = y.shape, y.stride()

        def match_layout(g: torch.Tensor) -> torch.Tensor:
            if g.stride() == strides:
                return g
            return torch.empty_strided(size, strides, dtype=g.dtype, device=g.device).copy_(g)

        y.register_hook(match_layout)
    return y


class GELU(nn.Module):
    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return gelu(x)
