"""Rolling-UNet, the segmentation backbone (paper section 4.1; Liu et al., Rolling-UNet).

Widths S [16, 32, 64, 128, 256] by default (M [32 .. 512], L [64 .. 1024]). Convolutional
stages (two 3x3 conv + BN + ReLU) at H, H/2 and H/4 with skips and max-pooling between; at H/8 a
feature-incentive block (3x3 conv, GELU, LayerNorm) and a Lo2 block, a bottleneck at H/16; the
decoder upsamples bilinearly (align_corners False) and adds the skips, with a Lo2 block at H/8.

Lo2 = two rolling-MLP branches (each channel c shifted circularly by c pixels along H then W,
and W then H in the mirror branch, a linear layer after each roll, GELU between, a residual),
LayerNorm over their concatenation and a linear back to C with a residual, beside a depthwise
3x3 + pointwise 1x1 + ReLU + BN branch; the two are concatenated and mapped back to C.
"""

from typing import Dict, Sequence

import torch
from torch import nn
from torch.nn import functional as F

from .gelu import gelu

WIDTHS = {"S": (16, 32, 64, 128, 256), "M": (32, 64, 128, 256, 512), "L": (64, 128, 256, 512, 1024)}


def channel_roll(x: torch.Tensor, dim: int, sign: int = 1) -> torch.Tensor:
    """Channel c of (B, C, H, W) rolled circularly by sign * c along dim (2 = H, 3 = W), in one
    gather (the same as torch.roll per channel, which costs C kernel launches)."""
    _, c, h, w = x.shape
    n = x.shape[dim]
    pos = torch.arange(n, device=x.device)
    shift = torch.arange(c, device=x.device) * sign
    src = (pos[None, :] - shift[:, None]) % n  # out[c, i] = x[c, (i - shift_c) mod n]
    if dim == 2:
        index = src[:, :, None].expand(c, h, w)
    else:
        index = src[:, None, :].expand(c, h, w)
    return torch.gather(x, dim, index[None].expand(x.shape[0], -1, -1, -1))


class DoubleConv(nn.Sequential):
    def __init__(self, cin: int, cmid: int, cout: int):
        super().__init__(nn.Conv2d(cin, cmid, 3, padding=1), nn.BatchNorm2d(cmid), nn.ReLU(inplace=True),
                         nn.Conv2d(cmid, cout, 3, padding=1), nn.BatchNorm2d(cout), nn.ReLU(inplace=True))


