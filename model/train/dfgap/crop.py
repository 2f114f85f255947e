"""The part crop I_k that the pose network sees (section 4.2.1) and its geometry, specified so
the C++ engine can reproduce it bit for bit.

Conventions. Pixel (i, j) (column i, row j) has its centre at image coordinates (u, v) = (i, j),
OpenCV's convention, which is also the one of the intrinsics K (fx, fy, cx, cy). A crop of
S x S pixels is addressed by crop-normalised coordinates c in [0, 1]^2; crop pixel (a, b) has its
centre at c = ((a + 0.5) / S, (b + 0.5) / S) (the align_corners=False convention of
torch.nn.functional.grid_sample, which losses.sample_map uses for keypoints).

1. Box. From the part mask's pixels: x0, x1 = min and max column, y0, y1 = min and max row;
   w = x1 - x0 + 1, h = y1 - y0 + 1; centre (uc, vc) = ((x0 + x1) / 2, (y0 + y1) / 2).
2. Square. side = max(crop_context * max(w, h), 8) pixels, centred on (uc, vc).
3. Map. Crop coordinate c <-> image (u, v) = (uc + (cx - 0.5) side, vc + (cy - 0.5) side);
   so crop pixel (a, b) samples the image at u = s a + ou, v = s b + ov with s = side / S,
   ou = uc - side / 2 + s / 2, ov = vc - side / 2 + s / 2.
4. Warp. cv2.warpAffine(rgb, M = [[s, 0, ou], [0, s, ov]], (S, S), flags=INTER_LINEAR |
   WARP_INVERSE_MAP, borderMode=BORDER_CONSTANT, borderValue=0) on the uint8 RGB image; the part
   mask (uint8, 255 inside) through the same call gives a soft mask m in [0, 255]. (OpenCV's
   bilinear warp quantises the fractional source position to 1/32 pixel; the C++ engine links
   OpenCV and calls the same function, so the crops agree exactly. It does not low-pass before
   shrinking large parts: bilinear sampling, as the engine does.)
5. Masking. value = rgb / 255 * (g + (1 - g) m / 255), g = outside_mask_gain. The paper feeds
   "the image containing only the k-th part"; we dim the rest instead of removing it (g = 0.3,
   not 0) so that context the pose depends on stays visible, e.g. the hinge side of a door or
   the body a handle sits on, and so that a slightly wrong predicted mask does not erase part
   pixels.
6. Normalisation. (value - mean) / std per channel with ImageNet's mean (0.485, 0.456, 0.406) and
   std (0.229, 0.224, 0.225), as DINOv2 expects; the result is CHW float32.

Geometry. Resizing every crop to S x S removes the part's apparent size, which is what carries
its distance, and its position in the image, which a camera-frame rotation depends on. So the
network also gets the crop's description on the normalised camera plane,
g = ((uc - cx) / fx, (vc - cy) / fy, side / fx, side / fy) (the last two agree for square
pixels; both are kept so non-square pixels stay exact). A crop point c then lies on the
normalised camera plane at (g0 + (cx - 0.5) g2, g1 + (cy - 0.5) g3), and a point of depth z
there is z * (x_n, y_n, 1) in the camera frame.

Translation parametrisation (section 4.2.1 "relative distance to a predetermined depth"): the
part centre t projects to crop centre + (du, dv) * side, at depth z; the targets are
(du, dv, log(z / reference_depth)), which are scale-free and bounded for any part size and
distance. `translation_targets` and `lift_translation` are the two directions and work on numpy
arrays and torch tensors alike.
"""

from dataclasses import dataclass
from typing import Sequence, Tuple, Union

import cv2
import numpy as np
import torch

IMAGENET_MEAN = np.array([0.485, 0.456, 0.406], np.float32)
IMAGENET_STD = np.array([0.229, 0.224, 0.225], np.float32)
MIN_SIDE = 8.0

Array = Union[np.ndarray, torch.Tensor]


@dataclass
class CropBox:
    """A square crop: centre (u, v) and side, in pixels of the full image."""

    u: float
    v: float
    side: float

    def geometry(self, K: np.ndarray) -> np.ndarray:
        """(4,) float32: ((u - cx) / fx, (v - cy) / fy, side / fx, side / fy)."""
        fx, fy, cx, cy = K[0, 0], K[1, 1], K[0, 2], K[1, 2]
        return np.array([(self.u - cx) / fx, (self.v - cy) / fy, self.side / fx, self.side / fy],
                        np.float32)


def mask_box(mask: np.ndarray, crop_context: float, min_side: float = MIN_SIDE) -> CropBox:
    """Steps 1-2: the square crop of a non-empty HxW bool mask."""
    ys, xs = np.nonzero(mask)
    if xs.size == 0:
        raise ValueError("empty part mask: no crop")
    x0, x1, y0, y1 = int(xs.min()), int(xs.max()), int(ys.min()), int(ys.max())
    side = max(float(crop_context) * max(x1 - x0 + 1, y1 - y0 + 1), float(min_side))
    return CropBox(u=(x0 + x1) / 2.0, v=(y0 + y1) / 2.0, side=side)


