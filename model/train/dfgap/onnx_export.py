"""ONNX exports of the two stages for the peer benchmarks (OpenCV DNN 4.6, ONNX Runtime):

    /usr/bin/python3 -m dfgap.onnx_export --model FILE.dfgm --out DIR [--opset 13]
        [--seg-batch 1] [--pose-batch 1] [--graph NAME ...] [--threads 1]

Each graph goes to its own DIR/<graph>.onnx with fixed input shapes (the batch sizes above, the
model's seg.image_size S and pose.crop_size C); DIR/manifest.json describes them
(docs/model-format.md, "ONNX exports and golden tensors"):

  seg_features         image (B, 3, S, S) RGB in [0, 1] -> p2..p5 and the mixture model's mu,
                       sigma, rho, pi (softmax of its logits), background: SegmentationNet.features,
                       opset --opset. The Rolling-UNet rolls channel c by c pixels with
                       GatherElements, which OpenCV 4.6 has no layer for: ONNX Runtime only.
  seg_backbone_opencv  image -> the Rolling-UNet's global, stride4, stride8 maps, for OpenCV 4.6: the
                       channel roll written as the tensor concatenated with itself along the rolled
                       axis and a depthwise convolution with one-hot kernels (roll_by_conv, bit
                       exact). The mixture model cannot follow: OpenCV 4.6 does not broadcast a
                       computed (B, K, 1, 1) tensor against a (B, K, H, W) one.
  seg_full             image (1, 3, S, S) -> boxes, labels, scores, masks: the whole stage with
                       torchvision's RPN and RoI heads in eval mode, opset max(--opset, 11). OpenCV
                       4.6 has no TopK, NonZero, NonMaxSuppression or RoiAlign: ONNX Runtime only.
  pose_vit             crop (N, 3, C, C) normalised -> cls (N, D), patches (N, D, C/14, C/14).
  pose_full            crop, geometry (N, 4), cls (N,) int64 -> every PoseNet output, opset
                       max(--opset, 16): the depth head samples the patch tokens with grid_sample
                       (GridSample, opset 16 in torch 1.13). torch 1.13 has no ONNX symbolic for
                       atan2 (the keypoint encoding's azimuth); this module registers one. OpenCV
                       4.6 has no GridSample: ONNX Runtime only.

After torch's export every graph is tidied without changing what it computes (_tidy), checked
with onnx.checker, and run through OpenCV DNN (cv2.dnn.readNetFromONNX, in a child process) on a
fixed seeded input; its outputs are compared with torch's on that input (max absolute error, and
that over the largest |torch value|). Graphs OpenCV rejects are listed with its first error.

Needs python3-onnx (Debian 12: 1.12). ONNX Runtime is not packaged in Debian 12, so the graphs
only it can run are checked structurally here and run by the C++ engine's bench tool. Exit
status: 0 done; 2 bad input (a missing or damaged model file; one line); 1 a graph did not export
(the others are written, and the manifest says why).
"""

import argparse
import contextlib
import json
import math
import os
import re
import sys
import warnings
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

from . import rolling_unet
from .model_file import ModelFileError, file_sha256

GRAPHS = ("seg_features", "seg_backbone_opencv", "seg_full", "pose_vit", "pose_full")
BACKBONE_OUTPUTS = ("global", "stride4", "stride8")
SEG_FEATURE_OUTPUTS = ("p2", "p3", "p4", "p5", "mpm_mu", "mpm_sigma", "mpm_rho", "mpm_pi", "mpm_background")
POSE_OUTPUTS = ("R", "t", "keypoints", "keypoint_depth", "points_3d", "log_var_rot", "log_var_t", "x_axis",
                "y_axis", "trans", "keypoint_plane", "keypoint_dz")
INPUT_SEED = 1234


class ExportError(RuntimeError):
    pass


def _onnx():
    try:
        import onnx
    except ImportError as e:
        raise ExportError("the ONNX exports need the onnx Python package (Debian: apt-get install python3-onnx)") from e
    return onnx


# ---------------------------------------------------------------------------------------------
# Export-time pieces


class _SegFeatures(nn.Module):
    def __init__(self, net: nn.Module):
        super().__init__()
        self.net = net

    def forward(self, image: torch.Tensor):
        f = self.net.features(image)
        if "mpm_pi_logits" in f:
            f["mpm_pi"] = torch.softmax(f["mpm_pi_logits"], dim=1)
        return tuple(f[k] for k in SEG_FEATURE_OUTPUTS if k in f)


