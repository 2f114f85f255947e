"""Training samples of the segmentation stage: a view resized to the network's square input, its
instance targets for Mask R-CNN, and the targets of the mixture probability model (eqs 5-7).

Mixture component k supervises the k-th part of the view in file order (the first K parts that
stay visible after resizing); its targets are the part's pixel centroid (eq 5's c_gt, in [0, 1]
image coordinates), its share of the view's part pixels (eq 6's pi_gt) and, per pixel, the
component that owns it or "background" (K) for eq 7 — pixels of parts beyond K are ignored (-1).
The mixture model runs at stride 4 (seg_net.py), so the label map is sampled at the centre of each
4x4 cell.
"""

MPM_STRIDE = 4

import os
import sys
from typing import Dict, List, Tuple

import cv2
import numpy as np
import torch
from torch.utils.data import Dataset

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "..", "dataset", "python"))
import dfgap_dataset as dd  # noqa: E402


def resize_view(rgb: np.ndarray, instance: np.ndarray, size: int) -> Tuple[np.ndarray, np.ndarray]:
    """RGB by area averaging (the C++ preprocessing does the same), instance ids by nearest."""
    img = cv2.resize(rgb, (size, size), interpolation=cv2.INTER_AREA)
    inst = cv2.resize(instance, (size, size), interpolation=cv2.INTER_NEAREST)
    return img, inst


def segmentation_targets(instance: np.ndarray, parts: List, components: int) -> Dict[str, np.ndarray]:
    """instance (S, S) ids at network size; parts the view's annotations (file order)."""
    s = instance.shape[0]
    boxes, labels, masks = [], [], []
    centers = np.zeros((components, 2), np.float32)
    valid = np.zeros(components, np.float32)
    share = np.zeros(components, np.float32)
    pixel_label = np.full(instance.shape, components, np.int64)  # background
    pixel_label[instance >= 0] = -1  # parts beyond K: ignored unless assigned below
    k = 0
    for part in parts:
        m = instance == part.instance_id
        n = int(m.sum())
        if n == 0:
            continue
        ys, xs = np.nonzero(m)
        boxes.append([xs.min(), ys.min(), xs.max() + 1, ys.max() + 1])
        labels.append(part.cls + 1)
        masks.append(m)
        if k < components:
            centers[k] = [(xs.mean() + 0.5) / s, (ys.mean() + 0.5) / s]
            valid[k] = 1.0
            share[k] = n
            pixel_label[m] = k
            k += 1
    if share.sum() > 0:
        share /= share.sum()
    return {
        "boxes": np.asarray(boxes, np.float32).reshape(-1, 4),
        "labels": np.asarray(labels, np.int64),
        "masks": np.asarray(masks, np.uint8).reshape(-1, s, s),
        "centers": centers, "valid": valid, "pi_gt": share,
        "pixel_label": np.ascontiguousarray(pixel_label[MPM_STRIDE // 2::MPM_STRIDE, MPM_STRIDE // 2::MPM_STRIDE]),
    }


def random_crop(img: np.ndarray, inst: np.ndarray, side: int, rng: np.random.Generator):
    """A side x side window of the resized view at a random position: the same pixel scale as
    the full input, so anchors and part sizes match inference, at a fraction of the cost."""
    h, w = inst.shape
    y = int(rng.integers(0, h - side + 1))
    x = int(rng.integers(0, w - side + 1))
    return img[y:y + side, x:x + side].copy(), inst[y:y + side, x:x + side].copy()


class SegmentationDataset(Dataset):
    def __init__(self, split_dir: str, size: int, components: int, train: bool, seed: int = 0,
                 train_crop: int = 0):
        self.split_dir = split_dir
        self.names = dd.list_views(split_dir)
        if not self.names:
            raise ValueError(f"{split_dir}: no views in index.txt")
        self.size, self.components, self.train = size, components, train
        self.seed = seed
        if train_crop and not (0 < train_crop <= size and train_crop % 32 == 0):
            raise ValueError(f"seg.train_crop {train_crop}: 0 (off) or a multiple of 32 up to image_size {size}")
        self.train_crop = int(train_crop)

    def __len__(self) -> int:
        return len(self.names)

    def __getitem__(self, i: int):
        v = dd.read_view(self.split_dir, self.names[i], depth=False)
        img, inst = resize_view(v.rgb, v.instance, self.size)
        if self.train:
            rng = np.random.default_rng([self.seed, i, int(torch.randint(1 << 30, (1,)))])
            if self.train_crop:
                img, inst = random_crop(img, inst, self.train_crop, rng)
            if rng.random() < 0.5:  # part classes are mirror-invariant; poses are not used here
                img, inst = img[:, ::-1].copy(), inst[:, ::-1].copy()
            gain = rng.uniform(0.75, 1.25, size=3) * rng.uniform(0.8, 1.2)
            img = np.clip(img.astype(np.float32) * gain + rng.uniform(-12, 12), 0, 255).astype(np.uint8)
        t = segmentation_targets(inst, v.parts, self.components)
        image = torch.from_numpy(img).permute(2, 0, 1).float() / 255.0
        target = {"boxes": torch.from_numpy(t["boxes"]), "labels": torch.from_numpy(t["labels"]),
                  "masks": torch.from_numpy(t["masks"])}
        mpm = {k: torch.from_numpy(t[k]) for k in ("centers", "valid", "pi_gt", "pixel_label")}
        return image, target, mpm, self.names[i]


def collate(items):
    images = torch.stack([it[0] for it in items])
    targets = [it[1] for it in items]
    mpm = {k: torch.stack([it[2][k] for it in items]) for k in items[0][2]}
    names = [it[3] for it in items]
    return images, targets, mpm, names