class FloatLayerNorm(nn.LayerNorm):
    """LayerNorm at its weights' precision whatever its input: under bfloat16 autocast
    (train.autocast) torch 1.13's CPU layer_norm refuses a bfloat16 input with float32 weights;
    a no-op otherwise (float32, and float64 for dfgap.golden's reference run)."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return super().forward(x.to(self.weight.dtype))


class FeatureIncentive(nn.Module):
    """3x3 conv, GELU, LayerNorm over channels; (B, C, H, W) in and out."""

    def __init__(self, cin: int, cout: int, eps: float = 1e-5):
        super().__init__()
        self.proj = nn.Conv2d(cin, cout, 3, padding=1)
        self.norm = FloatLayerNorm(cout, eps=eps)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = gelu(self.proj(x)).permute(0, 2, 3, 1)
        return self.norm(y).permute(0, 3, 1, 2)


class Lo2(nn.Module):
    def __init__(self, c: int, eps: float = 1e-5):
        super().__init__()
        self.fc_h1, self.fc_w1 = nn.Linear(c, c), nn.Linear(c, c)  # branch 1: roll H, then W
        self.fc_w2, self.fc_h2 = nn.Linear(c, c), nn.Linear(c, c)  # branch 2: roll W, then H
        self.norm = FloatLayerNorm(2 * c, eps=eps)
        self.fuse_mlp = nn.Linear(2 * c, c)
        self.dw = nn.Conv2d(c, c, 3, padding=1, groups=c)
        self.pw = nn.Conv2d(c, c, 1)
        self.bn = nn.BatchNorm2d(c)
        self.out = nn.Linear(2 * c, c)

    @staticmethod
    def _linear(fc: nn.Linear, x: torch.Tensor) -> torch.Tensor:
        return fc(x.permute(0, 2, 3, 1)).permute(0, 3, 1, 2)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        b1 = gelu(self._linear(self.fc_h1, channel_roll(x, 2)))
        b1 = self._linear(self.fc_w1, channel_roll(b1, 3)) + x
        b2 = gelu(self._linear(self.fc_w2, channel_roll(x, 3, -1)))
        b2 = self._linear(self.fc_h2, channel_roll(b2, 2)) + x
        mlp = torch.cat([b1, b2], dim=1).permute(0, 2, 3, 1)
        mlp = self.fuse_mlp(self.norm(mlp)) + x.permute(0, 2, 3, 1)
        conv = self.bn(F.relu(self.pw(self.dw(x)))).permute(0, 2, 3, 1)
        return self.out(torch.cat([mlp, conv], dim=-1)).permute(0, 3, 1, 2)


class ChannelNorm(FloatLayerNorm):
    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return super().forward(x.permute(0, 2, 3, 1)).permute(0, 3, 1, 2)


def _up(x: torch.Tensor) -> torch.Tensor:
    return F.interpolate(x, scale_factor=2.0, mode="bilinear", align_corners=False)


class RollingUNet(nn.Module):
    """Returns {"global": (B, out_channels, H, W), "stride4": (B, w2, H/4, W/4),
    "stride8": (B, w3, H/8, W/8)}; H and W must be multiples of 16."""

    def __init__(self, widths: Sequence[int] = WIDTHS["S"], in_channels: int = 3, out_channels: int = 8,
                 norm_eps: float = 1e-5):
        """norm_eps: the LayerNorms' epsilon. Six of them lie in series between the stride-8
        encoder and the decoder; at pixels whose features are near-constant across channels each
        multiplies the gradient by up to 1/sqrt(eps), and with torch's 1e-5 we measured
        parameter gradients of 1e16 in the first convolutions from scratch at batch 4. The edge
        config trains with 1e-3."""
        super().__init__()
        e = norm_eps
        w0, w1, w2, w3, w4 = widths
        self.out_channels = out_channels
        self.conv1, self.conv2, self.conv3 = DoubleConv(in_channels, w0, w0), DoubleConv(w0, w1, w1), DoubleConv(w1, w2, w2)
        self.fib1, self.lo2_enc, self.norm1 = FeatureIncentive(w2, w3, e), Lo2(w3, e), ChannelNorm(w3, eps=e)
        self.fib2, self.lo2_mid, self.norm2 = FeatureIncentive(w3, w4, e), Lo2(w4, e), ChannelNorm(w4, eps=e)
        self.fib3 = FeatureIncentive(w4, w3, e)
        self.lo2_dec, self.norm3 = Lo2(w3, e), ChannelNorm(w3, eps=e)
        self.reduce4 = nn.Sequential(nn.Conv2d(w3, w2, 3, padding=1), nn.BatchNorm2d(w2))
        self.dec3, self.dec2, self.dec1 = DoubleConv(w2, w2, w1), DoubleConv(w1, w1, w0), DoubleConv(w0, w0, out_channels)

    def forward(self, x: torch.Tensor) -> Dict[str, torch.Tensor]:
        if x.shape[-1] % 16 or x.shape[-2] % 16:
            raise ValueError(f"RollingUNet needs H and W divisible by 16, got {tuple(x.shape[-2:])}")
        t1 = self.conv1(x)
        t2 = self.conv2(F.max_pool2d(t1, 2))
        t3 = self.conv3(F.max_pool2d(t2, 2))
        t4 = self.norm1(self.lo2_enc(self.fib1(F.max_pool2d(t3, 2))))
        mid = self.norm2(self.lo2_mid(self.fib2(F.max_pool2d(t4, 2))))
        d4 = self.norm3(self.lo2_dec(_up(self.fib3(mid)) + t4))
        d3 = _up(F.relu(self.reduce4(d4))) + t3
        d2 = _up(self.dec3(d3)) + t2
        d1 = _up(self.dec2(d2)) + t1
        return {"global": self.dec1(d1), "stride4": d3, "stride8": d4}