class _SegBackbone(nn.Module):
    def __init__(self, net: nn.Module):
        super().__init__()
        self.net = net

    def forward(self, image: torch.Tensor):
        b = self.net.backbone((image - self.net.mean) / self.net.std)
        return tuple(b[k] for k in BACKBONE_OUTPUTS)


class _SegFull(nn.Module):
    def __init__(self, net: nn.Module):
        super().__init__()
        self.net = net

    def forward(self, image: torch.Tensor):
        dets, _ = self.net(image)
        d = dets[0]
        return d["boxes"], d["labels"], d["scores"], d["masks"]


class _PoseViT(nn.Module):
    def __init__(self, net: nn.Module):
        super().__init__()
        self.vit = net.vit

    def forward(self, crop: torch.Tensor):
        return self.vit(crop)


class _PoseFull(nn.Module):
    def __init__(self, net: nn.Module):
        super().__init__()
        self.net = net

    def forward(self, crop: torch.Tensor, geometry: torch.Tensor, cls: torch.Tensor):
        out = self.net(crop, geometry, cls)
        return tuple(out[k] for k in POSE_OUTPUTS)


def roll_by_conv(x: torch.Tensor, dim: int, sign: int = 1) -> torch.Tensor:
    """rolling_unet.channel_roll for fixed shapes in ops OpenCV 4.6 has: channel c of (B, C, H, W)
    rolled circularly by sign * c along dim. With T = x concatenated with itself along dim
    (T[k] = x[k mod n]) and s_c = sign * c mod n, out[i] = x[(i - s_c) mod n] = T[i + n - s_c],
    a valid depthwise convolution of T with a length-(n + 1) kernel that is 1 at n - s_c and 0
    elsewhere. Every output is 1 * x plus exact zeros, so it equals channel_roll bit for bit."""
    c, n = int(x.shape[1]), int(x.shape[dim])
    shifts = (np.arange(c) * sign) % n
    k = np.zeros((c, 1, n + 1), np.float32)
    k[np.arange(c), 0, n - shifts] = 1.0
    weight = torch.from_numpy(k[:, :, :, None] if dim == 2 else k[:, :, None, :]).to(x.dtype)
    return F.conv2d(torch.cat([x, x], dim=dim), weight, groups=c)


@contextlib.contextmanager
def _opencv_rolls():
    original = rolling_unet.channel_roll
    rolling_unet.channel_roll = roll_by_conv
    try:
        yield
    finally:
        rolling_unet.channel_roll = original


def _atan2_symbolic(g, y, x):
    """atan2(y, x) from ONNX ops: atan(y / x), + pi where x < 0 <= y, - pi where x < 0 and y < 0;
    +-pi/2 (0 for y = 0) where x = 0."""
    def const(v):
        return g.op("Constant", value_t=torch.tensor(v, dtype=torch.float32))
    zero = const(0.0)
    base = g.op("Atan", g.op("Div", y, x))
    y_neg = g.op("Less", y, zero)
    x_neg = g.op("Less", x, zero)
    fix = g.op("Where", x_neg, g.op("Where", y_neg, const(-math.pi), const(math.pi)), zero)
    on_axis = g.op("Where", g.op("Greater", y, zero), const(math.pi / 2),
                   g.op("Where", y_neg, const(-math.pi / 2), zero))
    return g.op("Where", g.op("Equal", x, zero), on_axis, g.op("Add", base, fix))


_ATAN2_REGISTERED = False


def _register_atan2() -> None:
    global _ATAN2_REGISTERED
    if not _ATAN2_REGISTERED:
        torch.onnx.register_custom_op_symbolic("aten::atan2", _atan2_symbolic, 9)
        _ATAN2_REGISTERED = True


# ---------------------------------------------------------------------------------------------
# Graph tidying (onnx)


def _subgraphs(node):
    onnx = _onnx()
    for a in node.attribute:
        if a.type == onnx.AttributeProto.GRAPH:
            yield a.g
        elif a.type == onnx.AttributeProto.GRAPHS:
            yield from a.graphs


