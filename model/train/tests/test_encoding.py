import math

import pytest
import torch

from dfgap.encoding import (NUM_SH, KeypointEncoding, rbf, real_spherical_harmonics,
                            spherical_coordinates)


def closed_form_sh(x, y, z):
    """The real spherical harmonics up to l = 3 on the unit sphere, written out by hand
    (no Condon-Shortley phase), ordered l, then m = -l..l."""
    pi = math.pi
    return torch.stack([
        torch.full_like(x, 0.5 * math.sqrt(1 / pi)),
        math.sqrt(3 / (4 * pi)) * y, math.sqrt(3 / (4 * pi)) * z, math.sqrt(3 / (4 * pi)) * x,
        0.5 * math.sqrt(15 / pi) * x * y,
        0.5 * math.sqrt(15 / pi) * y * z,
        0.25 * math.sqrt(5 / pi) * (3 * z * z - 1),
        0.5 * math.sqrt(15 / pi) * x * z,
        0.25 * math.sqrt(15 / pi) * (x * x - y * y),
        0.25 * math.sqrt(35 / (2 * pi)) * y * (3 * x * x - y * y),
        0.5 * math.sqrt(105 / pi) * x * y * z,
        0.25 * math.sqrt(21 / (2 * pi)) * y * (5 * z * z - 1),
        0.25 * math.sqrt(7 / pi) * (5 * z ** 3 - 3 * z),
        0.25 * math.sqrt(21 / (2 * pi)) * x * (5 * z * z - 1),
        0.25 * math.sqrt(105 / pi) * (x * x - y * y) * z,
        0.25 * math.sqrt(35 / (2 * pi)) * x * (x * x - 3 * y * y),
    ], dim=-1)


def random_points(n, seed=0):
    g = torch.Generator().manual_seed(seed)
    return torch.randn(n, 3, generator=g, dtype=torch.float64) * 2.0


def test_spherical_coordinates_invert():
    p = random_points(100)
    rho, theta, phi = spherical_coordinates(p, eps=0.0)
    back = torch.stack([rho * torch.sin(theta) * torch.cos(phi), rho * torch.sin(theta) * torch.sin(phi),
                        rho * torch.cos(theta)], dim=-1)
    assert torch.allclose(back, p, atol=1e-10)
    assert (theta >= 0).all() and (theta <= math.pi).all()


def test_sh_matches_closed_forms():
    p = random_points(500, seed=1)
    _, theta, phi = spherical_coordinates(p, eps=0.0)
    u = p / p.norm(dim=-1, keepdim=True)
    got = real_spherical_harmonics(theta, phi)
    assert got.shape == (500, NUM_SH)
    assert torch.allclose(got, closed_form_sh(u[:, 0], u[:, 1], u[:, 2]), atol=1e-10)


def test_sh_are_orthonormal_on_the_sphere():
    # Quadrature on a theta-phi grid: integral of Y_a Y_b sin(theta) = delta_ab.
    n = 200
    theta = (torch.arange(n, dtype=torch.float64) + 0.5) * math.pi / n
    phi = (torch.arange(2 * n, dtype=torch.float64) + 0.5) * math.pi / n - math.pi
    T, P = torch.meshgrid(theta, phi, indexing="ij")
    Y = real_spherical_harmonics(T, P).reshape(-1, NUM_SH)
    w = (torch.sin(T) * (math.pi / n) ** 2).reshape(-1, 1)
    gram = (Y * w).T @ Y
    assert torch.allclose(gram, torch.eye(NUM_SH, dtype=torch.float64), atol=1e-3)


def test_rbf_peaks_at_centres():
    centers = torch.linspace(0, 10, 11)
    r = rbf(torch.tensor([3.0]), centers, 1.0)
    assert r.shape == (1, 11)
    assert r[0, 3] == 1.0
    assert torch.isclose(r[0, 4], torch.tensor(math.exp(-0.5)))


@pytest.mark.parametrize("kind", ["sh", "cos_spherical", "cos_xyz", "mlp"])
def test_encoding_shapes_and_gradients(kind):
    enc = KeypointEncoding(kind)
    p = torch.randn(4, 8, 3, requires_grad=True)
    out = enc(p)
    assert out.shape == (4, 8, 96)
    out.sum().backward()
    assert torch.isfinite(p.grad).all()


def test_unknown_encoding_is_refused():
    with pytest.raises(ValueError, match="unknown keypoint encoding"):
        KeypointEncoding("fourier")
