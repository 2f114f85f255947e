"""Reliability and calibration of the per-part uncertainties that dfgap.predict writes:

    /usr/bin/python3 -m dfgap.calibration --gt SPLIT_DIR [--gt SPLIT_DIR ...] --predictions preds.jsonl
        --out DIR [--fit | --apply calibration.json] [--bins 10] [--conf-bins 10]

Fit on val (--fit writes DIR/calibration.json), then --apply that file to test-seen / test-unseen.
Writes DIR/reliability_rotation.png, reliability_translation.png, reliability_confidence.png,
rejection.png, calibration_report.json and calibration.md. Exit status 0; 2 for a bad input (one
line naming the file, the line and the field); 1 when an output cannot be written.

Matching (the evaluator's rule, docs/evaluation.md): per view and class, predictions in
descending score order (stable: equal scores keep the file's part order) each take the unmatched
ground-truth part of their class with the highest mask IoU (ties: the first in instance-id order);
IoU >= 0.5 makes a true positive and uses up that part. Ground-truth parts without a visible pixel
are not ground truth. Every prediction is a detection for the confidence reliability (label: TP or
not); the true positives that carry R and t are the pose pairs, with the evaluator's errors: the
symmetric rotation error (the minimum over the class's symmetry set of the geodesic angle, in the
atan2 form) in degrees and the 3D translation error |t_pred - t_gt| in metres.

Pose uncertainty. The pose head is trained with the Gaussian NLL 1/2 (e^2 / sigma^2 + log sigma^2)
(pose_losses.uncertainty_nll), whose minimiser is sigma^2 = E[e^2]: `rotation_deg` and
`translation_m` are predicted RMS errors. Hence:

* reliability: parts sorted by predicted sigma into equal-count bins; per bin the predicted RMS
  sqrt(mean sigma^2) against the observed RMS sqrt(mean e^2). Calibrated = on the diagonal.
  ENCE (expected normalised calibration error) = mean over bins of |observed - predicted| / predicted.
* scale fit: sigma_cal = a * sigma. Minimising that same NLL over a on the split has the closed
  form a^2 = mean((e / sigma)^2), i.e. exactly the a that makes the RMS of e / sigma_cal equal 1
  (both criteria agree; any error distribution whose RMS is sigma gives the same a).
* coverage: the fraction of parts with e <= k sigma, k = 1, 2. The expected value depends on the
  error's shape, not only on its RMS. Both errors are norms of 3-vectors (the translation offset;
  the rotation vector of R_pred^T R_gt S for small angles): for an isotropic 3-D Gaussian with
  E[e^2] = sigma^2, e = sigma chi_3 / sqrt(3) and P(e <= k sigma) = P(chi2_3 <= 3 k^2) = 60.8% (k=1)
  and 99.3% (k=2) -- the reference used here. If one axis dominates (e.g. depth along the viewing
  ray for an RGB-only method) the error tends to the 1-D half-normal: 68.3% / 95.4%. A calibrated
  predictor lies between the two; the RMS-based scale and reliability plot do not depend on the shape.
* rejection: refusing the x% of parts with the largest predicted sigma, the mean error of the parts
  kept, against refusing by the true error (oracle) and at random (flat). The sigma at the cut is
  the threshold a PLC would use ("refuse if sigma > threshold").

Segmentation confidence. Three confidences per detection: `mixture_confidence` (the mean part
probability 1 - P_bg of the mixture model over the mask), the detector `score`, and their product.
Reliability: 10 equal-width bins on [0, 1]; per bin the mean confidence and the fraction of true
positives; ECE = sum over bins of n_b / N |TP fraction - mean confidence|. Calibration: Platt
scaling on the logit, p = sigmoid(a logit(c) + b) (temperature scaling is b = 0, a = 1/T; the
offset b also corrects a confidence that is uniformly too high), fitted by maximum likelihood
(Bernoulli NLL of the TP labels) with damped Newton steps and a weak prior 0.005 ((a - 1)^2 + b^2)
that keeps the fit finite when the labels are separable.
"""

import argparse
import json
import math
import os
import sys
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Sequence, Tuple

import cv2
import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "..", "dataset", "python"))
import dfgap_dataset as dd  # noqa: E402

from .symmetry import symmetry_set  # noqa: E402

IOU_THRESHOLD = 0.5
CONF_KINDS = ("mixture_confidence", "score", "product")
CONF_LABELS = {"mixture_confidence": "mixture", "score": "detector score", "product": "mixture x score"}
ROTATION_TOL = 1e-3
CONF_EPS = 1e-6
PLATT_PRIOR = 0.01
REJECTION_PERCENTS = (0, 5, 10, 20, 30, 50, 70, 90)


class InputError(ValueError):
    """A malformed or missing input; the message names the file (and line and field)."""


# ----------------------------------------------------------------------------------------------
# Reference coverage of the error models (see the module docstring)


def chi3_cdf(x: float) -> float:
    """P(chi2 with 3 degrees of freedom <= x)."""
    if x <= 0:
        return 0.0
    return math.erf(math.sqrt(x / 2.0)) - math.sqrt(2.0 * x / math.pi) * math.exp(-x / 2.0)


def expected_within(k: float) -> Dict[str, float]:
    """P(e <= k sigma) when sigma is the RMS of e: isotropic 3-D Gaussian and 1-D half-normal."""
    return {"isotropic_3d": chi3_cdf(3.0 * k * k), "one_d": math.erf(k / math.sqrt(2.0))}


# ----------------------------------------------------------------------------------------------
# Reading the predictions


@dataclass
class PredPart:
    where: str  # "preds.jsonl:3: parts[1]"
    cls: int
    score: float
    size: Tuple[int, int]
    counts: np.ndarray
    R: Optional[np.ndarray]
    t: Optional[np.ndarray]
    uncertainty: Dict[str, Any]

    def mask(self) -> np.ndarray:
        values = (np.arange(len(self.counts)) % 2).astype(bool)
        return np.repeat(values, self.counts).reshape(self.size)


@dataclass
class PredView:
    name: str
    where: str
    parts: List[PredPart]


def _reject_constant(name: str):
    raise ValueError(f"non-finite number {name}")


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(float(v))


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _matrix(v: Any, shape: Tuple[int, ...]) -> Optional[np.ndarray]:
    try:
        a = np.asarray(v, dtype=np.float64)
    except (ValueError, TypeError):
        return None
    n = int(np.prod(shape))
    if a.shape not in (shape, (n,)) or not np.all(np.isfinite(a)):
        return None
    return a.reshape(shape)