def _names_read(graph) -> set:
    """Every value name the graph's nodes read, subgraphs (If branches) included."""
    names = set()
    for node in graph.node:
        names.update(i for i in node.input if i)
        for sub in _subgraphs(node):
            names |= _names_read(sub)
    return names


def _int_div(a, b):
    return np.trunc(a / b).astype(a.dtype) if a.dtype.kind in "iu" else (a / b).astype(a.dtype)


def _reshape(a, shape, allowzero=0):
    shape = [int(s) for s in shape]
    if not allowzero:
        shape = [a.shape[i] if s == 0 else s for i, s in enumerate(shape)]
    return a.reshape(shape)


def _slice(a, starts, ends, axes=None, steps=None):
    axes = range(len(starts)) if axes is None else [int(x) % a.ndim for x in axes]
    steps = [1] * len(starts) if steps is None else steps
    index = [slice(None)] * a.ndim
    for ax, s, e, st in zip(axes, starts, ends, steps):
        index[ax] = slice(int(s), int(max(min(e, 2 ** 62), -2 ** 62)), int(st))
    return a[tuple(index)]


def _fold_ops():
    """ONNX ops computed here when all their inputs are constants (shape and index arithmetic):
    numpy, in the inputs' dtypes (float32 arithmetic is IEEE in both numpy and the runtimes)."""
    onnx = _onnx()
    from onnx import numpy_helper
    from onnx.mapping import TENSOR_TYPE_TO_NP_TYPE

    def attr(node, name, default=None):
        for a in node.attribute:
            if a.name == name:
                return onnx.helper.get_attribute_value(a)
        return default

    return {
        "Add": lambda n, a, b: a + b, "Sub": lambda n, a, b: a - b, "Mul": lambda n, a, b: a * b,
        "Div": lambda n, a, b: _int_div(a, b), "Neg": lambda n, a: -a,
        "Mod": lambda n, a, b: np.fmod(a, b) if attr(n, "fmod", 0) else np.mod(a, b),
        "Equal": lambda n, a, b: a == b, "Less": lambda n, a, b: a < b, "Greater": lambda n, a, b: a > b,
        "Not": lambda n, a: np.logical_not(a), "And": lambda n, a, b: np.logical_and(a, b),
        "Where": lambda n, c, a, b: np.where(c, a, b),
        "Cast": lambda n, a: a.astype(TENSOR_TYPE_TO_NP_TYPE[attr(n, "to")]),
        "Gather": lambda n, a, i: np.take(a, i, axis=attr(n, "axis", 0)),
        "Unsqueeze": lambda n, a, axes: np.expand_dims(a, tuple(int(x) % (a.ndim + len(axes)) for x in axes)),
        "Squeeze": lambda n, a, axes=None: np.squeeze(a, None if axes is None else tuple(int(x) % a.ndim for x in axes)),
        "Concat": lambda n, *xs: np.concatenate(xs, axis=attr(n, "axis")),
        "ConstantOfShape": lambda n, s: np.full([int(v) for v in s], numpy_helper.to_array(attr(n, "value"))[0]
                                                if attr(n, "value") is not None else np.float32(0)),
        "Expand": lambda n, a, s: np.broadcast_to(a, np.broadcast_shapes(a.shape, tuple(int(v) for v in s))).copy(),
        "Range": lambda n, s, l, d: np.arange(s, l, d).astype(s.dtype),
        "Reshape": lambda n, a, s: _reshape(a, s, attr(n, "allowzero", 0)),
        "Slice": lambda n, a, s, e, axes=None, steps=None: _slice(a, s, e, axes, steps),
        "Transpose": lambda n, a: np.transpose(a, attr(n, "perm")),
    }


def _static_shape(vi) -> Optional[List[int]]:
    """The value's shape if shape inference fixed every dimension (None when the shape or a
    dimension is unknown: an unknown shape has no 'shape' field, not an empty one)."""
    t = vi.type.tensor_type
    if not t.HasField("shape") or not all(d.HasField("dim_value") for d in t.shape.dim):
        return None
    return [d.dim_value for d in t.shape.dim]


FOLD_LIMIT = 1 << 14  # elements: a larger constant result stays computed in the graph


