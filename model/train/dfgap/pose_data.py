"""Training samples of the pose stage: one per annotated part with at least pose.min_pixels
visible pixels (counted on the ground-truth instance map), each the part crop of crop.py with
its geometry, the class, the ground-truth pose and the crop-relative translation targets, and
the gradient map of eq 8.

Speed. Reading a 320x320 view (png + npz, checked) costs about 10 ms, i.e. 10x the rest of a
sample, and the trainer reads in its own process. So the dataset cuts every part's "window"
out of its view once: the part's box plus the largest crop the augmentation can ask for
(half side * e^aug_scale + aug_shift * side, + 2 pixels for the bilinear neighbours), at the
image's own resolution, clipped to the image. Warping from the window with its origin offset
samples exactly the pixels the full-image warp would (outside the image both see the constant
0 border), so a window crop equals a full-image crop. The windows of a split are built in
memory when the dataset is made, or loaded from a file written once by

    /usr/bin/python3 -m dfgap.pose_data cache --split DIR [--out FILE] [--config edge]

(default FILE: DIR/pose_windows.npz, which pose.crop_cache "auto" picks up; the file records
crop_context, min_pixels and the augmentation margins, and is rebuilt in memory, with a warning,
when they differ from the config's).

Measured on this project's 2-core machine (one thread, the other core busy): building windows
runs at ~100 views/s (the view reads dominate); gapart-synth/train gives ~36k parts and ~1.1 GB
of windows (500 views: 3021 parts, 90 MiB, 5.1 s; the file of those loads in 0.2 s); random
augmented training items come at ~1700/s, against ~40 crops/s of edge-model training, so data
costs about 2% of a step.

Augmentation (training only): crop centre shifted by up to aug_shift * side per axis, side
scaled by e^U(-aug_scale, aug_scale) (imitating boxes from predicted masks), per-channel colour
gain and offset, and with aug_colour a 1-pixel erosion or dilation of the mask half the time.
No flips: mirroring changes the handedness of the part frames. The random stream of sample i is
seeded by (train.seed, i, a draw from torch's generator), as in seg_data, so a resumed run
replays it.
"""

import argparse
import math
import os
import sys
import time
from typing import Dict, List, Optional

import cv2
import numpy as np
import torch
from torch.utils.data import Dataset

from . import config as config_mod
from .crop import MIN_SIDE, CropBox, crop_part, mask_box, translation_targets, warp_matrix
from .pose_losses import gradient_map

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "..", "dataset", "python"))
import dfgap_dataset as dd  # noqa: E402

CACHE_NAME = "pose_windows.npz"
CACHE_VERSION = 2
_KERNEL = np.ones((3, 3), np.uint8)


def window_half(side: float, aug_shift: float, aug_scale: float) -> float:
    """Half the window edge, in pixels, that holds every augmented crop of a part of this side."""
    return side * (0.5 * math.exp(aug_scale) + aug_shift) + 2.0