def _parse_part(p: Any, where: str) -> PredPart:
    if not isinstance(p, dict):
        raise InputError(f"{where}: must be an object")
    if "class" not in p:
        raise InputError(f"{where}: missing field 'class'")
    c = p["class"]
    if isinstance(c, str):
        cls = dd.class_from_name(c)
        if cls is None:
            raise InputError(f"{where}.class: unknown class '{c}'")
    elif _is_int(c) and 0 <= c < dd.NUM_PART_CLASSES:
        cls = int(c)
    else:
        raise InputError(f"{where}.class: must be a class name or an index 0-8")
    if "score" not in p or not _is_number(p["score"]):
        raise InputError(f"{where}: field 'score' must be a number")
    m = p.get("mask")
    if not isinstance(m, dict):
        raise InputError(f"{where}: field 'mask' must be an object")
    size = m.get("size")
    if not (isinstance(size, list) and len(size) == 2 and all(_is_int(s) and s > 0 for s in size)):
        raise InputError(f"{where}.mask.size: must be [H, W], positive integers")
    counts = m.get("counts")
    if not (isinstance(counts, list) and all(_is_int(n) and n >= 0 for n in counts)):
        raise InputError(f"{where}.mask.counts: must be a list of non-negative integers")
    total = sum(counts)
    if total != size[0] * size[1]:
        raise InputError(f"{where}.mask.counts: sum to {total}, expected H*W = "
                         f"{size[0]}*{size[1]} = {size[0] * size[1]}")
    if ("R" in p) != ("t" in p):
        raise InputError(f"{where}: give both 'R' and 't', or neither")
    R = t = None
    if "R" in p:
        R = _matrix(p["R"], (3, 3))
        if R is None:
            raise InputError(f"{where}.R: must be 3x3 finite numbers")
        if np.linalg.norm(R.T @ R - np.eye(3)) > ROTATION_TOL or np.linalg.det(R) <= 0:
            raise InputError(f"{where}.R: not a rotation matrix (|R^T R - I| must be <= 1e-3 and det(R) > 0)")
        t = _matrix(p["t"], (3,))
        if t is None:
            raise InputError(f"{where}.t: must be 3 finite numbers")
    unc = p.get("uncertainty", {})
    if not isinstance(unc, dict):
        raise InputError(f"{where}.uncertainty: must be an object")
    for key in ("rotation_deg", "translation_m", "mixture_confidence"):
        if key in unc:
            v = unc[key]
            if not _is_number(v):
                raise InputError(f"{where}.uncertainty.{key}: must be a finite number")
            if key == "mixture_confidence" and not 0.0 <= v <= 1.0:
                raise InputError(f"{where}.uncertainty.{key}: {v} is not a probability in [0, 1]")
            if key != "mixture_confidence" and not v > 0:
                raise InputError(f"{where}.uncertainty.{key}: {v} must be > 0 (a predicted RMS error)")
    return PredPart(where=where, cls=cls, score=float(p["score"]), size=(size[0], size[1]),
                    counts=np.asarray(counts, dtype=np.int64), R=R, t=t, uncertainty=dict(unc))


def _parse_view(v: Any, where: str) -> PredView:
    if not isinstance(v, dict):
        raise InputError(f"{where}: a view must be an object")
    if not isinstance(v.get("name"), str):
        raise InputError(f"{where}: field 'name' must be a string")
    parts = v.get("parts")
    if not isinstance(parts, list):
        raise InputError(f"{where}: field 'parts' must be a list")
    return PredView(name=v["name"], where=where,
                    parts=[_parse_part(p, f"{where}: parts[{j}]") for j, p in enumerate(parts)])


