"""A model file of the paper's sizes (dfgap.config "paper": 800 px segmentation, Rolling-UNet S,
ViT-S/14 at 224) with random weights, for timing only: nothing has been trained at that size
(docs/performance.md says so next to every figure taken from it).

    /usr/bin/python3 model/bench/random_model.py --out FILE [--config paper] [--seed 0]

The networks are built as dfgap.train builds them (their own initialisation, seeded) and written
as dfgap.export writes a checkpoint's state_dict, in f16 as the shipped model is.
"""

import argparse
import os
import sys

import numpy as np
import torch

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "train"))

from dfgap import config, export  # noqa: E402
from dfgap.model_file import write_model  # noqa: E402
from dfgap.pose_net import PoseNet  # noqa: E402
from dfgap.seg_net import SegmentationNet  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="random_model.py", description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("--config", default="paper", choices=sorted(config.PRESETS))
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args(argv)
    cfg = config.preset(a.config)
    torch.manual_seed(a.seed)
    tensors = {}
    for stage, net in (("seg", SegmentationNet(cfg["seg"])), ("pose", PoseNet(cfg["pose"]))):
        net.eval()
        arrays = export.stage_tensors(f"random {stage}", stage, net.state_dict())
        tensors.update({k: v.astype(np.float16) for k, v in arrays.items()})
    meta = {"name": f"dfgap-{a.config}-random", "producer": "model/bench/random_model.py", "producer_version": "1.0",
            "stages": ["seg", "pose"], "random_weights": True, "seed": a.seed,
            "note": "random initialisation, for timing only"}
    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    write_model(a.out, tensors, cfg, meta)
    print(f"wrote {a.out}: {a.config} config, {len(tensors)} tensors, random weights (seed {a.seed})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