class PartWindows:
    """Every usable part of a split: its window (RGB and own mask, uint8, packed into one flat
    buffer), the window's origin in the image, the crop box, K, class and camera-frame pose."""

    FIELDS = ("offset", "shape", "origin", "scale", "box", "K", "R", "t", "cls", "view", "pixels", "depth_data")

    def __init__(self, arrays: Dict[str, np.ndarray], names: List[str], params: np.ndarray):
        self.a = arrays
        self.names = names
        self.params = params

    def __len__(self) -> int:
        return int(self.a["cls"].shape[0])

    @staticmethod
    def params_for(cfg: Dict) -> np.ndarray:
        return np.array([CACHE_VERSION, cfg["crop_context"], cfg["min_pixels"], cfg["aug_shift"], cfg["aug_scale"],
                         cfg.get("min_crop_side", MIN_SIDE), cfg.get("window_oversample", 0.0),
                         float(cfg.get("depth_target", "self") == "gt"), cfg["crop_size"]], np.float64)

    @classmethod
    def build(cls, split_dir: str, cfg: Dict, progress: bool = False) -> "PartWindows":
        names = dd.list_views(split_dir)
        if not names:
            raise ValueError(f"{split_dir}: no views")
        rec = {k: [] for k in cls.FIELDS}
        chunks, depth_chunks, offset, t0 = [], [], 0, time.time()
        with_depth = cfg.get("depth_target", "self") == "gt"
        oversample = float(cfg.get("window_oversample", 0.0))
        for vi, name in enumerate(names):
            v = dd.read_view(split_dir, name, depth=with_depth)
            h, w = v.instance.shape
            for part in v.parts:
                mask = v.instance == part.instance_id
                npx = int(mask.sum())
                if npx < cfg["min_pixels"]:
                    continue
                box = mask_box(mask, cfg["crop_context"], cfg.get("min_crop_side", MIN_SIDE))
                half = window_half(box.side, cfg["aug_shift"], cfg["aug_scale"])
                x0, x1 = max(0, int(math.floor(box.u - half))), min(w, int(math.ceil(box.u + half)) + 1)
                y0, y1 = max(0, int(math.floor(box.v - half))), min(h, int(math.ceil(box.v + half)) + 1)
                win = np.concatenate([v.rgb[y0:y1, x0:x1], mask[y0:y1, x0:x1, None].astype(np.uint8)], axis=2)
                dwin = v.depth[y0:y1, x0:x1] if with_depth else None
                sx = sy = 1.0
                if oversample > 0 and box.side > oversample * cfg["crop_size"]:
                    # a large part's crop is a downscale anyway: keep its window at the crop's scale
                    f = oversample * cfg["crop_size"] / box.side
                    nw, nh = max(1, round((x1 - x0) * f)), max(1, round((y1 - y0) * f))
                    sx, sy = nw / (x1 - x0), nh / (y1 - y0)
                    win = cv2.resize(win, (nw, nh), interpolation=cv2.INTER_AREA)
                    if dwin is not None:
                        dwin = cv2.resize(dwin, (nw, nh), interpolation=cv2.INTER_NEAREST)
                chunks.append(win.reshape(-1))
                if dwin is not None:
                    depth_chunks.append(dwin.astype(np.float16).reshape(-1))
                rec["offset"].append(offset)
                offset += win.size
                rec["shape"].append(win.shape[:2])
                rec["origin"].append((x0, y0))
                rec["scale"].append((sx, sy))
                rec["box"].append((box.u, box.v, box.side))
                rec["K"].append(v.meta.K)
                rec["R"].append(part.pose_camera.R)
                rec["t"].append(part.pose_camera.t)
                rec["cls"].append(part.cls)
                rec["view"].append(vi)
                rec["pixels"].append(npx)
            if progress and (vi + 1) % 500 == 0:
                print(f"{split_dir}: {vi + 1}/{len(names)} views, {len(rec['cls'])} parts, "
                      f"{offset / 2**20:.0f} MiB, {time.time() - t0:.0f} s", file=sys.stderr, flush=True)
        if not rec["cls"]:
            raise ValueError(f"{split_dir}: no part with at least {cfg['min_pixels']} pixels")
        dtypes = {"offset": np.int64, "shape": np.int32, "origin": np.int32, "scale": np.float64, "box": np.float64,
                  "K": np.float64, "R": np.float64, "t": np.float64, "cls": np.int64, "view": np.int32,
                  "pixels": np.int32}
        arrays = {k: np.asarray(rec[k], dtypes[k]) for k in dtypes}
        arrays["data"] = np.concatenate(chunks)
        # depth pixel i of window j sits at offset_j / 4 + i (one depth per RGBA pixel)
        arrays["depth_data"] = np.concatenate(depth_chunks) if depth_chunks else np.zeros(0, np.float16)
        return cls(arrays, names, cls.params_for(cfg))

    def save(self, path: str) -> None:
        tmp = path + ".tmp.npz"
        np.savez(tmp, names=np.array(self.names), params=self.params, **self.a)
        os.replace(tmp, path)

    @classmethod
    def load(cls, path: str) -> "PartWindows":
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in cls.FIELDS + ("data",)}
            return cls(arrays, [str(s) for s in z["names"]], z["params"])

    def window(self, i: int):
        h, w = self.a["shape"][i]
        o = self.a["offset"][i]
        win = self.a["data"][o:o + h * w * 4].reshape(h, w, 4)
        return win[:, :, :3], win[:, :, 3], tuple(float(x) for x in self.a["origin"][i])

    def depth_window(self, i: int) -> np.ndarray:
        h, w = self.a["shape"][i]
        o = int(self.a["offset"][i]) // 4
        return self.a["depth_data"][o:o + h * w].reshape(h, w)

    def to_window(self, box: CropBox, i: int) -> CropBox:
        """An image-space crop box in the pixels of window i (cut at its origin, maybe scaled)."""
        x0, y0 = (float(x) for x in self.a["origin"][i])
        sx, sy = (float(x) for x in self.a["scale"][i])
        if sx == 1.0 and sy == 1.0:
            return box
        # cv2.resize maps pixel centres: x' = (x + 0.5) s - 0.5; the crop stays square
        return CropBox((box.u - x0 + 0.5) * sx - 0.5, (box.v - y0 + 0.5) * sy - 0.5, box.side * sx)


