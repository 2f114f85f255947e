"""Writes the fixtures of the detect/ kernels' tests: inputs and the outputs of the real torch /
torchvision / reference-model functions the kernels reproduce, one .npz per kernel under
tests/fixtures/engine/detect/. Run with Debian's Python: /usr/bin/python3 make_fixtures.py.
Feature maps are stored NCHW as torch has them; the C++ tests convert to NHWC.

--check writes them to a temporary folder instead and fails unless they equal the committed
ones array for array (ctest python_detect_fixtures), so the fixtures cannot drift from the
script or from the installed torch / torchvision."""

import os
import sys
import tempfile
from collections import OrderedDict

import numpy as np
import torch
from torch.nn import functional as F

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "model", "train"))

from torchvision.models.detection import _utils as det_utils  # noqa: E402
from torchvision.models.detection.anchor_utils import AnchorGenerator  # noqa: E402
from torchvision.models.detection.image_list import ImageList  # noqa: E402
from torchvision.models.detection.mask_rcnn import MaskRCNNPredictor  # noqa: E402
from torchvision.models.detection.roi_heads import RoIHeads, maskrcnn_inference, paste_masks_in_image  # noqa: E402
from torchvision.models.detection.rpn import RegionProposalNetwork  # noqa: E402
from torchvision.ops import MultiScaleRoIAlign, boxes as box_ops, roi_align  # noqa: E402

from dfgap import crop, encoding, losses, mixture, rotation  # noqa: E402
from dfgap.config import preset  # noqa: E402

FIXTURES = os.path.join(ROOT, "tests", "fixtures", "engine", "detect")
OUT = FIXTURES
SEG = preset("edge")["seg"]


def f32(t):
    return np.ascontiguousarray(t.detach().numpy() if isinstance(t, torch.Tensor) else t, dtype=np.float32)


def save(name, **arrays):
    np.savez_compressed(os.path.join(OUT, name + ".npz"),
                        **{k: (np.ascontiguousarray(v) if v.dtype == np.uint8 else f32(v)) for k, v in arrays.items()})


def random_boxes(g, n, lo, hi, min_side, max_side):
    xy = torch.rand(n, 2, generator=g) * (hi - lo) + lo
    wh = torch.rand(n, 2, generator=g) * (max_side - min_side) + min_side
    return torch.cat([xy, xy + wh], dim=1)


