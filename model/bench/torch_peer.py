"""The PyTorch peer of dfgap-bench (docs/performance.md), and the frame every peer reads.

    /usr/bin/python3 model/bench/torch_peer.py frame --model FILE --split DIR --out FRAME_DIR
    /usr/bin/python3 model/bench/torch_peer.py time --model FILE --frame FRAME_DIR --threads N
        [--iterations 20] [--warmup 2] --json OUT

frame: view 0 of the split as the network input (dfgap.golden.network_input: resized to
seg.image_size, /255) and one part's crop (the first detected part with a mask, else the first
ground-truth part: dfgap.golden's choice), as raw float32 NCHW files with frame.json.

time: the reference model in float32, eval mode, no_grad, torch.set_num_threads(N), over the
spans dfgap.onnx_export exports (its own wrapper modules, so each span is the same computation
as its ONNX graph), plus the segmentation stage up to the RPN's proposals; the spans take turns
frame by frame. Medians in milliseconds go to OUT as JSON.
"""

import argparse
import json
import os
import sys
import time

import numpy as np
import torch

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "train"))

from dfgap import golden, onnx_export  # noqa: E402
from dfgap.seg_data import dd  # noqa: E402
from dfgap.seg_net import LEVELS  # noqa: E402


def write_frame(model: str, split: str, out: str) -> None:
    cfg, seg, pose = onnx_export.load(model)
    name = dd.list_views(split)[0]
    view = dd.read_view(split, name, depth=False, segmentation=True)
    size = int(cfg["seg"]["image_size"])
    image = golden.network_input(view.rgb, size)
    with torch.no_grad():
        dets, _ = seg(image)
    masks, classes, chosen = golden._part_masks(view, dets[0], size, 1)
    crops, geoms, _ = golden._crops(view, masks, cfg["pose"])
    os.makedirs(out, exist_ok=True)
    arrays = {"image": image.numpy(), "crop": crops[:1].astype(np.float32), "geometry": geoms[:1].astype(np.float32),
              "cls": np.asarray(classes[:1], np.int64)}
    doc = {"source": f"{split} view 0 ({name}); crop of the first part from the {chosen.replace('_', ' ')}",
           "view": [int(view.rgb.shape[0]), int(view.rgb.shape[1])]}
    for key, a in arrays.items():
        fname = f"{key}.{'i64' if a.dtype == np.int64 else 'f32'}"
        np.ascontiguousarray(a).tofile(os.path.join(out, fname))
        doc[key] = {"file": fname, "shape": list(a.shape), "dtype": "int64" if a.dtype == np.int64 else "float32"}
    with open(os.path.join(out, "frame.json"), "w") as f:
        json.dump(doc, f, indent=1)
        f.write("\n")


def read_frame(frame_dir: str):
    with open(os.path.join(frame_dir, "frame.json")) as f:
        doc = json.load(f)
    out = {}
    for key in ("image", "crop", "geometry", "cls"):
        e = doc[key]
        out[key] = torch.from_numpy(np.fromfile(os.path.join(frame_dir, e["file"]), np.dtype(e["dtype"])).reshape(e["shape"]))
    return doc["source"], out


class _ToProposals(torch.nn.Module):
    """SegmentationNet.forward up to the RPN: what the engine's graph computes today."""

    def __init__(self, net):
        super().__init__()
        self.net = net

    def forward(self, image):
        from torchvision.models.detection.image_list import ImageList
        feats = self.net.features(image)
        s = image.shape[-1]
        pyramid = {k: feats[k] for k in LEVELS}
        proposals, _ = self.net.rpn(ImageList(image, [(s, s)]), pyramid)
        return proposals


def time_spans(model: str, frame_dir: str, threads: int, iterations: int, warmup: int):
    torch.set_num_threads(threads)
    cfg, seg, pose = onnx_export.load(model)
    source, x = read_frame(frame_dir)
    spans = {
        "backbone": (onnx_export._SegBackbone(seg), (x["image"],)),
        "features": (onnx_export._SegFeatures(seg), (x["image"],)),
        "proposals": (_ToProposals(seg), (x["image"],)),
        "seg_full": (onnx_export._SegFull(seg), (x["image"],)),
    }
    if pose is not None:
        spans["pose_vit"] = (onnx_export._PoseViT(pose), (x["crop"],))
        spans["pose_full"] = (onnx_export._PoseFull(pose), (x["crop"], x["geometry"], x["cls"]))
    ms = {k: [] for k in spans}
    with torch.no_grad():
        detections = int(spans["seg_full"][0](x["image"])[0].shape[0])
        for i in range(warmup + iterations):
            for k, (module, args) in spans.items():
                module.eval()
                t0 = time.perf_counter()
                module(*args)
                if i >= warmup:
                    ms[k].append((time.perf_counter() - t0) * 1e3)
    return {"peer": "pytorch", "version": torch.__version__, "blas": _blas(), "threads": threads,
            "iterations": iterations, "warmup": warmup, "frame": source, "detections": detections,
            "spans": {k: float(np.median(v)) for k, v in ms.items()}, "samples": ms}


def _blas() -> str:
    """Debian's torch calls the generic BLAS, which the alternatives system points at a library
    (deploy/setup.sh pins OpenBLAS)."""
    path = os.path.realpath("/etc/alternatives/libblas.so.3-" + _multiarch())
    return "OpenBLAS" if "openblas" in path else os.path.basename(os.path.dirname(path)) or "unknown"


def _multiarch() -> str:
    import sysconfig
    return sysconfig.get_config_var("MULTIARCH") or "x86_64-linux-gnu"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="torch_peer.py", description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    f = sub.add_parser("frame")
    f.add_argument("--model", required=True)
    f.add_argument("--split", required=True)
    f.add_argument("--out", required=True)
    t = sub.add_parser("time")
    t.add_argument("--model", required=True)
    t.add_argument("--frame", required=True)
    t.add_argument("--threads", type=int, default=1)
    t.add_argument("--iterations", type=int, default=20)
    t.add_argument("--warmup", type=int, default=2)
    t.add_argument("--json", required=True)
    a = ap.parse_args(argv)
    if a.cmd == "frame":
        torch.set_num_threads(1)
        write_frame(a.model, a.split, a.out)
        return 0
    result = time_spans(a.model, a.frame, a.threads, a.iterations, a.warmup)
    with open(a.json, "w") as out:
        json.dump(result, out, indent=1)
        out.write("\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
