"""Symmetry sets of the nine GAPart classes and the symmetric rotation error.

A part whose shape is unchanged by a rotation S of its own frame has its ground-truth frame
defined only up to S: R_gt and R_gt S describe the same object. GAPartNet's evaluation therefore
scores a predicted rotation by min over S of the geodesic angle
arccos((tr(R_pred^T R_gt S) - 1) / 2); the symmetry-aware rotation loss (pose_losses.py) takes the
same minimum. The sets, in the renderer's class order (GAPartNet's symmetry types 0-4):

    0 line_fixed_handle   identity, 180 deg about z
    1 round_fixed_handle  12 rotations about z in 30 deg steps (the continuous symmetry sampled)
    2 slider_button       the same 12 about z
    3 hinge_door          identity, 180 deg about y
    4 slider_drawer       identity
    5 slider_lid          12 about z
    6 hinge_lid           identity, 180 deg about y
    7 hinge_knob          12 about z, then the 12 that send z to -z (180 about x, then the 12)
    8 hinge_handle        identity, 180 deg about z

Every set starts with the identity and is a group (closed under composition); `padded_sets`
stacks them to one (9, 24, 3, 3) tensor by repeating the identity, which leaves a minimum over
the set unchanged and lets a batch of mixed classes be handled with one gather.
"""

import functools
import math
from typing import List

import torch

NUM_CLASSES = 9
MAX_SET = 24


def _rot_z(a: float) -> torch.Tensor:
    c, s = math.cos(a), math.sin(a)
    return torch.tensor([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]], dtype=torch.float64)


def _rot_y(a: float) -> torch.Tensor:
    c, s = math.cos(a), math.sin(a)
    return torch.tensor([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]], dtype=torch.float64)


def _rot_x(a: float) -> torch.Tensor:
    c, s = math.cos(a), math.sin(a)
    return torch.tensor([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]], dtype=torch.float64)


def _clean(m: torch.Tensor) -> torch.Tensor:
    """Rounds cos/sin noise (1e-17) to exact 0 and +-1 where they belong."""
    return torch.where(m.abs() < 1e-12, torch.zeros_like(m), m)


def symmetry_set(cls: int) -> torch.Tensor:
    """(S, 3, 3) float64 rotations of class `cls` (0-8), identity first."""
    eye = torch.eye(3, dtype=torch.float64)
    z12 = [_rot_z(math.radians(30 * k)) for k in range(12)]
    if cls in (0, 8):
        mats = [eye, _rot_z(math.pi)]
    elif cls in (1, 2, 5):
        mats = z12
    elif cls in (3, 6):
        mats = [eye, _rot_y(math.pi)]
    elif cls == 4:
        mats = [eye]
    elif cls == 7:
        flip = _rot_x(math.pi)
        mats = z12 + [r @ flip for r in z12]
    else:
        raise ValueError(f"class {cls} is not a GAPart class (0-8)")
    return _clean(torch.stack(mats))


def all_sets() -> List[torch.Tensor]:
    return [symmetry_set(c) for c in range(NUM_CLASSES)]


@functools.lru_cache(maxsize=None)
def _padded64() -> torch.Tensor:
    out = torch.empty(NUM_CLASSES, MAX_SET, 3, 3, dtype=torch.float64)
    for c, s in enumerate(all_sets()):
        out[c, :len(s)] = s
        out[c, len(s):] = s[0]
    return out


def padded_sets(dtype: torch.dtype = torch.float32) -> torch.Tensor:
    """(9, 24, 3, 3): each class's set, padded with copies of its identity (a new tensor)."""
    return _padded64().to(dtype=dtype, copy=True)


def symmetric_geodesic(R_pred: torch.Tensor, R_gt: torch.Tensor, cls: torch.Tensor) -> torch.Tensor:
    """(B, 3, 3), (B, 3, 3), (B,) long -> (B,) radians: min over the class's set S of the angle
    between R_pred and R_gt S, the evaluator's rotation error."""
    sets = padded_sets(R_gt.dtype).to(R_gt.device)[cls]  # (B, 24, 3, 3)
    targets = torch.matmul(R_gt[:, None], sets)
    # tr(R_pred^T T) = sum of elementwise products
    tr = (R_pred[:, None] * targets).sum(dim=(-2, -1))
    cos = torch.clamp((tr - 1.0) / 2.0, -1.0, 1.0)
    return torch.acos(cos.max(dim=1).values)
