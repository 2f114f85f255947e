"""bfloat16 autocast of a network's forward for training (train.autocast "bf16"), measured by
dfgap.autocast_bench: on a CPU with avx512_bf16 a step takes 0.38x (pose) and 0.73x (seg, whose
RPN and RoI heads stay float32: seg_net.py) the time of float32, at the same loss over 12 steps.
The losses run in float32 on the float32 outputs: some of their ops have no bfloat16 kernels
(torch.eye), and their sums want the precision.
"""

import torch


def _to_float(x):
    if torch.is_tensor(x):
        return x.float() if x.is_floating_point() else x
    if isinstance(x, dict):
        return {k: _to_float(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return type(x)(_to_float(v) for v in x)
    return x


class Autocast(torch.nn.Module):
    """The network's forward under bf16 autocast, its outputs back in float32: the losses (some
    use ops without bf16 kernels, e.g. torch.eye) stay in float32."""

    def __init__(self, inner: torch.nn.Module):
        super().__init__()
        self.inner = inner

    def forward(self, *args):
        with torch.autocast("cpu", dtype=torch.bfloat16):
            return _to_float(self.inner(*args))

    def __getattr__(self, name):
        try:
            return super().__getattr__(name)
        except AttributeError:
            return getattr(self.inner, name)