def _fold_constants(model) -> int:
    """Replaces top-level nodes whose inputs are all constants (or Shape of a tensor whose shape is
    static) by initialisers; returns how many."""
    onnx = _onnx()
    from onnx import numpy_helper
    g = model.graph
    ops = _fold_ops()
    inferred = onnx.shape_inference.infer_shapes(model)
    static = {}
    for vi in list(inferred.graph.value_info) + list(inferred.graph.input) + list(inferred.graph.output):
        shape = _static_shape(vi)
        if shape is not None:
            static[vi.name] = shape
    consts = {t.name: numpy_helper.to_array(t) for t in g.initializer}
    folded, kept = 0, []
    for node in g.node:
        value = None
        if node.op_type == "Constant" and len(node.attribute) == 1 and node.attribute[0].name == "value":
            value = numpy_helper.to_array(node.attribute[0].t)
        elif node.op_type == "Shape" and node.input[0] in static and not node.attribute:
            value = np.array(static[node.input[0]], np.int64)
        elif node.op_type in ops and len(node.output) == 1 and all(i in consts for i in node.input if i) \
                and not list(_subgraphs(node)):
            args = [consts[i] if i else None for i in node.input]
            while args and args[-1] is None:
                args.pop()
            try:
                value = np.asarray(ops[node.op_type](node, *args))
            except (ValueError, TypeError, IndexError):
                value = None
        if node.op_type == "Constant":
            if value is not None:
                consts[node.output[0]] = value
            kept.append(node)
        elif value is not None and value.size <= FOLD_LIMIT:
            consts[node.output[0]] = value
            g.initializer.append(numpy_helper.from_array(value, node.output[0]))
            folded += 1
        else:
            kept.append(node)
    del g.node[:]
    g.node.extend(kept)
    return folded


def _tidy(model, for_opencv: bool) -> List[str]:
    """In place, without changing what the graph computes; returns what was changed."""
    onnx = _onnx()
    from onnx import numpy_helper
    g = model.graph
    notes: List[str] = []
    inits = {t.name: t for t in g.initializer}
    outputs = {o.name for o in g.output}
    kept, copied = [], 0
    for node in g.node:
        if node.op_type == "Identity" and node.input[0] in inits and node.output[0] not in outputs:
            t = onnx.TensorProto()
            t.CopyFrom(inits[node.input[0]])
            t.name = node.output[0]
            g.initializer.append(t)
            copied += 1
        else:
            kept.append(node)
    del g.node[:]
    g.node.extend(kept)
    if copied:
        notes.append(f"{copied} de-duplicated initialisers copied back (Identity nodes removed)")

    folded = _fold_constants(model)
    if folded:
        notes.append(f"{folded} nodes of constant shape and index arithmetic folded into initialisers")

    inferred = onnx.shape_inference.infer_shapes(model)
    shapes = {}
    for vi in list(inferred.graph.value_info) + list(inferred.graph.output):
        shape = _static_shape(vi)
        if shape:
            shapes[vi.name] = shape
    fixed = 0
    init_names = {t.name for t in g.initializer}
    for node in g.node:
        if node.op_type == "Expand" and node.output[0] in shapes and node.input[1] not in init_names:
            name = node.output[0] + "__static_shape"
            g.initializer.append(numpy_helper.from_array(np.array(shapes[node.output[0]], np.int64), name))
            node.input[1] = name
            fixed += 1
    if fixed:
        notes.append(f"{fixed} Expand shapes made constant")

    # OpenCV 4.6 applies a per-channel constant of an elementwise op only along axis 1 of a 4-D
    # tensor or the last axis of a 2-D one: for the last axis of a 3-D tensor (the ViT's
    # LayerNorm gains, every Linear's bias) it fails, for that of a 4-D one (the channel-last
    # LayerNorms and Linears of the Rolling-UNet) it computes wrong values. x op w with w (D,)
    # along x's last axis is the same as reshape(reshape(x, (-1, D)) op w, x's shape).
    arrays = {t.name: t for t in g.initializer}
    new_nodes, wrapped = [], 0
    for node in g.node:
        shape = shapes.get(node.output[0])
        if node.op_type in ("Add", "Sub", "Mul", "Div") and shape and len(shape) >= 3 and len(node.input) == 2:
            k = next((k for k, name in enumerate(node.input) if name in arrays and list(arrays[name].dims) == [shape[-1]]), None)
            other = node.input[1 - k] if k is not None else None
            if k is not None and shapes.get(other) == shape:
                base = node.output[0]
                flat_shape, back_shape = base + "__2d_shape", base + "__nd_shape"
                g.initializer.extend([numpy_helper.from_array(np.array([-1, shape[-1]], np.int64), flat_shape),
                                      numpy_helper.from_array(np.array(shape, np.int64), back_shape)])
                inputs = list(node.input)
                inputs[1 - k] = base + "__2d"
                new_nodes += [onnx.helper.make_node("Reshape", [other, flat_shape], [base + "__2d"]),
                              onnx.helper.make_node(node.op_type, inputs, [base + "__2d_out"]),
                              onnx.helper.make_node("Reshape", [base + "__2d_out", back_shape], [base])]
                wrapped += 1
                continue
        new_nodes.append(node)
    del g.node[:]
    g.node.extend(new_nodes)
    if wrapped:
        notes.append(f"{wrapped} elementwise ops with a constant along the last axis computed on a 2-D view")

    if for_opencv:
        new_nodes, rewritten = [], 0
        consts = {t.name for t in g.initializer} | {o for n in g.node if n.op_type == "Constant" for o in n.output}
        for node in g.node:
            if node.op_type == "Clip" and len(node.input) == 3 and not node.input[1] and node.input[2] in consts:
                # clamp(x, max=m) = x - relu(x - m): exact wherever x <= m
                x, m, y = node.input[0], node.input[2], node.output[0]
                d, r = y + "__over", y + "__relu"
                new_nodes += [onnx.helper.make_node("Sub", [x, m], [d]), onnx.helper.make_node("Relu", [d], [r]),
                              onnx.helper.make_node("Sub", [x, r], [y])]
                rewritten += 1
            else:
                new_nodes.append(node)
        del g.node[:]
        g.node.extend(new_nodes)
        if rewritten:
            notes.append(f"{rewritten} Clip(max) rewritten as x - relu(x - max)")

    # dead nodes and unused initialisers (Identity sources, folded inputs)
    while True:
        read = _names_read(g) | outputs
        live = [n for n in g.node if any(o in read for o in n.output)]
        if len(live) == len(g.node):
            break
        del g.node[:]
        g.node.extend(live)
    read = _names_read(g) | outputs
    for t in [t for t in g.initializer if t.name not in read]:
        g.initializer.remove(t)
    return notes