def read_predictions(path: str) -> List[PredView]:
    """JSON Lines (one view a line, blank lines skipped) or one {"views": [...]} document."""
    if not os.path.isfile(path):
        raise InputError(f"{path}: missing file")
    try:
        with open(path, "rb") as f:
            text = f.read().decode("utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise InputError(f"{path}: cannot read ({e})") from None
    doc = None
    if text.lstrip().startswith("{"):
        try:
            doc = json.loads(text, parse_constant=_reject_constant)
        except ValueError:
            doc = None
    if isinstance(doc, dict) and "views" in doc:
        if not isinstance(doc["views"], list):
            raise InputError(f"{path}: field 'views' must be a list")
        return [_parse_view(v, f"{path}:views[{i}]") for i, v in enumerate(doc["views"])]
    views = []
    for lineno, line in enumerate(text.splitlines(), 1):
        if not line.strip():
            continue
        try:
            obj = json.loads(line, parse_constant=_reject_constant)
        except ValueError as e:
            raise InputError(f"{path}:{lineno}: not valid JSON: {e}") from None
        views.append(_parse_view(obj, f"{path}:{lineno}"))
    return views


# ----------------------------------------------------------------------------------------------
# Matching and pose errors (docs/evaluation.md)


def mask_ious(pred: np.ndarray, gt: np.ndarray) -> np.ndarray:
    """(P, H, W), (G, H, W) bool -> (P, G) IoU; 0 where both masks are empty."""
    if len(pred) == 0 or len(gt) == 0:
        return np.zeros((len(pred), len(gt)))
    a = pred.reshape(len(pred), -1).astype(np.float64)
    b = gt.reshape(len(gt), -1).astype(np.float64)
    inter = a @ b.T  # exact: integer counts far below 2^53
    union = a.sum(1)[:, None] + b.sum(1)[None, :] - inter
    return np.where(union > 0, inter / np.maximum(union, 1.0), 0.0)


def greedy_match(pred_cls: Sequence[int], pred_score: Sequence[float], gt_cls: Sequence[int],
                 iou: np.ndarray, threshold: float = IOU_THRESHOLD) -> List[int]:
    """One view: the ground-truth index each prediction is matched to, or -1 (false positive)."""
    order = sorted(range(len(pred_cls)), key=lambda j: -pred_score[j])  # stable
    taken = [False] * len(gt_cls)
    match = [-1] * len(pred_cls)
    for j in order:
        best, best_iou = -1, -1.0
        for g in range(len(gt_cls)):
            if gt_cls[g] == pred_cls[j] and not taken[g] and iou[j, g] > best_iou:
                best, best_iou = g, float(iou[j, g])
        if best >= 0 and best_iou >= threshold:
            taken[best] = True
            match[j] = best
    return match


_SETS: Dict[int, np.ndarray] = {}


def rotation_error_deg(R_pred: np.ndarray, R_gt: np.ndarray, cls: int) -> float:
    """The evaluator's symmetric rotation error (degrees)."""
    if cls not in _SETS:
        _SETS[cls] = symmetry_set(cls).numpy()
    M = (R_pred.T @ R_gt)[None] @ _SETS[cls]
    c = np.clip((np.trace(M, axis1=1, axis2=2) - 1.0) / 2.0, -1.0, 1.0)
    vee = np.stack([M[:, 2, 1] - M[:, 1, 2], M[:, 0, 2] - M[:, 2, 0], M[:, 1, 0] - M[:, 0, 1]], axis=1)
    ang = np.arctan2(0.5 * np.linalg.norm(vee, axis=1), c)
    return math.degrees(min(math.pi, float(ang.min())))


@dataclass
class Collected:
    views: int = 0
    gt_parts: int = 0
    # detections (every predicted part)
    det_cls: List[int] = field(default_factory=list)
    det_score: List[float] = field(default_factory=list)
    det_mixture: List[float] = field(default_factory=list)  # nan when absent
    det_tp: List[bool] = field(default_factory=list)
    det_iou: List[float] = field(default_factory=list)  # IoU with the matched part, else the best
    # pose pairs (true positives with R, t)
    cls: List[int] = field(default_factory=list)
    err_rot_deg: List[float] = field(default_factory=list)
    err_t_m: List[float] = field(default_factory=list)
    sig_rot_deg: List[float] = field(default_factory=list)
    sig_t_m: List[float] = field(default_factory=list)
    z_pred_m: List[float] = field(default_factory=list)  # the part centre's depth, predicted
    z_gt_m: List[float] = field(default_factory=list)  # and true
    lateral_m: List[float] = field(default_factory=list)  # the translation error with the true depth
    tp_without_pose: int = 0


def _gt_views(split_dirs: Sequence[str]) -> List[Tuple[str, str]]:
    seen: Dict[str, str] = {}
    out = []
    for d in split_dirs:
        if not os.path.isdir(d):
            raise InputError(f"{d}: not a split directory (missing)")
        for name in dd.list_views(d):
            if name in seen:
                raise InputError(f"{os.path.join(d, 'index.txt')}: view '{name}' is also in {seen[name]}")
            seen[name] = d
            out.append((d, name))
    return out


def collect(split_dirs: Sequence[str], predictions: str) -> Collected:
    """Reads the ground truth view by view and the predictions, matches, computes the errors."""
    gt = _gt_views(split_dirs)
    gt_names = {n for _, n in gt}
    by_name: Dict[str, PredView] = {}
    for pv in read_predictions(predictions):
        if pv.name in by_name:
            raise InputError(f"{pv.where}.name: view '{pv.name}' repeats (first at {by_name[pv.name].where})")
        if pv.name not in gt_names:
            raise InputError(f"{pv.where}.name: view '{pv.name}' is not in the ground truth")
        by_name[pv.name] = pv
    mixture_seen: Optional[PredPart] = None
    mixture_missing: Optional[PredPart] = None
    out = Collected()
    for split, name in gt:
        view = dd.read_view(split, name, rgb=False, depth=False, segmentation=True)
        shape = (view.meta.height, view.meta.width)
        gparts = []
        for p in view.parts:
            m = dd.part_mask(view, p)
            if m.any():
                gparts.append((p, m))
        out.views += 1
        out.gt_parts += len(gparts)
        preds = by_name[name].parts if name in by_name else []
        for q in preds:
            if q.size != shape:
                raise InputError(f"{q.where}.mask.size: [{q.size[0]}, {q.size[1]}] but view '{name}' is "
                                 f"[{shape[0]}, {shape[1]}]")
        if not preds:
            continue
        pm = np.stack([q.mask() for q in preds])
        gm = np.stack([m for _, m in gparts]) if gparts else np.zeros((0,) + shape, bool)
        iou = mask_ious(pm, gm)
        gcls = [p.cls for p, _ in gparts]
        match = greedy_match([q.cls for q in preds], [q.score for q in preds], gcls, iou)
        for j, (q, g) in enumerate(zip(preds, match)):
            has_mix = "mixture_confidence" in q.uncertainty
            if has_mix and mixture_seen is None:
                mixture_seen = q
            if not has_mix and mixture_missing is None:
                mixture_missing = q
            if mixture_seen is not None and mixture_missing is not None:
                raise InputError(f"{mixture_missing.where}.uncertainty.mixture_confidence: missing, but "
                                 f"{mixture_seen.where} has one (give it for every part or for none)")
            same = [k for k in range(len(gcls)) if gcls[k] == q.cls]
            out.det_cls.append(q.cls)
            out.det_score.append(q.score)
            out.det_mixture.append(float(q.uncertainty["mixture_confidence"]) if has_mix else math.nan)
            out.det_tp.append(g >= 0)
            out.det_iou.append(float(iou[j, g]) if g >= 0 else max([float(iou[j, k]) for k in same], default=0.0))
            if g < 0:
                continue
            if q.R is None:
                out.tp_without_pose += 1
                continue
            for key in ("rotation_deg", "translation_m"):
                if key not in q.uncertainty:
                    raise InputError(f"{q.where}.uncertainty.{key}: missing (a matched part with R, t "
                                     f"needs it for the pose reliability)")
            gp = gparts[g][0]
            out.cls.append(q.cls)
            out.err_rot_deg.append(rotation_error_deg(q.R, gp.pose_camera.R, q.cls))
            out.err_t_m.append(float(np.linalg.norm(q.t - gp.pose_camera.t)))
            z_gt = float(gp.pose_camera.t[2])
            out.z_pred_m.append(float(q.t[2]))
            out.z_gt_m.append(z_gt)
            # the predicted centre moved along its ray to the true depth: what is left is not scale
            scaled = q.t * (z_gt / float(q.t[2])) if q.t[2] > 0 else q.t
            out.lateral_m.append(float(np.linalg.norm(scaled - gp.pose_camera.t)))
            out.sig_rot_deg.append(float(q.uncertainty["rotation_deg"]))
            out.sig_t_m.append(float(q.uncertainty["translation_m"]))
    return out


# ----------------------------------------------------------------------------------------------
# Pose statistics


def fit_scale(err: np.ndarray, sigma: np.ndarray) -> float:
    """a minimising the Gaussian NLL of err under a * sigma: a = RMS(err / sigma)."""
    z = np.asarray(err, float) / np.asarray(sigma, float)
    return float(np.sqrt(np.mean(z * z)))


def pose_reliability(err: np.ndarray, sigma: np.ndarray, n_bins: int, scale: float = 1.0) -> Dict[str, Any]:
    """Equal-count bins by predicted sigma (times scale), and the summary statistics."""
    err = np.asarray(err, float)
    sig = np.asarray(sigma, float) * scale
    n = len(err)
    z = err / sig
    order = np.argsort(sig, kind="stable")
    bins = []
    for idx in np.array_split(order, min(n_bins, n)):
        e, s = err[idx], sig[idx]
        pred = float(np.sqrt(np.mean(s * s)))
        bins.append({"n": int(len(idx)), "sigma_min": float(s.min()), "sigma_max": float(s.max()),
                     "predicted_rms": pred, "observed_rms": float(np.sqrt(np.mean(e * e))),
                     "mean_error": float(e.mean()),
                     "within_1sigma": float(np.mean(e <= s)), "within_2sigma": float(np.mean(e <= 2 * s))})
    return {
        "scale": float(scale), "n": n,
        "rms_z": float(np.sqrt(np.mean(z * z))), "median_z": float(np.median(z)),
        "within_1sigma": float(np.mean(z <= 1.0)), "within_2sigma": float(np.mean(z <= 2.0)),
        "ence": float(np.mean([abs(b["observed_rms"] - b["predicted_rms"]) / b["predicted_rms"] for b in bins])),
        # full 1-D Gaussian NLL per part in the file's units (deg or m); compare raw vs calibrated
        "nll": float(np.mean(0.5 * (z * z + np.log(2 * math.pi * sig * sig)))),
        "mean_error": float(err.mean()), "rms_error": float(np.sqrt(np.mean(err * err))),
        "bins": bins,
    }


def rejection_curve(err: np.ndarray, sigma: np.ndarray, fractions: Sequence[float]) -> Dict[str, List]:
    """Refuse the fraction x with the largest predicted sigma; the kept parts' mean error, the
    same when refusing by the true error (oracle), and the sigma threshold (largest kept)."""
    err = np.asarray(err, float)
    sig = np.asarray(sigma, float)
    n = len(err)
    by_sigma = np.argsort(sig, kind="stable")
    e_sig = err[by_sigma]
    e_orc = np.sort(err)
    cum_sig, cum_orc = np.cumsum(e_sig), np.cumsum(e_orc)
    out = {"fraction": [], "kept": [], "mean_error": [], "oracle_mean_error": [], "threshold": []}
    for x in fractions:
        k = max(1, n - int(math.floor(x * n + 1e-9)))
        out["fraction"].append(float(x))
        out["kept"].append(int(k))
        out["mean_error"].append(float(cum_sig[k - 1] / k))
        out["oracle_mean_error"].append(float(cum_orc[k - 1] / k))
        out["threshold"].append(float(sig[by_sigma[k - 1]]))
    out["random_mean_error"] = float(err.mean())
    return out


# ----------------------------------------------------------------------------------------------
# Confidence statistics


def _logit(c: np.ndarray) -> np.ndarray:
    c = np.clip(np.asarray(c, float), CONF_EPS, 1.0 - CONF_EPS)
    return np.log(c) - np.log1p(-c)


def _softplus(u: np.ndarray) -> np.ndarray:
    return np.logaddexp(0.0, u)


def platt_apply(conf: np.ndarray, a: float, b: float) -> np.ndarray:
    u = a * _logit(conf) + b
    return 0.5 * (1.0 + np.tanh(0.5 * u))  # sigmoid without overflow


def platt_fit(conf: np.ndarray, tp: np.ndarray, iters: int = 100) -> Tuple[float, float]:
    """Maximum-likelihood (a, b) of p = sigmoid(a logit(c) + b) by damped Newton steps, with the
    weak prior PLATT_PRIOR / 2 ((a - 1)^2 + b^2)."""
    x = _logit(conf)
    y = np.asarray(tp, float)
    X = np.stack([x, np.ones_like(x)], axis=1)
    theta0 = np.array([1.0, 0.0])

    def objective(th):
        u = X @ th
        return float(np.sum(y * _softplus(-u) + (1 - y) * _softplus(u))
                     + 0.5 * PLATT_PRIOR * np.sum((th - theta0) ** 2))

    th = theta0.copy()
    f = objective(th)
    for _ in range(iters):
        p = 0.5 * (1.0 + np.tanh(0.5 * (X @ th)))
        g = X.T @ (p - y) + PLATT_PRIOR * (th - theta0)
        H = (X * (p * (1 - p))[:, None]).T @ X + PLATT_PRIOR * np.eye(2)
        step = np.linalg.solve(H, g)
        lr, accepted = 1.0, False
        while lr > 1e-8:  # halve the Newton step until the objective does not increase
            cand = th - lr * step
            fc = objective(cand)
            if fc <= f:
                accepted = True
                break
            lr *= 0.5
        if not accepted:
            break
        th, f_old, f = cand, f, fc
        if np.max(np.abs(lr * step)) < 1e-10 or f_old - f < 1e-12:
            break
    return float(th[0]), float(th[1])


def confidence_reliability(conf: np.ndarray, tp: np.ndarray, n_bins: int) -> Dict[str, Any]:
    """Equal-width bins on [0, 1]: mean confidence, TP fraction, ECE; Brier score and NLL."""
    c = np.asarray(conf, float)
    y = np.asarray(tp, float)
    idx = np.minimum((c * n_bins).astype(int), n_bins - 1)
    bins, ece = [], 0.0
    for b in range(n_bins):
        sel = idx == b
        k = int(sel.sum())
        entry = {"lo": b / n_bins, "hi": (b + 1) / n_bins, "n": k, "mean_confidence": None, "tp_fraction": None}
        if k:
            mc, fr = float(c[sel].mean()), float(y[sel].mean())
            entry["mean_confidence"], entry["tp_fraction"] = mc, fr
            ece += k / len(c) * abs(fr - mc)
        bins.append(entry)
    cc = np.clip(c, CONF_EPS, 1 - CONF_EPS)
    return {"n": int(len(c)), "ece": float(ece), "tp_fraction": float(y.mean()), "mean_confidence": float(c.mean()),
            "brier": float(np.mean((c - y) ** 2)),
            "nll": float(-np.mean(y * np.log(cc) + (1 - y) * np.log1p(-cc))), "bins": bins}


def precision_rejection(conf: np.ndarray, tp: np.ndarray, fractions: Sequence[float]) -> List[Dict[str, float]]:
    """Refusing the x% least confident detections: the TP fraction of those kept."""
    order = np.argsort(-np.asarray(conf, float), kind="stable")
    y = np.asarray(tp, float)[order]
    c = np.asarray(conf, float)[order]
    n = len(y)
    out = []
    for x in fractions:
        k = max(1, n - int(math.floor(x * n + 1e-9)))
        out.append({"fraction": float(x), "kept": int(k), "precision": float(y[:k].mean()),
                    "threshold": float(c[k - 1])})
    return out


def confidence_values(col: Collected) -> Dict[str, Tuple[Optional[np.ndarray], str]]:
    """Per kind: the confidences of all detections, or None and why not."""
    score = np.asarray(col.det_score, float)
    mix = np.asarray(col.det_mixture, float)
    out: Dict[str, Tuple[Optional[np.ndarray], str]] = {}
    if len(score) == 0:
        return {k: (None, "no detections") for k in CONF_KINDS}
    has_mix = bool(np.all(np.isfinite(mix)))
    score_ok = bool(np.all((score >= 0) & (score <= 1)))
    out["mixture_confidence"] = (mix, "") if has_mix else (None, "no part has uncertainty.mixture_confidence")
    out["score"] = (score, "") if score_ok else (None, "scores outside [0, 1] are not probabilities")
    if has_mix and score_ok:
        out["product"] = (mix * score, "")
    else:
        out["product"] = (None, out["mixture_confidence"][1] or out["score"][1])
    return out


# ----------------------------------------------------------------------------------------------
# Calibration files


def read_calibration(path: str) -> Dict[str, Any]:
    if not os.path.isfile(path):
        raise InputError(f"{path}: missing file")
    try:
        with open(path) as f:
            j = json.load(f, parse_constant=_reject_constant)
    except (ValueError, OSError, UnicodeDecodeError) as e:
        raise InputError(f"{path}: not valid JSON ({e})") from None
    if not isinstance(j, dict):
        raise InputError(f"{path}: expected a JSON object")
    for key in ("rotation_scale", "translation_scale"):
        if key not in j:
            raise InputError(f"{path}: missing field '{key}'")
        if not (_is_number(j[key]) and j[key] > 0):
            raise InputError(f"{path}: field '{key}' must be a positive number")
    conf = j.get("confidence", {})
    if not isinstance(conf, dict):
        raise InputError(f"{path}: field 'confidence' must be an object")
    for kind, v in conf.items():
        if kind not in CONF_KINDS:
            raise InputError(f"{path}: field 'confidence.{kind}': unknown kind (expected one of {', '.join(CONF_KINDS)})")
        if not (isinstance(v, dict) and _is_number(v.get("a")) and _is_number(v.get("b"))):
            raise InputError(f"{path}: field 'confidence.{kind}' must be {{\"a\": number, \"b\": number}}")
    return j


# ----------------------------------------------------------------------------------------------
# Drawing (OpenCV; 640 x 480)

W_IMG, H_IMG = 640, 480
FONT = cv2.FONT_HERSHEY_SIMPLEX
BLACK, GREY, LIGHT = (0, 0, 0), (130, 130, 130), (228, 228, 228)
COLORS = [(180, 105, 30), (20, 120, 240), (50, 160, 40), (40, 40, 200), (150, 60, 150)]


def _nice_linear_ticks(lo: float, hi: float, target: int = 6) -> List[float]:
    span = hi - lo
    raw = span / target
    mag = 10 ** math.floor(math.log10(raw))
    step = next(m * mag for m in (1, 2, 5, 10) if m * mag >= raw)
    first = math.ceil(lo / step - 1e-9) * step
    ticks = []
    v = first
    while v <= hi + 1e-9 * span:
        ticks.append(round(v, 10))
        v += step
    return ticks


def _log_ticks(lo: float, hi: float) -> List[float]:
    ticks = []
    for e in range(math.floor(math.log10(lo)) - 1, math.ceil(math.log10(hi)) + 1):
        for m in (1, 2, 5):
            v = m * 10.0 ** e
            if lo <= v <= hi:
                ticks.append(v)
    if len(ticks) > 9:
        ticks = [v for v in ticks if abs(math.log10(v) - round(math.log10(v))) < 1e-9] or ticks
    if len(ticks) < 2:
        ticks = [lo, hi]
    return ticks


def _fmt(v: float) -> str:
    if v == 0:
        return "0"
    if abs(v) >= 100:
        return f"{v:.0f}"
    if abs(v) >= 1:
        return f"{v:g}"
    return f"{v:.3g}"


def _text(img, s: str, org: Tuple[int, int], scale: float = 0.42, color=BLACK, anchor: str = "left") -> None:
    (w, h), _ = cv2.getTextSize(s, FONT, scale, 1)
    x, y = org
    if anchor == "center":
        x -= w // 2
    elif anchor == "right":
        x -= w
    cv2.putText(img, s, (int(x), int(y)), FONT, scale, color, 1, cv2.LINE_AA)


def _vertical_text(img, s: str, center: Tuple[int, int], scale: float = 0.45) -> None:
    (w, h), base = cv2.getTextSize(s, FONT, scale, 1)
    tile = np.full((h + base + 4, w + 4, 3), 255, np.uint8)
    cv2.putText(tile, s, (2, h + 1), FONT, scale, BLACK, 1, cv2.LINE_AA)
    tile = cv2.rotate(tile, cv2.ROTATE_90_COUNTERCLOCKWISE)
    th, tw = tile.shape[:2]
    x0 = max(0, center[0] - tw // 2)
    y0 = max(0, min(img.shape[0] - th, center[1] - th // 2))
    region = img[y0:y0 + th, x0:x0 + tw]
    np.minimum(region, tile[:region.shape[0], :region.shape[1]], out=region)


class Axes:
    """A plot area in pixel rectangle (x0, y0, x1, y1) with linear or log axes."""

    def __init__(self, img, rect, xlim, ylim, xlog=False, ylog=False):
        self.img, (self.x0, self.y0, self.x1, self.y1) = img, rect
        self.xlim, self.ylim, self.xlog, self.ylog = xlim, ylim, xlog, ylog

    def _frac(self, v, lim, log):
        if log:
            return (math.log10(v) - math.log10(lim[0])) / (math.log10(lim[1]) - math.log10(lim[0]))
        return (v - lim[0]) / (lim[1] - lim[0])

    def px(self, x, y) -> Tuple[int, int]:
        fx = self._frac(x, self.xlim, self.xlog)
        fy = self._frac(y, self.ylim, self.ylog)
        return (int(round(self.x0 + fx * (self.x1 - self.x0))), int(round(self.y1 - fy * (self.y1 - self.y0))))

    def frame(self, title: str, xlabel: str, ylabel: str) -> None:
        img = self.img
        xt = _log_ticks(*self.xlim) if self.xlog else _nice_linear_ticks(*self.xlim)
        yt = _log_ticks(*self.ylim) if self.ylog else _nice_linear_ticks(*self.ylim)
        for v in xt:
            x, _ = self.px(v, self.ylim[0])
            cv2.line(img, (x, self.y0), (x, self.y1), LIGHT, 1)
            cv2.line(img, (x, self.y1), (x, self.y1 + 4), BLACK, 1)
            _text(img, _fmt(v), (x, self.y1 + 17), 0.38, anchor="center")
        for v in yt:
            _, y = self.px(self.xlim[0], v)
            cv2.line(img, (self.x0, y), (self.x1, y), LIGHT, 1)
            cv2.line(img, (self.x0 - 4, y), (self.x0, y), BLACK, 1)
            _text(img, _fmt(v), (self.x0 - 7, y + 4), 0.38, anchor="right")
        cv2.rectangle(img, (self.x0, self.y0), (self.x1, self.y1), BLACK, 1)
        _text(img, title, ((self.x0 + self.x1) // 2, self.y0 - 9), 0.47, anchor="center")
        _text(img, xlabel, ((self.x0 + self.x1) // 2, self.y1 + 36), 0.43, anchor="center")
        _vertical_text(img, ylabel, (self.x0 - 48, (self.y0 + self.y1) // 2), 0.43)

    def _clip(self, pts):
        return [(min(max(x, self.x0), self.x1), min(max(y, self.y0), self.y1)) for x, y in pts]

    def line(self, xs, ys, color, thickness=2, dashed=False) -> None:
        pts = self._clip([self.px(x, y) for x, y in zip(xs, ys)])
        for p, q in zip(pts, pts[1:]):
            if not dashed:
                cv2.line(self.img, p, q, color, thickness, cv2.LINE_AA)
                continue
            length = math.hypot(q[0] - p[0], q[1] - p[1])
            n = max(1, int(length // 6))
            for i in range(0, n, 2):
                a = (p[0] + (q[0] - p[0]) * i / n, p[1] + (q[1] - p[1]) * i / n)
                b = (p[0] + (q[0] - p[0]) * min(i + 1, n) / n, p[1] + (q[1] - p[1]) * min(i + 1, n) / n)
                cv2.line(self.img, (int(a[0]), int(a[1])), (int(b[0]), int(b[1])), color, thickness, cv2.LINE_AA)

    def markers(self, xs, ys, color, filled=True) -> None:
        for p in self._clip([self.px(x, y) for x, y in zip(xs, ys)]):
            cv2.circle(self.img, p, 4, color, -1 if filled else 2, cv2.LINE_AA)


def _legend(img, entries, x: int, y: int, width: int = 0) -> None:
    """entries: (label, color or None, style 'line'|'dashed'|'marker'|'hollow'|'text')."""
    row = 19
    if width:
        cv2.rectangle(img, (x - 6, y - 14), (x + width, y - 14 + row * len(entries) + 6), (255, 255, 255), -1)
        cv2.rectangle(img, (x - 6, y - 14), (x + width, y - 14 + row * len(entries) + 6), GREY, 1)
    for i, (label, color, style) in enumerate(entries):
        yy = y + i * row
        if style == "text":
            _text(img, label, (x, yy), 0.38, color or BLACK)
            continue
        if style in ("line", "marker", "hollow"):
            cv2.line(img, (x, yy - 4), (x + 24, yy - 4), color, 2, cv2.LINE_AA)
        if style == "dashed":
            for k in range(0, 24, 8):
                cv2.line(img, (x + k, yy - 4), (x + k + 4, yy - 4), color, 2, cv2.LINE_AA)
        if style in ("marker", "hollow"):
            cv2.circle(img, (x + 12, yy - 4), 4, color, -1 if style == "marker" else 2, cv2.LINE_AA)
        _text(img, label, (x + 32, yy), 0.38)


def _square_axes(img) -> Tuple[int, int, int, int]:
    return (78, 48, 78 + 360, 48 + 360)


def plot_pose_reliability(path: str, quantity: str, unit: str, factor: float, raw: Dict, cal: Optional[Dict],
                          cal_note: str) -> None:
    """Observed against predicted RMS per bin, log-log, with the diagonal."""
    img = np.full((H_IMG, W_IMG, 3), 255, np.uint8)
    series = [("raw", raw, COLORS[0], True)] + ([("calibrated", cal, COLORS[1], False)] if cal else [])
    vals = [v * factor for _, s, _, _ in series for b in s["bins"] for v in (b["predicted_rms"], b["observed_rms"])]
    vals = [v for v in vals if v > 0] or [1.0]
    lo, hi = min(vals) / 1.4, max(vals) * 1.4
    if hi / lo < 10:
        mid = math.sqrt(lo * hi)
        lo, hi = mid / math.sqrt(10), mid * math.sqrt(10)
    ax = Axes(img, _square_axes(img), (lo, hi), (lo, hi), xlog=True, ylog=True)
    ax.frame(f"{quantity} reliability ({raw['n']} parts, {len(raw['bins'])} equal-count bins)",
             f"predicted RMS {quantity.lower()} error ({unit})", f"observed RMS {quantity.lower()} error ({unit})")
    ax.line([lo, hi], [lo, hi], GREY, 1, dashed=True)
    for _, s, color, filled in series:
        xs = [b["predicted_rms"] * factor for b in s["bins"]]
        ys = [max(b["observed_rms"] * factor, lo) for b in s["bins"]]
        ax.line(xs, ys, color, 1)
        ax.markers(xs, ys, color, filled)
    ref1, ref2 = expected_within(1.0), expected_within(2.0)
    entries = [("ideal: y = x", GREY, "dashed")]
    for label, s, color, filled in series:
        entries.append((f"{label} (x{s['scale']:.3g})", color, "marker" if filled else "hollow"))
    entries.append(("", None, "text"))
    for label, s, _, _ in series:
        entries += [(f"{label}:", None, "text"), (f"  RMS(e/sigma) {s['rms_z']:.2f}", None, "text"),
                    (f"  ENCE {s['ence']:.2f}", None, "text"),
                    (f"  e<=1s {100 * s['within_1sigma']:.0f}%  e<=2s {100 * s['within_2sigma']:.0f}%", None, "text")]
    entries += [("", None, "text"), ("expected (3-D Gaussian):", None, "text"),
                (f"  {100 * ref1['isotropic_3d']:.1f}% / {100 * ref2['isotropic_3d']:.1f}%", None, "text"),
                (f"  (1-D: {100 * ref1['one_d']:.1f}% / {100 * ref2['one_d']:.1f}%)", None, "text")]
    if cal_note:
        entries.append((cal_note, None, "text"))
    _legend(img, entries, 458, 64)
    cv2.imwrite(path, img)


def plot_confidence_reliability(path: str, kinds: Dict[str, Dict]) -> None:
    """TP fraction against mean confidence per bin, per kind, raw and calibrated."""
    img = np.full((H_IMG, W_IMG, 3), 255, np.uint8)
    ax = Axes(img, _square_axes(img), (0.0, 1.0), (0.0, 1.0))
    n = max([k["raw"]["n"] for k in kinds.values() if k.get("raw")] or [0])
    ax.frame(f"Detection confidence reliability ({n} detections)", "confidence (bin mean)",
             "fraction true positive (IoU >= 0.5)")
    ax.line([0, 1], [0, 1], GREY, 1, dashed=True)
    entries = [("ideal: y = x", GREY, "dashed")]
    for i, kind in enumerate(CONF_KINDS):
        k = kinds.get(kind, {})
        color = COLORS[i]
        for which, filled in (("raw", True), ("calibrated", False)):
            s = k.get(which)
            if not s:
                continue
            pts = [(b["mean_confidence"], b["tp_fraction"]) for b in s["bins"] if b["n"]]
            ax.line([p[0] for p in pts], [p[1] for p in pts], color, 2 if filled else 1, dashed=not filled)
            ax.markers([p[0] for p in pts], [p[1] for p in pts], color, filled)
            entries.append((f"{CONF_LABELS[kind]}{'' if filled else ' cal.'}", color, "marker" if filled else "hollow"))
            entries.append((f"    ECE {s['ece']:.3f}", None, "text"))
        if not k.get("raw"):
            entries.append((f"{CONF_LABELS[kind]}: n/a", None, "text"))
    _legend(img, entries, 458, 64)
    cv2.imwrite(path, img)


def plot_rejection(path: str, panels: List[Tuple[str, str, float, Optional[Dict]]]) -> None:
    """Mean error of the kept parts against the refused fraction; one panel per quantity."""
    img = np.full((H_IMG, W_IMG, 3), 255, np.uint8)
    tops = [(34, 196), (274, 436)]
    for (quantity, unit, factor, rej), (y0, y1) in zip(panels, tops):
        rect = (78, y0, 620, y1)
        if rej is None or not rej["fraction"]:
            ax = Axes(img, rect, (0, 100), (0, 1))
            ax.frame(f"{quantity}: no pose pairs", "refused (%)", f"mean error ({unit})")
            continue
        xs = [100 * f for f in rej["fraction"]]
        ys = [v * factor for v in rej["mean_error"]]
        yo = [v * factor for v in rej["oracle_mean_error"]]
        top = max(ys + yo + [rej["random_mean_error"] * factor]) * 1.15 or 1.0
        ax = Axes(img, rect, (0, 100), (0, top))
        ax.frame(f"{quantity}: mean error of the parts kept", "refused, most uncertain first (%)",
                 f"mean error ({unit})")
        ax.line([0, 100], [rej["random_mean_error"] * factor] * 2, GREY, 1, dashed=True)
        ax.line(xs, yo, COLORS[2], 1)
        ax.line(xs, ys, COLORS[0], 2)
        _legend(img, [("by predicted sigma", COLORS[0], "line"), ("oracle (by true error)", COLORS[2], "line"),
                      ("random (no ranking)", GREY, "dashed")], 430, y0 + 18, 186)
    cv2.imwrite(path, img)


# ----------------------------------------------------------------------------------------------
# Markdown


def _md_pose(name: str, unit: str, factor: float, rep: Dict) -> List[str]:
    raw, cal = rep["raw"], rep.get("calibrated")
    lines = [f"### {name} ({unit})", ""]
    head = "| bin | parts | predicted sigma range | predicted RMS | observed RMS |"
    sep = "|---|---|---|---|---|"
    if cal:
        head += f" calibrated RMS (x{cal['scale']:.3g}) |"
        sep += "---|"
    head += " e <= 1 sigma (cal.) | e <= 2 sigma (cal.) |" if cal else " e <= 1 sigma | e <= 2 sigma |"
    sep += "---|---|"
    lines += [head, sep]
    for i, b in enumerate(raw["bins"]):
        row = (f"| {i + 1} | {b['n']} | {b['sigma_min'] * factor:.3g} - {b['sigma_max'] * factor:.3g} | "
               f"{b['predicted_rms'] * factor:.3g} | {b['observed_rms'] * factor:.3g} |")
        if cal:
            cb = cal["bins"][i]
            row += f" {cb['predicted_rms'] * factor:.3g} |"
            row += f" {100 * cb['within_1sigma']:.0f}% | {100 * cb['within_2sigma']:.0f}% |"
        else:
            row += f" {100 * b['within_1sigma']:.0f}% | {100 * b['within_2sigma']:.0f}% |"
        lines.append(row)
    lines.append("")
    lines += ["| | scale | RMS(e/sigma) | median(e/sigma) | ENCE | e <= 1 sigma | e <= 2 sigma | NLL |",
              "|---|---|---|---|---|---|---|---|"]
    for label, s in (("raw", raw), ("calibrated", cal)):
        if s:
            lines.append(f"| {label} | {s['scale']:.4g} | {s['rms_z']:.3f} | {s['median_z']:.3f} | {s['ence']:.3f} | "
                         f"{100 * s['within_1sigma']:.1f}% | {100 * s['within_2sigma']:.1f}% | {s['nll']:.3f} |")
    lines += ["", f"Mean error {raw['mean_error'] * factor:.3g} {unit}, RMS {raw['rms_error'] * factor:.3g} {unit}. "
                  f"Expected for a calibrated sigma: e <= 1 sigma 60.8%, e <= 2 sigma 99.3% (isotropic 3-D "
                  f"Gaussian; 68.3% / 95.4% if one axis dominates); median(e/sigma) 0.888 (3-D) / 0.674 (1-D).", ""]
    return lines


def _md_rejection(rot: Optional[Dict], tr: Optional[Dict], scales: Tuple[float, float]) -> List[str]:
    lines = ["### Error against rejection (refusing the most uncertain parts first)", "",
             "| refused | parts kept | rotation mean (deg) | oracle | refuse if sigma_rot > (deg, raw / cal.) | "
             "translation mean (cm) | oracle | refuse if sigma_t > (cm, raw / cal.) |",
             "|---|---|---|---|---|---|---|---|"]
    for i, x in enumerate(rot["fraction"] if rot else []):
        lines.append(f"| {100 * x:.0f}% | {rot['kept'][i]} | {rot['mean_error'][i]:.3g} | {rot['oracle_mean_error'][i]:.3g} | "
                     f"{rot['threshold'][i]:.3g} / {rot['threshold'][i] * scales[0]:.3g} | "
                     f"{100 * tr['mean_error'][i]:.3g} | {100 * tr['oracle_mean_error'][i]:.3g} | "
                     f"{100 * tr['threshold'][i]:.3g} / {100 * tr['threshold'][i] * scales[1]:.3g} |")
    lines.append("")
    return lines


def _md_confidence(conf: Dict[str, Dict]) -> List[str]:
    lines = ["### Detection confidence", "",
             "| confidence | detections | TP fraction | mean confidence | ECE | Brier | calibrated ECE | Platt a, b |",
             "|---|---|---|---|---|---|---|---|"]
    for kind in CONF_KINDS:
        k = conf[kind]
        if not k.get("raw"):
            lines.append(f"| {CONF_LABELS[kind]} | - | - | - | - | - | - | n/a: {k['reason']} |")
            continue
        r, c, fit = k["raw"], k.get("calibrated"), k.get("platt")
        cal_ece = f"{c['ece']:.3f}" if c else "-"
        platt = f"{fit['a']:.3g}, {fit['b']:.3g}" if fit else ("- " + k["reason"]).strip()
        lines.append(f"| {CONF_LABELS[kind]} | {r['n']} | {r['tp_fraction']:.3f} | {r['mean_confidence']:.3f} | "
                     f"{r['ece']:.3f} | {r['brier']:.3f} | {cal_ece} | {platt} |")
    lines.append("")
    avail = [kind for kind in CONF_KINDS if conf[kind].get("raw")]
    if avail:
        lines += ["Refusing the least confident detections: the fraction of true positives among those kept "
                  "(and the confidence at the cut).", "",
                  "| refused | " + " | ".join(CONF_LABELS[k] for k in avail) + " |",
                  "|---|" + "---|" * len(avail)]
        for i, pc in enumerate(REJECTION_PERCENTS):
            cells = [f"{conf[k]['rejection'][i]['precision']:.3f} (c >= {conf[k]['rejection'][i]['threshold']:.3g})"
                     for k in avail]
            lines.append(f"| {pc}% | " + " | ".join(cells) + " |")
        lines.append("")
    for kind in CONF_KINDS:
        k = conf[kind]
        if not k.get("raw"):
            continue
        lines += [f"{CONF_LABELS[kind]}, per bin (raw" + (" | calibrated" if k.get("calibrated") else "") + "):", "",
                  "| bin | detections | mean confidence | TP fraction |" + (" cal. detections | cal. mean | cal. TP fraction |" if k.get("calibrated") else ""),
                  "|---|---|---|---|" + ("---|---|---|" if k.get("calibrated") else "")]
        for i, b in enumerate(k["raw"]["bins"]):
            f = lambda v: "-" if v is None else f"{v:.3f}"  # noqa: E731
            row = f"| {b['lo']:.1f}-{b['hi']:.1f} | {b['n']} | {f(b['mean_confidence'])} | {f(b['tp_fraction'])} |"
            if k.get("calibrated"):
                cb = k["calibrated"]["bins"][i]
                row += f" {cb['n']} | {f(cb['mean_confidence'])} | {f(cb['tp_fraction'])} |"
            lines.append(row)
        lines.append("")
    return lines


def write_markdown(path: str, report: Dict) -> None:
    c = report["counts"]
    mode = report["inputs"]["mode"]
    title = {"raw": "raw (no calibration)", "fit": f"fitted on this split ({report['inputs']['split']})",
             "apply": f"calibration from {report['inputs'].get('calibration')} "
                      f"(fitted on {report['inputs'].get('fitted_on')}) applied"}[mode]
    lines = [f"## Uncertainty calibration: {report['inputs']['split']}, {title}", "",
             f"{c['views']} views, {c['gt_parts']} ground-truth parts, {c['detections']} detections, "
             f"{c['true_positives']} true positives (IoU >= 0.5), {c['pose_pairs']} pose pairs.", ""]
    if report["rotation"]:
        lines += _md_pose("Rotation", "deg", 1.0, report["rotation"])
        lines += _md_pose("Translation 3D", "cm", 100.0, report["translation"])
        sc = (report["rotation"]["calibrated"] or report["rotation"]["raw"])["scale"]
        st = (report["translation"]["calibrated"] or report["translation"]["raw"])["scale"]
        lines += _md_rejection(report["rotation"]["rejection"], report["translation"]["rejection"], (sc, st))
    else:
        lines += ["No pose pairs (no matched part carries R and t).", ""]
    lines += _md_confidence(report["confidence"])
    with open(path, "w") as f:
        f.write("\n".join(lines))


# ----------------------------------------------------------------------------------------------
# Driver


def build_report(col: Collected, n_bins: int, conf_bins: int, fit: bool,
                 calib: Optional[Dict]) -> Tuple[Dict, Optional[Dict]]:
    """The report and, with fit, the calibration it fitted."""
    report: Dict[str, Any] = {"counts": {"views": col.views, "gt_parts": col.gt_parts,
                                         "detections": len(col.det_score), "true_positives": int(sum(col.det_tp)),
                                         "pose_pairs": len(col.cls), "true_positives_without_pose": col.tp_without_pose},
                              "expected_within": {"1sigma": expected_within(1.0), "2sigma": expected_within(2.0)}}
    fitted: Dict[str, Any] = {}
    fractions = [pc / 100 for pc in range(0, 96)]  # index = percent
    report["rotation"] = report["translation"] = None
    if col.cls:
        for key, err, sig in (("rotation", col.err_rot_deg, col.sig_rot_deg),
                              ("translation", col.err_t_m, col.sig_t_m)):
            e, s = np.asarray(err), np.asarray(sig)
            scale = fit_scale(e, s) if fit else (calib[f"{key}_scale"] if calib else None)
            if fit:
                fitted[f"{key}_scale"] = scale
            rej = rejection_curve(e, s, fractions)
            table = {k: [v[pc] for pc in REJECTION_PERCENTS] for k, v in rej.items() if isinstance(v, list)}
            table["random_mean_error"] = rej["random_mean_error"]
            report[key] = {"unit": "deg" if key == "rotation" else "m",
                           "raw": pose_reliability(e, s, n_bins),
                           "calibrated": pose_reliability(e, s, n_bins, scale) if scale is not None else None,
                           "rejection": table, "rejection_curve": rej}
    conf_report: Dict[str, Any] = {}
    tp = np.asarray(col.det_tp, bool)
    fitted_conf: Dict[str, Any] = {}
    for kind, (vals, reason) in confidence_values(col).items():
        entry: Dict[str, Any] = {"reason": reason, "raw": None, "calibrated": None, "platt": None}
        if vals is not None:
            entry["raw"] = confidence_reliability(vals, tp, conf_bins)
            entry["rejection"] = precision_rejection(vals, tp, [pc / 100 for pc in REJECTION_PERCENTS])
            ab = None
            if fit:
                if np.ptp(vals) > 0 and 0 < tp.sum() < len(tp):
                    ab = platt_fit(vals, tp)
                    fitted_conf[kind] = {"a": ab[0], "b": ab[1]}
                else:
                    entry["reason"] = "not fitted: constant confidence or labels"
            elif calib and kind in calib.get("confidence", {}):
                ab = (calib["confidence"][kind]["a"], calib["confidence"][kind]["b"])
            if ab is not None:
                entry["platt"] = {"a": ab[0], "b": ab[1]}
                entry["calibrated"] = confidence_reliability(platt_apply(vals, *ab), tp, conf_bins)
        conf_report[kind] = entry
    report["confidence"] = conf_report
    if fit:
        fitted["confidence"] = {k: {**v, "form": "p = sigmoid(a * logit(c) + b)"} for k, v in fitted_conf.items()}
        fitted["parts"] = len(col.cls)
        fitted["detections"] = len(col.det_score)
        fitted["method"] = {"pose": "sigma_cal = scale * sigma; scale = sqrt(mean((e / sigma)^2)), the Gaussian-NLL "
                                    "minimiser (RMS of e / sigma_cal = 1)",
                            "confidence": "Platt scaling on the logit, maximum likelihood (Newton)"}
    return report, (fitted if fit else None)


def run(gt: Sequence[str], predictions: str, out: str, fit: bool = False, apply: Optional[str] = None,
        n_bins: int = 10, conf_bins: int = 10) -> Dict:
    if fit and apply:
        raise InputError("give --fit or --apply, not both")
    if n_bins < 1 or conf_bins < 1:
        raise InputError("--bins and --conf-bins must be >= 1")
    calib = read_calibration(apply) if apply else None
    col = collect(gt, predictions)
    if fit and not col.cls:
        raise InputError(f"{predictions}: no matched part carries R and t: nothing to fit the pose scales on")
    report, fitted = build_report(col, n_bins, conf_bins, fit, calib)
    split = "+".join(os.path.basename(os.path.normpath(d)) for d in gt)
    report["inputs"] = {"gt": list(gt), "split": split, "predictions": predictions,
                        "mode": "fit" if fit else ("apply" if apply else "raw"), "calibration": apply,
                        "fitted_on": calib.get("fitted_on") if calib else (split if fit else None)}
    os.makedirs(out, exist_ok=True)
    if fitted is not None:
        fitted = {"rotation_scale": fitted.pop("rotation_scale"), "translation_scale": fitted.pop("translation_scale"),
                  "confidence": fitted.pop("confidence"), "fitted_on": split, **fitted}
        with open(os.path.join(out, "calibration.json"), "w") as f:
            json.dump(fitted, f, indent=2)
    note = {"fit": f"cal.: fitted here ({split})", "apply": f"cal.: from {report['inputs']['fitted_on']}",
            "raw": ""}[report["inputs"]["mode"]]
    for key, quantity, unit, factor in (("rotation", "Rotation", "deg", 1.0), ("translation", "Translation", "cm", 100.0)):
        r = report[key]
        if r:
            plot_pose_reliability(os.path.join(out, f"reliability_{key}.png"), quantity, unit, factor,
                                  r["raw"], r["calibrated"], note)
        else:
            img = np.full((H_IMG, W_IMG, 3), 255, np.uint8)
            _text(img, f"{quantity}: no pose pairs (no matched part carries R and t)", (40, 240), 0.5)
            cv2.imwrite(os.path.join(out, f"reliability_{key}.png"), img)
    plot_confidence_reliability(os.path.join(out, "reliability_confidence.png"), report["confidence"])
    plot_rejection(os.path.join(out, "rejection.png"),
                   [("Rotation", "deg", 1.0, report["rotation"]["rejection_curve"] if report["rotation"] else None),
                    ("Translation", "cm", 100.0, report["translation"]["rejection_curve"] if report["translation"] else None)])
    with open(os.path.join(out, "calibration_report.json"), "w") as f:
        json.dump(report, f, indent=1)
    write_markdown(os.path.join(out, "calibration.md"), report)
    return report


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="dfgap.calibration", description=__doc__.split("\n\n")[0])
    ap.add_argument("--gt", action="append", required=True, help="ground-truth split directory; repeatable")
    ap.add_argument("--predictions", required=True, help="predictions (JSON Lines, docs/evaluation.md)")
    ap.add_argument("--out", required=True, help="output directory")
    ap.add_argument("--fit", action="store_true", help="fit the calibration on this split; writes OUT/calibration.json")
    ap.add_argument("--apply", help="a calibration.json to apply (fitted on another split)")
    ap.add_argument("--bins", type=int, default=10, help="equal-count bins of the pose reliability")
    ap.add_argument("--conf-bins", type=int, default=10, help="equal-width bins of the confidence reliability")
    args = ap.parse_args(sys.argv[1:] if argv is None else argv)
    try:
        report = run(args.gt, args.predictions, args.out, args.fit, args.apply, args.bins, args.conf_bins)
    except ValueError as e:  # InputError and the dataset reader's ViewError
        print(f"dfgap.calibration: {' '.join(str(e).split())}", file=sys.stderr)
        return 2
    except OSError as e:
        print(f"dfgap.calibration: cannot write {args.out}: {e}", file=sys.stderr)
        return 1
    c = report["counts"]
    msg = f"{c['views']} views, {c['detections']} detections, {c['pose_pairs']} pose pairs"
    if report["rotation"]:
        r, t = report["rotation"], report["translation"]
        sr = (r["calibrated"] or r["raw"])
        st = (t["calibrated"] or t["raw"])
        msg += (f"; rotation RMS(e/sigma) {r['raw']['rms_z']:.3f} -> {sr['rms_z']:.3f}, "
                f"translation {t['raw']['rms_z']:.3f} -> {st['rms_z']:.3f}")
    print(f"{msg} -> {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
