import math

import torch

from dfgap import losses


def test_mixture_param_loss_by_hand():
    mu = torch.tensor([[[0.5, 0.5], [0.1, 0.1]]])
    sigma = torch.tensor([[[0.5, 1.0], [1.0, 1.0]]])
    centers = torch.tensor([[[0.0, 0.5], [0.9, 0.9]]])
    valid = torch.tensor([[1.0, 0.0]])
    # component 0: x: 0.25 / (2 * 0.25) + log 0.5 = 0.5 - 0.6931; y: 0 + log 1 = 0
    want = 0.5 + math.log(0.5)
    assert math.isclose(losses.mixture_param_loss(mu, sigma, centers, valid).item(), want, rel_tol=1e-6)


def test_mixture_weight_loss_zero_when_matching():
    gt = torch.tensor([[0.75, 0.25, 0.0]])
    logits = torch.log(torch.tensor([0.75, 0.25, 1e-12]))[None, :, None, None].expand(1, 3, 4, 4)
    assert losses.mixture_weight_loss(logits, gt).item() < 1e-6
    uniform = torch.zeros(1, 3, 4, 4)
    want = 0.75 * math.log(0.75 * 3) + 0.25 * math.log(0.25 * 3)
    assert math.isclose(losses.mixture_weight_loss(uniform, gt).item(), want, rel_tol=1e-5)


def test_focal_loss_by_hand():
    prob = torch.tensor([[0.8, 0.5], [0.2, 0.5]]).view(1, 2, 1, 2)
    target = torch.tensor([[[0, 1]]])
    want = (-0.25 * 0.2 ** 2 * math.log(0.8) - 0.25 * 0.5 ** 2 * math.log(0.5)) / 2
    assert math.isclose(losses.focal_loss(prob, target).item(), want, rel_tol=1e-6)


def test_keypoint_gradient_loss_samples_the_map():
    g = torch.zeros(1, 1, 4, 4)
    g[0, 0, 1, 2] = 1.0  # pixel centre (2.5 / 4, 1.5 / 4)
    on = torch.tensor([[[2.5 / 4, 1.5 / 4]]])
    off = torch.tensor([[[0.5 / 4, 3.5 / 4]]])
    assert math.isclose(losses.keypoint_gradient_loss(g, on).item(), 0.0, abs_tol=1e-6)
    assert math.isclose(losses.keypoint_gradient_loss(g, off).item(), 1.0, abs_tol=1e-6)


def test_keypoint_spread_loss_by_hand():
    p = torch.tensor([[[0.0, 0.0], [0.1, 0.0], [1.0, 0.0]]])
    # only the pair at distance 0.1 is closer than delta = 0.3: (0.2)^2, counted twice, / (3 * 2)
    assert math.isclose(losses.keypoint_spread_loss(p, 0.3).item(), 2 * 0.04 / 6, rel_tol=1e-5)


def test_geometry_loss_zero_for_a_fronto_parallel_patch():
    z = 2.0
    plane = torch.tensor([[[0.0, 0.0], [0.1, 0.0], [0.0, 0.2]]])
    pts = torch.cat([plane * z, torch.full((1, 3, 1), z)], dim=-1)
    assert losses.geometry_loss(pts, plane).item() < 1e-4
    # Doubling one depth breaks the proportion.
    pts2 = pts.clone()
    pts2[0, 2] *= 2
    assert losses.geometry_loss(pts2, plane).item() > 0.1


def test_depth_smoothness_weights_near_pairs():
    kp = torch.tensor([[[0.0, 0.0], [0.01, 0.0], [0.9, 0.9]]])
    far_jump = torch.tensor([[1.0, 1.0, 3.0]])
    near_jump = torch.tensor([[1.0, 3.0, 3.0]])
    assert losses.depth_smoothness_loss(near_jump, kp) > 10 * losses.depth_smoothness_loss(far_jump, kp)
