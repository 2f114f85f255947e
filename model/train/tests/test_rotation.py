import torch

from dfgap.rotation import gram_schmidt


def test_gram_schmidt_gives_rotations():
    g = torch.Generator().manual_seed(0)
    a1 = torch.randn(1000, 3, generator=g, dtype=torch.float64)
    a2 = torch.randn(1000, 3, generator=g, dtype=torch.float64)
    R = gram_schmidt(a1, a2)
    eye = torch.eye(3, dtype=torch.float64).expand(1000, 3, 3)
    assert torch.allclose(R.transpose(-1, -2) @ R, eye, atol=1e-10)
    assert torch.allclose(torch.linalg.det(R), torch.ones(1000, dtype=torch.float64), atol=1e-10)
    # The first column points along a1; the second lies in the plane of a1 and a2.
    assert torch.allclose(R[..., 0], a1 / a1.norm(dim=-1, keepdim=True), atol=1e-12)
    assert torch.allclose((R[..., 2] * a2).sum(-1), torch.zeros(1000, dtype=torch.float64), atol=1e-10)


def test_gram_schmidt_returns_a_rotation_unchanged():
    R0 = torch.tensor([[0.0, -1, 0], [1, 0, 0], [0, 0, 1]])
    assert torch.allclose(gram_schmidt(R0[:, 0], R0[:, 1]), R0)
