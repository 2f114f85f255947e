"""Writes the quantized case of quantize/model_writer_test.cc with the Python reference writer
(model/train/dfgap/model_file.py), so the test can compare the two writers byte for byte:

    /usr/bin/python3 quantize/write_model_case.py OUT
"""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "model", "train"))
from dfgap.model_file import write_model  # noqa: E402


def main() -> int:
    tensors = {
        "seg.conv.weight": np.array([[1, -127], [127, 0], [-5, 3]], np.int8),
        "seg.conv.bias": np.array([100, -7, 0], np.int32),
        "seg.norm.weight": np.array([0.5, 1.25e-7, -3.0], np.float32),
        "pose.head.weight": np.array([1.0, 2.0], np.float16),
        "pose.mask": np.array([0, 255, 3], np.uint8),
    }
    quant = {
        "seg.conv.weight": ([0.1, 1e-5, 3.0], [0, 0, 0], 0),
        "seg.conv.bias": ([0.001, 1e-7, 0.03], [0, 0, 0], 0),
        "pose.mask": ([0.0078125], [128], -1),
    }
    config = {"seg": {"image_size": 256, "eps": 1e-5, "name": "ünï"}, "pose": {"lr": 0.0005}}
    meta = {"name": "case", "producer": "dfgap-quantize", "producer_version": "1.0", "stages": ["seg", "pose"]}
    write_model(sys.argv[1], tensors, config, meta, quant)
    return 0


if __name__ == "__main__":
    sys.exit(main())