def warp_matrix(box: CropBox, size: int, origin: Tuple[float, float] = (0.0, 0.0)) -> np.ndarray:
    """Step 3: the 2x3 map from crop pixels to source pixels (cv2.WARP_INVERSE_MAP). `origin` is
    the image position of the source array's pixel (0, 0) when the source is a window cut out of
    the image (pose_data's cache), (0, 0) for the full image."""
    s = box.side / size
    ou = box.u - box.side / 2.0 + s / 2.0 - origin[0]
    ov = box.v - box.side / 2.0 + s / 2.0 - origin[1]
    return np.array([[s, 0.0, ou], [0.0, s, ov]], np.float64)


def _warp(src: np.ndarray, M: np.ndarray, size: int) -> np.ndarray:
    return cv2.warpAffine(src, M, (size, size), flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
                          borderMode=cv2.BORDER_CONSTANT, borderValue=0)


def crop_part(rgb: np.ndarray, mask: np.ndarray, box: CropBox, size: int, outside_gain: float,
              origin: Tuple[float, float] = (0.0, 0.0), colour=None) -> Tuple[np.ndarray, np.ndarray]:
    """Steps 3-6. rgb HxWx3 uint8, mask HxW bool or uint8 (nonzero inside). Returns the network
    input (3, size, size) float32 and the masked image before normalisation (size, size, 3)
    float32 in [0, 1], from which the gradient map of eq 8 is computed. `colour`, when given,
    maps the warped float image (size, size, 3) in [0, 1] to another (training's colour
    jitter) before the masking."""
    M = warp_matrix(box, size, origin)
    img = _warp(np.ascontiguousarray(rgb), M, size).astype(np.float32) / 255.0
    m = _warp(np.where(mask, 255, 0).astype(np.uint8), M, size).astype(np.float32) / 255.0
    if colour is not None:
        img = colour(img)
    value = img * (outside_gain + (1.0 - outside_gain) * m)[:, :, None]
    net = (value - IMAGENET_MEAN) / IMAGENET_STD
    return np.ascontiguousarray(net.transpose(2, 0, 1)), value


def crop_to_pixels(c: Array, box: CropBox) -> Array:
    """Crop-normalised points (..., 2) in [0, 1]^2 to image pixels (..., 2)."""
    return (c - 0.5) * box.side + _pair(c, box.u, box.v)


def pixels_to_crop(uv: Array, box: CropBox) -> Array:
    """Image pixels (..., 2) to crop-normalised points (..., 2)."""
    return (uv - _pair(uv, box.u, box.v)) / box.side + 0.5


def crop_to_plane(c: Array, geometry: Array) -> Array:
    """Crop-normalised points (B, N, 2) and crop geometry (B, 4) to the normalised camera plane
    (B, N, 2): x_n = g0 + (c_x - 0.5) g2, y_n = g1 + (c_y - 0.5) g3."""
    return geometry[..., None, 0:2] + (c - 0.5) * geometry[..., None, 2:4]


def translation_targets(t: Array, geometry: Array, reference_depth: float) -> Array:
    """Part centres t (..., 3) in the camera frame (z > 0) to (du, dv, log(z / reference_depth))
    relative to crops of geometry (..., 4)."""
    z = t[..., 2]
    du = (t[..., 0] / z - geometry[..., 0]) / geometry[..., 2]
    dv = (t[..., 1] / z - geometry[..., 1]) / geometry[..., 3]
    log = torch.log if isinstance(t, torch.Tensor) else np.log
    return _stack([du, dv, log(z / reference_depth)])


def lift_translation(trans: Array, geometry: Array, reference_depth: float) -> Array:
    """Inverse of translation_targets: (du, dv, dz) (..., 3) to t (..., 3) in metres: the centre
    sits on the normalised camera plane at (g0 + du g2, g1 + dv g3), depth reference * e^dz."""
    exp = torch.exp if isinstance(trans, torch.Tensor) else np.exp
    z = reference_depth * exp(trans[..., 2])
    xn = geometry[..., 0] + trans[..., 0] * geometry[..., 2]
    yn = geometry[..., 1] + trans[..., 1] * geometry[..., 3]
    return _stack([xn * z, yn * z, z])


def _stack(xs: Sequence[Array]) -> Array:
    if isinstance(xs[0], torch.Tensor):
        return torch.stack(list(xs), dim=-1)
    return np.stack(xs, axis=-1)


def _pair(like: Array, a: float, b: float) -> Array:
    if isinstance(like, torch.Tensor):
        return torch.tensor([a, b], dtype=like.dtype, device=like.device)
    return np.array([a, b], dtype=np.float64)