def load_windows(split_dir: str, cfg: Dict, progress: bool = True) -> PartWindows:
    """The windows of a split as pose.crop_cache says: a file when it exists and matches the
    config, else built from the views."""
    choice = cfg.get("crop_cache", "auto")
    path = None if choice == "off" else (os.path.join(split_dir, CACHE_NAME) if choice == "auto" else choice)
    if path and os.path.isfile(path):
        w = PartWindows.load(path)
        if np.array_equal(w.params, PartWindows.params_for(cfg)):
            return w
        print(f"{path}: made with other crop settings {w.params.tolist()}; rebuilding in memory",
              file=sys.stderr)
    elif path and choice != "auto":
        raise FileNotFoundError(f"pose.crop_cache {path}: no such file")
    return PartWindows.build(split_dir, cfg, progress=progress)


def colour_jitter(rng: np.random.Generator):
    gain = (rng.uniform(0.85, 1.15, size=3) * rng.uniform(0.8, 1.2)).astype(np.float32)
    shift = np.float32(rng.uniform(-0.05, 0.05))
    return lambda img: np.clip(img * gain + shift, 0.0, 1.0)


class PosePartDataset(Dataset):
    def __init__(self, split_dir: str, cfg: Dict, train: bool, seed: int = 0,
                 windows: Optional[PartWindows] = None):
        self.cfg, self.train, self.seed = cfg, train, seed
        self.windows = windows if windows is not None else load_windows(split_dir, cfg)
        self.size = int(cfg["crop_size"])
        self.reference_depth = float(cfg["reference_depth"])

    def __len__(self) -> int:
        return len(self.windows)

    def __getitem__(self, i: int) -> Dict[str, torch.Tensor]:
        a, cfg = self.windows.a, self.cfg
        rgb, mask, origin = self.windows.window(i)
        u, v, side = (float(x) for x in a["box"][i])
        colour = None
        if self.train:
            rng = np.random.default_rng([self.seed, i, int(torch.randint(1 << 30, (1,)))])
            u += side * rng.uniform(-cfg["aug_shift"], cfg["aug_shift"])
            v += side * rng.uniform(-cfg["aug_shift"], cfg["aug_shift"])
            side *= math.exp(rng.uniform(-cfg["aug_scale"], cfg["aug_scale"]))
            if cfg["aug_colour"]:
                colour = colour_jitter(rng)
                r = rng.random()
                if r < 0.25:
                    mask = cv2.erode(mask, _KERNEL)
                elif r < 0.5:
                    mask = cv2.dilate(mask, _KERNEL)
        box = CropBox(u, v, side)
        K = a["K"][i]
        wbox = self.windows.to_window(box, i)
        scaled = wbox is not box
        crop, value = crop_part(rgb, mask, wbox, self.size, cfg["outside_mask_gain"],
                                (0.0, 0.0) if scaled else origin, colour)
        geometry = box.geometry(K)
        target = translation_targets(a["t"][i], geometry.astype(np.float64), self.reference_depth)
        extra = {}
        if cfg.get("depth_target", "self") == "gt":
            M = warp_matrix(wbox, self.size, (0.0, 0.0) if scaled else origin)
            d = cv2.warpAffine(self.windows.depth_window(i).astype(np.float32), M, (self.size, self.size),
                               flags=cv2.INTER_NEAREST | cv2.WARP_INVERSE_MAP, borderMode=cv2.BORDER_CONSTANT,
                               borderValue=0)
            extra["depth"] = torch.from_numpy(d)[None]
        return {**extra,
            "crop": torch.from_numpy(crop),
            "geometry": torch.from_numpy(geometry),
            "K": torch.from_numpy(K.astype(np.float32)),
            "cls": torch.tensor(int(a["cls"][i])),
            "R": torch.from_numpy(a["R"][i].astype(np.float32)),
            "t": torch.from_numpy(a["t"][i].astype(np.float32)),
            "trans_target": torch.from_numpy(target.astype(np.float32)),
            "gradient": torch.from_numpy(gradient_map(value))[None],
            "box": torch.tensor([u, v, side], dtype=torch.float32),
        }