# ---------------------------------------------------------------------------------------------
# Checks


def _opencv_reason(text: str) -> str:
    node = re.search(r"Node \[([\w.]+)@[^\]]*\]:\(([^)]*)\) parse error: (.*)", text)
    detail = ""
    for line in text.splitlines():
        m = re.search(r"error: \(-?\d+:[^)]*\) (.*)", line)
        if m:
            detail = m.group(1).strip()
    if "expected:" in text:
        detail = re.sub(r"\s+", " ", text[text.index("expected:"):]).replace("> ", "").strip(" )")
    if node:
        return f"node {node.group(1)} '{node.group(2)}': {detail or node.group(3).strip()}"
    return re.sub(r"\s+", " ", detail or text).strip()


_OPENCV_CHILD = r"""
import json, sys
import numpy as np
import cv2
cv2.setNumThreads(1)
path, inputs, outputs = sys.argv[1], sys.argv[2], sys.argv[3]
names = json.loads(sys.argv[4])
try:
    net = cv2.dnn.readNetFromONNX(path)
    with np.load(inputs) as z:
        for name in z.files:
            net.setInput(z[name], name)
    outs = net.forward(names)
except cv2.error as e:
    print(json.dumps({"ok": False, "error": str(e)}))
    sys.exit(0)
np.savez(outputs, *[np.asarray(o) for o in outs])
print(json.dumps({"ok": True}))
"""


