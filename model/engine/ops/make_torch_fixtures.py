"""Writes tests/fixtures/engine/ops_torch.npz: inputs, parameters and outputs of real torch /
model/train/dfgap modules for the reference-kernel tests (ops_reference_test.cc).

Activations are stored NHWC (or token-major [B, N, D]) and conv weights OHWI, the engine's layout
rule, so the C++ side reads them as they are. Run with Debian's /usr/bin/python3 (torch 1.13):

    /usr/bin/python3 model/engine/ops/make_torch_fixtures.py
"""

import pathlib
import sys

import numpy as np
import torch
from torch.nn import functional as F

ROOT = pathlib.Path(__file__).resolve().parents[3]
sys.path.insert(0, str(ROOT / "model" / "train"))
from dfgap.rolling_unet import _up, channel_roll  # noqa: E402
from dfgap.vit import Block  # noqa: E402

torch.set_num_threads(1)
torch.manual_seed(20261215)
out = {}


def nhwc(t):
    return t.detach().permute(0, 2, 3, 1).contiguous().numpy().astype(np.float32)


def put(name, arr):
    out[name] = np.ascontiguousarray(arr, dtype=np.float32)


def conv_case(name, cin, cout, k, stride, pad, dilation, groups, bias, hw, relu=False):
    x = torch.randn(2, cin, *hw)
    conv = torch.nn.Conv2d(cin, cout, k, stride=stride, padding=pad, dilation=dilation, groups=groups, bias=bias)
    y = conv(x)
    if relu:
        y = F.relu(y)
    put(f"{name}/x", nhwc(x))
    put(f"{name}/w", conv.weight.detach().permute(0, 2, 3, 1).numpy())
    if bias:
        put(f"{name}/b", conv.bias.detach().numpy())
    put(f"{name}/y", nhwc(y))


with torch.no_grad():
    conv_case("conv_s2", 5, 6, 3, 2, 1, 1, 1, True, (9, 7))
    conv_case("conv_groups_dil", 6, 4, 3, 1, 2, 2, 2, False, (8, 9))
    conv_case("conv_depthwise", 8, 8, 3, 1, 1, 1, 8, True, (7, 6), relu=True)
    conv_case("conv_1x1", 7, 5, 1, 1, 0, 1, 1, True, (4, 5))
    conv_case("conv_patch", 3, 12, 14, 14, 0, 1, 1, True, (28, 28))  # the ViT's patch embedding

    # Conv followed by BatchNorm in eval mode with non-trivial running statistics.
    conv = torch.nn.Conv2d(4, 6, 3, padding=1)
    bn = torch.nn.BatchNorm2d(6).eval()
    bn.running_mean.copy_(torch.randn(6))
    bn.running_var.copy_(torch.rand(6) + 0.5)
    bn.weight.copy_(torch.randn(6))
    bn.bias.copy_(torch.randn(6))
    x = torch.randn(1, 4, 6, 5)
    put("conv_bn/x", nhwc(x))
    put("conv_bn/w", conv.weight.permute(0, 2, 3, 1).numpy())
    put("conv_bn/b", conv.bias.numpy())
    for p in ("running_mean", "running_var", "weight", "bias"):
        put(f"conv_bn/{p}", getattr(bn, p).numpy())
    put("conv_bn/y", nhwc(bn(conv(x))))

    lin = torch.nn.Linear(10, 7)
    x = torch.randn(2, 3, 10)
    put("linear/x", x.numpy())
    put("linear/w", lin.weight.numpy())  # PyTorch's [out, in], kept as is
    put("linear/b", lin.bias.numpy())
    put("linear/y", lin(x).numpy())

    for eps in (1e-6, 1e-3):
        ln = torch.nn.LayerNorm(12, eps=eps)
        ln.weight.copy_(torch.randn(12))
        ln.bias.copy_(torch.randn(12))
        x = torch.randn(2, 5, 12) * 3 + 1
        key = f"layernorm_{eps:g}"
        put(f"{key}/x", x.numpy())
        put(f"{key}/gamma", ln.weight.numpy())
        put(f"{key}/beta", ln.bias.numpy())
        put(f"{key}/y", ln(x).numpy())

    x = torch.linspace(-9, 9, 301)
    put("unary/x", x.numpy())
    put("unary/gelu", F.gelu(x).numpy())
    put("unary/sigmoid", torch.sigmoid(x).numpy())
    put("unary/exp", torch.exp(x * 0.5).numpy())  # of x / 2, so the largest stays modest

    x = torch.randn(3, 4, 17) * 30
    put("softmax/x", x.numpy())
    put("softmax/y", F.softmax(x, dim=-1).numpy())

    # A tiny pre-norm ViT block from vit.py itself: dim 24, 4 heads, MLP ratio 2.
    block = Block(24, 4, 2.0, 0.5).eval()
    for p in block.parameters():
        p.copy_(torch.randn_like(p) * 0.3)
    x = torch.randn(2, 7, 24)
    put("vit_block/x", x.numpy())
    for name, p in block.named_parameters():
        put(f"vit_block/{name}", p.numpy())
    qkv = block.attn.qkv(block.norm1(x))
    b, n, d = x.shape
    q, k, v = qkv.reshape(b, n, 3, 4, 6).permute(2, 0, 3, 1, 4)
    attn = F.softmax(torch.matmul(q * block.attn.scale, k.transpose(-2, -1)), dim=-1)
    put("vit_block/qkv", qkv.numpy())
    put("vit_block/attention", torch.matmul(attn, v).transpose(1, 2).reshape(b, n, d).numpy())
    put("vit_block/y", block(x).numpy())

    # channel_roll with more channels than rows / columns, so shifts wrap more than once.
    x = torch.randn(2, 11, 4, 5)
    put("roll/x", nhwc(x))
    for dim, axis in ((2, "h"), (3, "w")):
        for sign in (1, -1):
            put(f"roll/{axis}{'+' if sign > 0 else '-'}", nhwc(channel_roll(x, dim, sign)))

    x = torch.randn(2, 3, 5, 4)
    put("up/x", nhwc(x))
    put("up/y", nhwc(_up(x)))

    x = torch.randn(2, 3, 7, 6)
    put("pool/x", nhwc(x))
    put("pool/max2", nhwc(F.max_pool2d(x, 2)))
    put("pool/avg3s2", nhwc(F.avg_pool2d(x, 3, 2)))

target = ROOT / "tests" / "fixtures" / "engine" / "ops_torch.npz"
target.parent.mkdir(parents=True, exist_ok=True)
np.savez_compressed(target, **out)
print(f"wrote {len(out)} arrays, {target.stat().st_size} bytes to {target}")
