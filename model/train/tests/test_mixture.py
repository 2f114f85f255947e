import math

import torch

from dfgap.mixture import MixtureProbabilityModel, coordinate_grid, gaussian_density


def closed_bivariate_normal(x, y, mx, my, sx, sy, r):
    """The bivariate normal density written with the covariance matrix."""
    cov = torch.tensor([[sx * sx, r * sx * sy], [r * sx * sy, sy * sy]], dtype=torch.float64)
    d = torch.stack([x - mx, y - my], dim=-1)
    q = (d @ torch.linalg.inv(cov) * d).sum(-1)
    return torch.exp(-0.5 * q) / (2 * math.pi * torch.sqrt(torch.linalg.det(cov)))


def test_density_matches_the_closed_formula():
    grid = coordinate_grid(12, 20, dtype=torch.float64)
    mu = torch.tensor([[[0.3, 0.6], [0.7, 0.2]]], dtype=torch.float64)
    sigma = torch.tensor([[[0.2, 0.1], [0.05, 0.3]]], dtype=torch.float64)
    rho = torch.tensor([[0.4, -0.7]], dtype=torch.float64)
    got = gaussian_density(grid, mu, sigma, rho)
    assert got.shape == (1, 2, 12, 20)
    for k in range(2):
        want = closed_bivariate_normal(grid[0], grid[1], mu[0, k, 0], mu[0, k, 1], sigma[0, k, 0], sigma[0, k, 1],
                                       rho[0, k])
        assert torch.allclose(got[0, k], want, rtol=1e-10)


def test_density_integrates_to_one():
    grid = coordinate_grid(400, 400, dtype=torch.float64)
    mu = torch.tensor([[[0.5, 0.45]]], dtype=torch.float64)
    sigma = torch.tensor([[[0.08, 0.05]]], dtype=torch.float64)
    rho = torch.tensor([[0.5]], dtype=torch.float64)
    mass = gaussian_density(grid, mu, sigma, rho).sum() / (400 * 400)
    assert abs(mass.item() - 1.0) < 1e-3


def test_grid_is_pixel_centres_in_unit_square():
    g = coordinate_grid(2, 4)
    assert torch.allclose(g[0, 0], torch.tensor([0.125, 0.375, 0.625, 0.875]))
    assert torch.allclose(g[1, :, 0], torch.tensor([0.25, 0.75]))


def test_model_output_ranges():
    torch.manual_seed(0)
    m = MixtureProbabilityModel(in_channels=8, components=5, out_channels=6)
    out = m(torch.randn(2, 8, 16, 16))
    assert out["features"].shape == (2, 6, 16, 16)
    assert out["mixture"].shape == (2, 5, 16, 16)
    assert (out["mu"] > 0).all()
    assert (out["sigma"] > 0).all() and (out["sigma"] < 1.001).all()
    assert (out["rho"].abs() < 1).all()
    assert ((out["background"] > 0) & (out["background"] < 1)).all()
    assert torch.allclose(torch.softmax(out["pi_logits"], 1).sum(1), torch.ones(2, 16, 16))
    out["features"].sum().backward()