def _opencv_run(path: str, inputs: Dict[str, np.ndarray], output_names: Sequence[str]) -> Tuple[bool, Any]:
    """Runs the graph in OpenCV DNN in a child process (an unsupported graph can abort OpenCV, and
    its importer logs each failure to stderr); (True, outputs) or (False, reason)."""
    import subprocess
    import tempfile
    with tempfile.TemporaryDirectory(prefix="dfgap-opencv-") as tmp:
        src, dst = os.path.join(tmp, "inputs.npz"), os.path.join(tmp, "outputs.npz")
        np.savez(src, **inputs)
        env = dict(os.environ, OPENCV_LOG_LEVEL="SILENT", OMP_NUM_THREADS="1")
        proc = subprocess.run([sys.executable, "-c", _OPENCV_CHILD, path, src, dst, json.dumps(list(output_names))],
                              capture_output=True, text=True, env=env)
        if proc.returncode != 0:
            tail = (proc.stderr.strip().splitlines() or [""])[-1]
            return False, f"OpenCV exited with status {proc.returncode} ({tail})"
        result = json.loads(proc.stdout.strip().splitlines()[-1])
        if not result["ok"]:
            return False, _opencv_reason(result["error"])
        with np.load(dst) as z:
            return True, [z[f"arr_{i}"] for i in range(len(output_names))]


def compare(ref: Sequence[np.ndarray], got: Sequence[np.ndarray], names: Sequence[str]) -> Dict[str, Any]:
    """Per output and overall: max |ref - got| and that over max |ref| (relative)."""
    per = {}
    worst_abs = worst_rel = 0.0
    for name, a, b in zip(names, ref, got):
        a = np.asarray(a, np.float64)
        b = np.asarray(b, np.float64).reshape(a.shape) if np.asarray(b).size == a.size else None
        if b is None:
            raise ExportError(f"{name}: OpenCV gave {np.asarray(got[list(names).index(name)]).shape}, torch {a.shape}")
        err = float(np.abs(a - b).max()) if a.size else 0.0
        scale = float(np.abs(a).max()) if a.size else 0.0
        rel = err / scale if scale > 0 else err
        per[name] = {"max_abs": err, "max_rel": rel}
        worst_abs, worst_rel = max(worst_abs, err), max(worst_rel, rel)
    return {"max_abs": worst_abs, "max_rel": worst_rel, "outputs": per}


# ---------------------------------------------------------------------------------------------
# Export


def sample_inputs(cfg: Dict, seg_batch: int = 1, pose_batch: int = 1) -> Dict[str, torch.Tensor]:
    """Fixed, seeded inputs of the graphs' shapes: an image in [0, 1], normalised crops, crop
    geometries of parts 0.1-0.5 of the focal length across and classes cycling through 0..8."""
    g = torch.Generator().manual_seed(INPUT_SEED)
    s, c = int(cfg["seg"]["image_size"]), int(cfg["pose"]["crop_size"])
    geometry = torch.stack([torch.rand(pose_batch, generator=g) * 0.6 - 0.3, torch.rand(pose_batch, generator=g) * 0.4 - 0.2,
                            torch.rand(pose_batch, generator=g) * 0.4 + 0.1], dim=1)
    geometry = torch.cat([geometry, geometry[:, 2:3]], dim=1)
    return {"image": torch.rand(seg_batch, 3, s, s, generator=g),
            "crop": torch.randn(pose_batch, 3, c, c, generator=g),
            "geometry": geometry.float(),
            "cls": torch.arange(pose_batch, dtype=torch.long) % 9}


def _shape_of(vi) -> List[Any]:
    return [d.dim_value if d.HasField("dim_value") else (d.dim_param or "?") for d in vi.type.tensor_type.shape.dim]


def _elem_type(vi) -> str:
    onnx = _onnx()
    return onnx.TensorProto.DataType.Name(vi.type.tensor_type.elem_type).lower()


# Why OpenCV 4.6 cannot run a graph, beyond the first error it reports (each op checked on a
# one-node graph: "Can't create layer ... of type <op>").
OPENCV_WHY = {
    "seg_features": "the Rolling-UNet rolls channel c by c pixels with GatherElements, for which OpenCV 4.6 has "
                    "no layer; with the roll rewritten (seg_backbone_opencv) the backbone runs, and the mixture "
                    "model then fails: OpenCV 4.6 cannot broadcast a computed (B, K, 1, 1) tensor against a "
                    "(B, K, H, W) one (mixture.gaussian_log_density)",
    "seg_full": "as seg_features, and the RPN and RoI heads need TopK, NonZero, NonMaxSuppression and RoiAlign, "
                "none of which OpenCV 4.6 has a layer for",
    "pose_full": "the keypoint depth head samples the patch tokens with GridSample, for which OpenCV 4.6 has no "
                 "layer",
}


