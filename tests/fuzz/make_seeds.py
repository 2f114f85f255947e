"""Writes the model-file fuzzer's seed corpus with the real writer (model/train/dfgap/model_file.py):
small valid files that between them hold every dtype, per-tensor and per-channel quantization,
a scalar, a zero-size tensor and both stages. Usage: /usr/bin/python3 make_seeds.py DIR"""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "model", "train"))
from dfgap.model_file import write_model  # noqa: E402


def main(out: str) -> None:
    os.makedirs(out, exist_ok=True)
    meta = {"name": "seed", "producer": "make_seeds", "producer_version": "1"}
    # The worked example of docs/model-format.md, byte for byte.
    write_model(os.path.join(out, "tiny.dfgm"),
                {"seg.w": np.array([1.0, -2.0], np.float32), "seg.q": np.array([[1, -1], [127, -128]], np.int8)},
                {"seg": {"image_size": 8}},
                {"name": "tiny", "producer": "docs", "producer_version": "1", "stages": ["seg"]},
                quant={"seg.q": ([0.5, 0.25], [0, -1], 0)})
    rng = np.random.default_rng(1)
    write_model(os.path.join(out, "both.dfgm"),
                {"seg.conv.weight": rng.standard_normal((2, 3, 1, 1)).astype(np.float16),
                 "seg.conv.bias": np.zeros(2, np.float32),
                 "seg.qconv.weight": np.arange(-6, 6, dtype=np.int8).reshape(2, 3, 1, 2),
                 "seg.empty": np.zeros((0, 4), np.float32),
                 "seg.scalar": np.array(3.5, np.float32),
                 "pose.u": np.arange(5, dtype=np.uint8),
                 "pose.b": np.array([7, -9], np.int32)},
                {"seg": {"image_size": 8}, "pose": {"crop_size": 14}}, dict(meta, stages=["seg", "pose"]),
                quant={"pose.u": ([0.1], [3], -1), "pose.b": ([0.01], [0], -1),
                       "seg.qconv.weight": ([0.1, 0.2, 0.3], [0, 0, 0], 1)})
    write_model(os.path.join(out, "pose.dfgm"), {"pose.x": np.ones((3, 2), np.float32)},
                {"pose": {}}, dict(meta, stages=["pose"]))


if __name__ == "__main__":
    main(sys.argv[1])