def anchors():
    # the edge config's anchors on a 64 px image (grids 16, 8, 4, 2: the same cell anchors as at
    # 256 px, a smaller shift grid)
    size = 64
    gen = AnchorGenerator(tuple(tuple(s) for s in SEG["anchor_sizes"]), ((0.5, 1.0, 2.0),) * 4)
    images = ImageList(torch.zeros(1, 3, size, size), [(size, size)])
    feats = [torch.zeros(1, 1, size // s, size // s) for s in (4, 8, 16, 32)]
    a = gen(images, feats)[0]
    save("anchors", anchors=a, sizes=np.array(SEG["anchor_sizes"], np.float32),
         ratios=np.array([0.5, 1.0, 2.0], np.float32), image_size=np.array([size], np.float32))


def box_coding():
    g = torch.Generator().manual_seed(1)
    ref = random_boxes(g, 300, -20.0, 250.0, 0.5, 120.0)
    deltas = torch.randn(300, 4, generator=g) * 2.0
    deltas[:20, 2:] = 6.0 + torch.rand(20, 2, generator=g) * 4  # past log(1000/16): clipped
    out = {"ref": ref, "deltas": deltas}
    for name, w in (("rpn", (1.0, 1.0, 1.0, 1.0)), ("head", (10.0, 10.0, 5.0, 5.0))):
        coder = det_utils.BoxCoder(w)
        dec = coder.decode_single(deltas, ref)
        out["decoded_" + name] = dec
        clipped = box_ops.clip_boxes_to_image(dec, (200, 256))
        out["clipped_" + name] = clipped
        keep = torch.zeros(300)
        keep[box_ops.remove_small_boxes(clipped, 1e-2)] = 1
        out["keep_small_" + name] = keep
    save("box_coding", **out)


def nms_cases():
    g = torch.Generator().manual_seed(2)
    out = {}
    for tag, n, groups in (("trick", 300, 4), ("vanilla", 1500, 4)):  # batched_nms' two paths
        centres = torch.rand(12, 2, generator=g) * 200
        pick = torch.randint(0, 12, (n,), generator=g)
        xy = centres[pick] + torch.randn(n, 2, generator=g) * 6
        wh = 10 + torch.rand(n, 2, generator=g) * 30
        boxes = torch.cat([xy - wh / 2, xy + wh / 2], dim=1)
        scores = torch.randperm(n, generator=g).float() / n + 0.001  # distinct: no ties
        idx = torch.randint(0, groups, (n,), generator=g)
        out[tag + "_boxes"], out[tag + "_scores"], out[tag + "_groups"] = boxes, scores, idx.float()
        out[tag + "_keep"] = box_ops.nms(boxes, scores, 0.5).float()
        out[tag + "_batched_keep"] = box_ops.batched_nms(boxes, scores, idx, 0.7).float()
    # ties: identical scores on overlapping and disjoint boxes; nms sorts stably (lower index
    # first among equal scores)
    boxes = torch.tensor([[0, 0, 10, 10], [1, 1, 11, 11], [50, 50, 60, 60], [0, 0, 10, 10],
                          [51, 50, 61, 60], [100, 100, 110, 110]], dtype=torch.float32)
    scores = torch.tensor([0.5, 0.9, 0.5, 0.9, 0.5, 0.5])
    out["tie_boxes"], out["tie_scores"] = boxes, scores
    out["tie_keep"] = box_ops.nms(boxes, scores, 0.5).float()
    # IoU exactly at the threshold is kept (suppression needs IoU > threshold): 50/100 = 0.5
    boxes = torch.tensor([[0, 0, 10, 10], [0, 0, 10, 5], [0, 0, 10, 4.9]], dtype=torch.float32)
    scores = torch.tensor([0.9, 0.8, 0.7])
    out["edge_boxes"], out["edge_scores"] = boxes, scores
    out["edge_keep"] = box_ops.nms(boxes, scores, 0.5).float()
    save("nms", **out)


def rpn_filter():
    # the RPN's proposal selection of the edge config on a 128 px image, fed decoded proposals
    # from random deltas and logits so the pre-NMS top-n, clipping, NMS per level and post-NMS
    # top-n all act: at 200/60 about 600 candidates reach batched_nms (its coordinate-offset
    # path), at the config's 500/200 about 1400 (its per-level path). The deltas are rounded
    # to 1/64 so that they compress.
    g = torch.Generator().manual_seed(3)
    size = 128
    gen = AnchorGenerator(tuple(tuple(s) for s in SEG["anchor_sizes"]), ((0.5, 1.0, 2.0),) * 4)
    images = ImageList(torch.zeros(1, 3, size, size), [(size, size)])
    feats = [torch.zeros(1, 1, size // s, size // s) for s in (4, 8, 16, 32)]
    anchors = gen(images, feats)[0]
    counts = [f.shape[-1] ** 2 * 6 for f in feats]
    n = anchors.shape[0]
    logits = torch.randn(n, generator=g) * 3  # not rounded: ties would make topk's order matter
    deltas = torch.round(torch.randn(n, 4, generator=g) * 0.5 * 64) / 64
    out = {"logits": logits, "deltas": deltas, "counts": np.array(counts, np.float32),
           "image_size": np.array([size], np.float32)}
    for pre, post in ((200, 60), (SEG["rpn_pre_nms_test"], SEG["rpn_post_nms_test"])):
        rpn = RegionProposalNetwork(gen, None, 0.7, 0.3, 256, 0.5, {"training": pre, "testing": pre},
                                    {"training": post, "testing": post}, 0.7)
        rpn.eval()
        proposals = rpn.box_coder.decode(deltas[None].detach(), [anchors]).view(1, -1, 4)
        boxes, scores = rpn.filter_proposals(proposals, logits[None], [(size, size)], counts)
        out[f"boxes_{pre}_{post}"], out[f"scores_{pre}_{post}"] = boxes[0], scores[0]
    save("rpn_filter", **out)


def detections():
    # RoIHeads.postprocess_detections as the edge config sets it (score > 0.05, NMS 0.5 per
    # class, 48 detections)
    g = torch.Generator().manual_seed(4)
    heads = RoIHeads(None, None, None, 0.5, 0.5, 128, 0.25, None, SEG["score_threshold"], 0.5,
                     SEG["detections_per_image"])
    out = {}
    for tag, n in (("few", 40), ("many", 200)):
        proposals = random_boxes(g, n, 0.0, 220.0, 4.0, 60.0)
        # "many": flat logits, so nearly all 1800 class boxes pass 0.05 and batched_nms takes
        # its per-class path (over 1000 boxes); "few" its coordinate-offset path
        logits = torch.randn(n, 10, generator=g) * (2.0 if tag == "few" else 0.3)
        regression = torch.randn(n, 40, generator=g)
        boxes, scores, labels = heads.postprocess_detections(logits, regression, [proposals], [(256, 256)])
        out.update({tag + "_proposals": proposals, tag + "_logits": logits, tag + "_regression": regression,
                    tag + "_boxes": boxes[0], tag + "_scores": scores[0], tag + "_labels": labels[0].float()})
    # every score under the threshold: 10 classes of equal logits give 0.1 > 0.05, so make the
    # background dominate
    proposals = random_boxes(g, 5, 0.0, 200.0, 4.0, 40.0)
    logits = torch.zeros(5, 10)
    logits[:, 0] = 10.0
    boxes, _, _ = heads.postprocess_detections(logits, torch.zeros(5, 40), [proposals], [(256, 256)])
    out.update({"none_proposals": proposals, "none_logits": logits, "none_count": np.array([boxes[0].shape[0]])})
    save("detections", **out)


def roi_align_cases():
    g = torch.Generator().manual_seed(5)
    feat = torch.randn(1, 5, 12, 16, generator=g)
    boxes = random_boxes(g, 24, -10.0, 60.0, 0.0, 40.0)
    boxes[0] = torch.tensor([-30.0, -30.0, -20.0, -22.0])  # outside the image
    boxes[1] = torch.tensor([10.0, 8.0, 10.0, 30.0])  # zero width
    boxes[2] = torch.tensor([70.0, 40.0, 90.0, 60.0])  # past the far edge
    boxes[3] = torch.tensor([0.0, 0.0, 64.0, 48.0])  # the whole map
    rois = torch.cat([torch.zeros(24, 1), boxes], dim=1)
    out = {"feature": feat, "boxes": boxes}
    for sr in (2, -1):
        out[f"out_sr{sr}"] = roi_align(feat, rois, output_size=7, spatial_scale=0.25, sampling_ratio=sr,
                                       aligned=False)
    # MultiScaleRoIAlign over p2, p3, p4 of a 64 px image, as seg_net composes it
    pyramid = OrderedDict((k, torch.randn(1, 3, 64 // s, 64 // s, generator=g))
                          for k, s in (("p2", 4), ("p3", 8), ("p4", 16), ("p5", 32)))
    mboxes = random_boxes(g, 40, 0.0, 40.0, 1.0, 250.0)
    mboxes[0] = torch.tensor([5.0, 5.0, 5.0, 9.0])  # zero area: level 0
    pool = MultiScaleRoIAlign(["p2", "p3", "p4"], output_size=7, sampling_ratio=2)
    out["multi_out"] = pool(pyramid, [mboxes], [(64, 64)])
    out["multi_boxes"] = mboxes
    for k in ("p2", "p3", "p4"):
        out["multi_" + k] = pyramid[k]
    out["multi_levels"] = pool.map_levels([mboxes]).float()
    # level mapping over box sizes straddling the canonical scale's powers of two
    sides = torch.tensor([1.0, 55.9, 56.0, 56.1, 111.9, 112.0, 112.1, 223.9, 224.0, 224.1, 447.0, 448.0, 1000.0])
    lboxes = torch.stack([torch.zeros_like(sides), torch.zeros_like(sides), sides, sides], dim=1)
    pool2 = MultiScaleRoIAlign(["p2", "p3", "p4"], output_size=7, sampling_ratio=2)
    pool2(pyramid, [lboxes], [(64, 64)])
    out["level_boxes"], out["level_levels"] = lboxes, pool2.map_levels([lboxes]).float()
    save("roi_align", **out)


def paste():
    g = torch.Generator().manual_seed(6)
    n = 12
    logits = F.interpolate(torch.randn(n, 1, 7, 7, generator=g) * 4, size=(28, 28), mode="bilinear",
                           align_corners=False)
    masks = torch.sigmoid(logits)
    h, w = 48, 64
    boxes = box_ops.clip_boxes_to_image(random_boxes(g, n, -10.0, 50.0, 2.0, 50.0), (h, w))
    boxes[0] = torch.tensor([-15.0, -12.0, 10.0, 8.0])  # over the top-left corner
    # (a box wholly outside raises in torchvision: detections are clipped to the image first)
    boxes[1] = torch.tensor([20.0, 10.0, 20.0, 30.0])  # zero width
    boxes[2] = torch.tensor([-10.0, -5.0, 90.0, 70.0])  # larger than the image
    boxes[3] = torch.tensor([30.5, 20.25, 31.0, 20.75])  # sub-pixel
    probs = paste_masks_in_image(masks, boxes, (h, w))[:, 0]
    save("paste", masks=masks[:, 0], boxes=boxes, image=np.array([h, w], np.float32),
         binary=(probs > 0.5).float())


def mask_head():
    g = torch.Generator().manual_seed(11)
    torch.manual_seed(11)
    pred = MaskRCNNPredictor(8, 6, 10)
    x = torch.randn(2, 8, 7, 7, generator=g)  # smaller than the 14 x 14 RoIs: any size works
    with torch.no_grad():
        pred.conv5_mask.bias.normal_(generator=g)
        y = pred.relu(pred.conv5_mask(x))
    logits = torch.randn(2, 10, 14, 14, generator=g) * 3
    labels = torch.tensor([1, 9])
    probs = maskrcnn_inference(logits, [labels])[0][:, 0]
    save("mask_head", x=x, weight=pred.conv5_mask.weight, bias=pred.conv5_mask.bias, y=y, logits=logits,
         labels=labels.float(), probs=probs)


def mixture_map():
    g = torch.Generator().manual_seed(7)
    k, h, w = SEG["components"], 16, 12
    raw_mu = torch.randn(1, 2 * k, generator=g) * 1.5
    raw_mu[0, :4] = 3.0  # past the clamp at 1
    raw_sigma2 = torch.randn(1, 2 * k, generator=g) * 3
    raw_rho = torch.randn(1, k, generator=g) * 2
    pi_logits = torch.randn(1, k, h, w, generator=g) * 2
    bg_logit = torch.randn(1, 1, h, w, generator=g) * 2
    grid = mixture.coordinate_grid(h, w)
    # the same expressions as MixtureProbabilityModel.forward after its linear / conv branches
    mu = torch.exp(torch.clamp(raw_mu, max=1.0)).view(1, k, 2)
    sigma = torch.sqrt(torch.sigmoid(raw_sigma2).view(1, k, 2) + 1e-6)
    rho = 0.95 * torch.tanh(raw_rho)
    pi = torch.softmax(pi_logits, dim=1)
    p_bg = torch.sigmoid(bg_logit)
    density = torch.exp(mixture.gaussian_log_density(grid, mu, sigma, rho))
    prob_map = torch.cat([pi * density, p_bg], dim=1)
    save("mixture", raw_mu=raw_mu[0], raw_sigma2=raw_sigma2[0], raw_rho=raw_rho[0], pi_logits=pi_logits[0],
         bg_logit=bg_logit[0], grid=grid, mu=mu[0], sigma=sigma[0], rho=rho[0], prob_map=prob_map[0])


def part_crop():
    rng = np.random.default_rng(8)
    h, w, size = 40, 56, 24
    rgb = rng.integers(0, 256, (h, w, 3), dtype=np.uint8)
    yy, xx = np.mgrid[0:h, 0:w]
    masks = np.stack([((xx - 20) ** 2 / 64 + (yy - 15) ** 2 / 25 <= 1),  # an ellipse
                      (xx >= 50) & (yy >= 30),  # at the far corner: the crop leaves the image
                      (xx == 3) & (yy == 4)])  # one pixel: the minimum side
    K = np.array([[60.0, 0, 27.5], [0, 62.0, 19.5], [0, 0, 1]])
    out = {"rgb": rgb, "masks": masks.astype(np.uint8), "K": np.array([60.0, 62.0, 27.5, 19.5], np.float32)}
    for i, m in enumerate(masks):
        box = crop.mask_box(m, preset("edge")["pose"]["crop_context"])
        net, _ = crop.crop_part(rgb, m, box, size, preset("edge")["pose"]["outside_mask_gain"])
        out[f"box{i}"] = np.array([box.u, box.v, box.side], np.float32)
        out[f"geometry{i}"] = box.geometry(K)
        out[f"crop{i}"] = net
    save("crop", **out)
    g = torch.Generator().manual_seed(12)
    geometry = torch.from_numpy(out["geometry0"])[None]
    kp = torch.rand(1, 16, 2, generator=g)
    trans = torch.randn(8, 3, generator=g) * 0.5
    save("crop_geometry", geometry=geometry[0], keypoints=kp[0], plane=crop.crop_to_plane(kp, geometry)[0],
         trans=trans, t=crop.lift_translation(trans, geometry.expand(8, 4), 4.0))


def sampling():
    g = torch.Generator().manual_seed(9)
    patches = torch.randn(1, 6, 8, 8, generator=g)
    pts = torch.rand(1, 40, 2, generator=g) * 1.2 - 0.1  # some past the border: zero padding
    pts[0, 0] = torch.tensor([0.0, 0.0])
    pts[0, 1] = torch.tensor([1.0, 1.0])
    pts[0, 2] = torch.tensor([0.5, 0.5])
    save("sample", patches=patches[0], points=pts[0], samples=losses.sample_map(patches, pts)[0])


def encodings():
    g = torch.Generator().manual_seed(10)
    pose = preset("edge")["pose"]
    p = torch.randn(60, 3, generator=g) * 2
    p[:, 2] = p[:, 2].abs() + 0.5
    p[0] = torch.tensor([0.0, 0.0, 3.0])  # on the optical axis: the pole guard
    p[1] = torch.tensor([0.0, 0.0, -2.0])
    p[2] = torch.tensor([1e-5, -1e-5, 4.0])
    p[3] = torch.tensor([0.0, 0.0, 0.0])
    p[4] = torch.tensor([-1.0, 0.0, 0.0])  # phi = pi
    rho, theta, phi = encoding.spherical_coordinates(p)
    centers = torch.linspace(pose["rbf_range"][0], pose["rbf_range"][1], pose["n_rbf"])
    save("encoding", points=p, rbf=encoding.rbf(rho, centers, pose["rbf_sigma"]),
         sh=encoding.real_spherical_harmonics(theta, phi), rho=rho, theta=theta, phi=phi,
         rbf_range=np.array(pose["rbf_range"], np.float32), rbf_sigma=np.array([pose["rbf_sigma"]], np.float32))
    a1 = torch.randn(40, 3, generator=g)
    a2 = torch.randn(40, 3, generator=g)
    a2[0] = 0.0  # zero y axis: y stays 0 through the eps clamp (parallel axes are
    # ill-conditioned: y is rounding noise, amplified, in both implementations)
    a1[1] = 0.0  # zero x axis
    save("gram_schmidt", a1=a1, a2=a2, R=rotation.gram_schmidt(a1, a2))


def check(fresh_dir):
    problems = []
    names = sorted(n for n in os.listdir(fresh_dir) if n.endswith(".npz"))
    committed = sorted(n for n in os.listdir(FIXTURES) if n.endswith(".npz"))
    if names != committed:
        problems.append(f"files differ: written {names}, committed {committed}")
    for name in set(names) & set(committed):
        a, b = np.load(os.path.join(fresh_dir, name)), np.load(os.path.join(FIXTURES, name))
        if sorted(a.files) != sorted(b.files):
            problems.append(f"{name}: arrays {sorted(a.files)} vs {sorted(b.files)}")
            continue
        for key in a.files:
            if a[key].dtype != b[key].dtype or not np.array_equal(a[key], b[key]):
                problems.append(f"{name}: {key} differs")
    for p in problems:
        print("stale fixture:", p)
    return 1 if problems else 0


def main():
    global OUT
    torch.set_num_threads(1)
    tmp = None
    if "--check" in sys.argv[1:]:
        tmp = tempfile.TemporaryDirectory()
        OUT = tmp.name
    os.makedirs(OUT, exist_ok=True)
    for f in (anchors, box_coding, nms_cases, rpn_filter, detections, roi_align_cases, paste, mask_head, mixture_map,
              part_crop, sampling, encodings):
        f()
    if tmp is not None:
        rc = check(tmp.name)
        tmp.cleanup()
        return rc
    return 0


if __name__ == "__main__":
    sys.exit(main())