def collate(items: List[Dict[str, torch.Tensor]]) -> Dict[str, torch.Tensor]:
    return {k: torch.stack([it[k] for it in items]) for k in items[0]}


def _cache_main(args) -> int:
    cfg = config_mod.preset(args.config)
    for o in args.set:
        config_mod.apply_override(cfg, o)
    pose = cfg["pose"]
    out = args.out or os.path.join(args.split, CACHE_NAME)
    t0 = time.time()
    w = PartWindows.build(args.split, pose, progress=True)
    w.save(out)
    print(f"{out}: {len(w)} parts of {len(w.names)} views, {w.a['data'].nbytes / 2**20:.1f} MiB of windows, "
          f"{time.time() - t0:.1f} s")
    return 0


def _bench_main(args) -> int:
    torch.set_num_threads(1)
    cfg = config_mod.preset(args.config)
    ds = PosePartDataset(args.split, cfg["pose"], train=True)
    n = min(args.items, len(ds))
    idx = torch.randperm(len(ds))[:n].tolist()
    t0 = time.time()
    for i in idx:
        ds[i]
    dt = time.time() - t0
    print(f"{n} random training items in {dt:.2f} s: {n / dt:.0f} items/s")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="dfgap.pose_data", description="pose-stage part windows")
    sub = ap.add_subparsers(dest="cmd", required=True)
    c = sub.add_parser("cache", help="write a split's part windows to one .npz")
    c.add_argument("--split", required=True)
    c.add_argument("--out", help=f"default SPLIT/{CACHE_NAME}")
    c.add_argument("--config", default="edge")
    c.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE")
    b = sub.add_parser("bench", help="random training items per second")
    b.add_argument("--split", required=True)
    b.add_argument("--config", default="edge")
    b.add_argument("--items", type=int, default=500)
    args = ap.parse_args(sys.argv[1:] if argv is None else argv)
    try:
        return _cache_main(args) if args.cmd == "cache" else _bench_main(args)
    except (config_mod.ConfigError, ValueError, OSError) as e:
        print(f"dfgap.pose_data: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
