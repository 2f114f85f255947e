import pytest
import torch

from dfgap.rolling_unet import WIDTHS, Lo2, RollingUNet, channel_roll


@pytest.mark.parametrize("dim,sign", [(2, 1), (3, 1), (3, -1), (2, -1)])
def test_channel_roll_matches_torch_roll_per_channel(dim, sign):
    x = torch.randn(2, 7, 5, 6)
    want = torch.cat([torch.roll(x[:, c:c + 1], sign * c, dim) for c in range(7)], dim=1)
    assert torch.equal(channel_roll(x, dim, sign), want)


def test_shapes_at_s_widths():
    net = RollingUNet(WIDTHS["S"]).eval()
    with torch.no_grad():
        out = net(torch.randn(1, 3, 64, 96))
    assert out["global"].shape == (1, 8, 64, 96)
    assert out["stride4"].shape == (1, 64, 16, 24)
    assert out["stride8"].shape == (1, 128, 8, 12)


def test_parameter_count_is_rolling_unet_s():
    # Rolling-UNet S has 1.78 M parameters with its 1x1 classifier; ours stops before it.
    n = sum(p.numel() for p in RollingUNet(WIDTHS["S"]).parameters())
    assert 1.70e6 < n < 1.80e6, n


def test_lo2_preserves_shape():
    m = Lo2(8)
    x = torch.randn(1, 8, 6, 6)
    assert m(x).shape == x.shape


def test_refuses_sizes_not_divisible_by_16():
    with pytest.raises(ValueError, match="divisible by 16"):
        RollingUNet()(torch.randn(1, 3, 40, 64))
