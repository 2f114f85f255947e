import math

import torch

from dfgap.gelu import GELU, gelu
from dfgap.rolling_unet import RollingUNet


def erf_gelu_grad(x: torch.Tensor) -> torch.Tensor:
    cdf = 0.5 * (1.0 + torch.erf(x / math.sqrt(2.0)))
    pdf = torch.exp(-0.5 * x * x) / math.sqrt(2.0 * math.pi)
    return cdf + x * pdf


def test_channels_last_gradient_matches_the_formula():
    """The torch 1.13 CPU bug: contiguous input, channels-last incoming gradient. Repeated
    calls must agree with each other and with d/dx x * Phi(x)."""
    torch.manual_seed(0)
    base = torch.randn(2, 64, 16, 16)
    cot = torch.randn(2, 16, 16, 64).permute(0, 3, 1, 2)  # channels-last strides
    want = erf_gelu_grad(base) * cot
    for _ in range(5):
        x = base.clone().requires_grad_()
        gelu(x).backward(cot)
        assert torch.allclose(x.grad, want, atol=1e-5), float((x.grad - want).abs().max())


def test_forward_is_torch_exact_gelu():
    x = torch.linspace(-6, 6, 101)
    assert torch.equal(GELU()(x), torch.nn.functional.gelu(x))


def test_backbone_backward_is_repeatable():
    """Same input, same weights, same cotangent: the same parameter gradients on every call
    (BatchNorm in eval mode so the forward is identical too)."""
    torch.manual_seed(1)
    net = RollingUNet(norm_eps=1e-3).eval()
    x = torch.randn(2, 3, 64, 64)
    outs = net(x)
    cot = {k: torch.randn_like(v) for k, v in outs.items()}
    grads = []
    for _ in range(4):
        net.zero_grad()
        outs = net(x)
        sum((outs[k] * cot[k]).sum() for k in outs).backward()
        grads.append({n: p.grad.clone() for n, p in net.named_parameters()})
    for g in grads[1:]:
        for n in g:
            assert torch.isfinite(g[n]).all(), n
            assert torch.allclose(g[n], grads[0][n], rtol=1e-4, atol=1e-6), n


def test_the_hook_leaves_no_reference_cycle():
    """A graph through gelu is freed as soon as it is dropped, without the cycle collector."""
    import gc
    import weakref
    gc.disable()
    try:
        x = torch.randn(2, 8, 4, 4, requires_grad=True)
        y = gelu(x)
        ref = weakref.ref(y)
        del y
        assert ref() is None
    finally:
        gc.enable()