def _export_one(name: str, module: nn.Module, args: Tuple[torch.Tensor, ...], input_names: List[str],
                output_names: List[str], opset: int, out_dir: str, log) -> Dict[str, Any]:
    onnx = _onnx()
    path = os.path.join(out_dir, name + ".onnx")
    module.eval()
    with torch.no_grad():
        ref = module(*args)
    ref = [r.detach().numpy() for r in (ref if isinstance(ref, (tuple, list)) else (ref,))]
    entry: Dict[str, Any] = {"graph": name, "file": name + ".onnx", "opset": opset, "input_seed": INPUT_SEED,
                             "torch_output_shapes": {n: list(r.shape) for n, r in zip(output_names, ref)}}
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            torch.onnx.export(module, args, path, opset_version=opset, input_names=input_names,
                              output_names=output_names, do_constant_folding=True)
        model = onnx.load(path)
        entry["tidy"] = _tidy(model, for_opencv=name.endswith("_opencv"))
        onnx.checker.check_model(model, full_check=True)
        onnx.save(model, path)
    except Exception as e:  # torch's exporter and onnx's checker raise many types
        if os.path.exists(path):
            os.unlink(path)
        lines = str(e).strip().splitlines()
        entry.update({"exported": False, "reason": f"{type(e).__name__}: {lines[0] if lines else ''}".strip()})
        log(f"{name}: not exported at opset {opset}: {entry['reason']}")
        return entry
    entry.update({
        "exported": True, "bytes": os.path.getsize(path), "onnx_checker": "passed (full_check)",
        "inputs": [{"name": i.name, "shape": _shape_of(i), "dtype": _elem_type(i)} for i in model.graph.input],
        "outputs": [{"name": o.name, "shape": _shape_of(o), "dtype": _elem_type(o)} for o in model.graph.output],
    })
    ok, res = _opencv_run(path, {n: a.numpy() for n, a in zip(input_names, args)}, output_names)
    if ok:
        cmp = compare(ref, res, output_names)
        entry["opencv"] = {"accepted": True, "max_abs": cmp["max_abs"], "max_rel": cmp["max_rel"],
                           "outputs": cmp["outputs"]}
        log(f"{name}: opset {opset}, {entry['bytes']:,} bytes; OpenCV {_cv_version()} runs it: max abs error "
            f"{cmp['max_abs']:.3g}, relative {cmp['max_rel']:.3g}")
    else:
        entry["opencv"] = {"accepted": False, "reason": res}
        if name in OPENCV_WHY:
            entry["opencv"]["why"] = OPENCV_WHY[name]
        log(f"{name}: opset {opset}, {entry['bytes']:,} bytes; OpenCV {_cv_version()} rejects it: {res}")
    return entry


def _cv_version() -> str:
    import cv2
    return cv2.__version__


def export_all(cfg: Dict, seg_net: Optional[nn.Module], pose_net: Optional[nn.Module], out_dir: str,
               opset: int = 13, seg_batch: int = 1, pose_batch: int = 1, graphs: Sequence[str] = GRAPHS,
               log=None, source: Optional[Dict[str, Any]] = None) -> Dict[str, Any]:
    """Exports the graphs of the stages given (None: skipped) to out_dir and writes
    out_dir/manifest.json; returns the manifest."""
    _onnx()
    if log is None:
        def log(msg):
            print(msg, file=sys.stderr, flush=True)
    if opset < 13:
        raise ExportError(f"opset {opset}: the graphs need opset 13 or later (Softmax over an axis, Unsqueeze axes)")
    unknown = [g for g in graphs if g not in GRAPHS]
    if unknown:
        raise ExportError(f"unknown graph '{unknown[0]}' (known: {' '.join(GRAPHS)})")
    os.makedirs(out_dir, exist_ok=True)
    x = sample_inputs(cfg, seg_batch, pose_batch)
    entries = []
    if seg_net is not None:
        seg_net.eval()
        out_names = [k for k in SEG_FEATURE_OUTPUTS if seg_net.use_mpm or not k.startswith("mpm_")]
        if "seg_features" in graphs:
            entries.append(_export_one("seg_features", _SegFeatures(seg_net), (x["image"],), ["image"], out_names,
                                       opset, out_dir, log))
        if "seg_backbone_opencv" in graphs:
            with _opencv_rolls():
                entries.append(_export_one("seg_backbone_opencv", _SegBackbone(seg_net), (x["image"],), ["image"],
                                           list(BACKBONE_OUTPUTS), opset, out_dir, log))
        if "seg_full" in graphs:
            if seg_batch != 1:
                log("seg_full: exported for batch 1 (the detections of one image)")
            entries.append(_export_one("seg_full", _SegFull(seg_net), (x["image"][:1],), ["image"],
                                       ["boxes", "labels", "scores", "masks"], max(opset, 11), out_dir, log))
    if pose_net is not None:
        pose_net.eval()
        if "pose_vit" in graphs:
            entries.append(_export_one("pose_vit", _PoseViT(pose_net), (x["crop"],), ["crop"], ["cls", "patches"],
                                       opset, out_dir, log))
        if "pose_full" in graphs:
            _register_atan2()
            op16 = max(opset, 16)
            entries.append(_export_one("pose_full", _PoseFull(pose_net), (x["crop"], x["geometry"], x["cls"]),
                                       ["crop", "geometry", "cls"], list(POSE_OUTPUTS), op16, out_dir, log))
    import cv2
    import onnx
    manifest = {
        "producer": "dfgap.onnx_export", "torch": torch.__version__, "opencv": cv2.__version__,
        "onnx": onnx.__version__, "source": source or {}, "seg_batch": seg_batch, "pose_batch": pose_batch,
        "preprocessing": {
            "image": "RGB, cv2.resize(INTER_AREA) to seg.image_size, /255 as float32; the graph subtracts the "
                     "ImageNet mean and divides by its std",
            "crop": "crop.crop_part: normalised (ImageNet mean/std) CHW float32, pose.crop_size square"},
        "graphs": entries,
    }
    tmp = os.path.join(out_dir, ".manifest.json.tmp")
    with open(tmp, "w") as f:
        json.dump(manifest, f, indent=1, sort_keys=True)
        f.write("\n")
    os.replace(tmp, os.path.join(out_dir, "manifest.json"))
    return manifest


def load(model_path: str):
    """(config, seg net or None, pose net or None) from a model file; ModelFileError if it is
    missing, damaged or does not fit the graphs its config describes."""
    from .predict import load_models
    if not os.path.isfile(model_path):
        raise ModelFileError(model_path, "no such file" if not os.path.exists(model_path) else "not a file")
    try:
        return load_models(model_path=model_path)
    except ModelFileError:
        raise
    except (KeyError, TypeError, ValueError, RuntimeError) as e:
        text = str(e).strip().splitlines()
        raise ModelFileError(model_path, f"does not build the networks ({text[0] if text else type(e).__name__})") from e


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(prog="dfgap.onnx_export", description=__doc__.split("\n\n")[0])
    ap.add_argument("--model", required=True, help="model file (docs/model-format.md)")
    ap.add_argument("--out", required=True, help="output directory (created)")
    ap.add_argument("--opset", type=int, default=13, help="opset of the opset-13 graphs (pose_full: at least 16)")
    ap.add_argument("--seg-batch", type=int, default=1)
    ap.add_argument("--pose-batch", type=int, default=1)
    ap.add_argument("--graph", action="append", choices=GRAPHS, help="only these graphs (repeatable)")
    ap.add_argument("--threads", type=int, default=1)
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    if args.opset < 13 or args.seg_batch < 1 or args.pose_batch < 1:
        print(f"dfgap.onnx_export: error: --opset must be >= 13 (it is {args.opset}) and the batch sizes >= 1",
              file=sys.stderr)
        return 2
    try:
        cfg, seg, pose = load(args.model)
    except ModelFileError as e:
        print(f"dfgap.onnx_export: error: {e}", file=sys.stderr)
        return 2
    try:
        manifest = export_all(cfg, seg, pose, args.out, args.opset, args.seg_batch, args.pose_batch,
                              args.graph or GRAPHS,
                              source={"model": os.path.abspath(args.model), "model_sha256": file_sha256(args.model)})
    except ExportError as e:
        print(f"dfgap.onnx_export: error: {e}", file=sys.stderr)
        return 1
    failed = [g["graph"] for g in manifest["graphs"] if not g["exported"]]
    print(f"wrote {os.path.join(args.out, 'manifest.json')}: {len(manifest['graphs']) - len(failed)} graphs"
          + (f"; not exported: {' '.join(failed)}" if failed else ""))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
