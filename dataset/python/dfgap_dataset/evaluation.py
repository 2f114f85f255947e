"""Scoring from Python: write predictions in the evaluator's format and run dfgap-eval.

The metrics live in one place, the C++ evaluator (docs/evaluation.md); training code calls it
through this module instead of re-implementing AP and the symmetric rotation error.

    preds = [{"name": view.name, "parts": [prediction_part("hinge_door", 0.9, mask, R, t)]}]
    write_predictions("preds.jsonl", preds)
    result = evaluate(["data/gapart-synth/val"], "preds.jsonl")
    result["groups"]["seen"]["ap50"]          # percent
"""

import json
import os
import subprocess
import tempfile
from pathlib import Path
from typing import Any, Dict, Iterable, List, Optional, Sequence, Union

import numpy as np

from .views import CLASS_NAMES

PathLike = Union[str, "os.PathLike[str]"]


class EvaluationError(RuntimeError):
    """dfgap-eval refused the input (its message names the file, line and field)."""


def rle_encode(mask: np.ndarray) -> Dict[str, Any]:
    """Row-major run lengths of a binary mask, starting with a run of zeros."""
    m = np.asarray(mask)
    flat = (m.reshape(-1) != 0).astype(np.int8)
    bounds = np.concatenate([[0], np.flatnonzero(np.diff(flat)) + 1, [flat.size]])
    counts = np.diff(bounds).tolist()
    if flat.size and flat[0] == 1:
        counts = [0] + counts
    return {"size": [int(m.shape[0]), int(m.shape[1])], "counts": [int(c) for c in counts]}


def rle_decode(rle: Dict[str, Any]) -> np.ndarray:
    h, w = rle["size"]
    counts = np.asarray(rle["counts"], dtype=np.int64)
    if counts.sum() != h * w:
        raise ValueError(f"RLE counts sum to {counts.sum()}, expected {h}*{w}")
    values = np.arange(len(counts)) % 2
    return np.repeat(values, counts).astype(bool).reshape(h, w)


def prediction_part(cls: Union[int, str], score: float, mask: np.ndarray,
                    R: Optional[np.ndarray] = None, t: Optional[np.ndarray] = None,
                    uncertainty: Optional[Dict[str, float]] = None) -> Dict[str, Any]:
    """One predicted part; R, t in the camera frame (p_cam = R p_part + t, metres)."""
    name = CLASS_NAMES[cls] if isinstance(cls, (int, np.integer)) else str(cls)
    part: Dict[str, Any] = {"class": name, "score": float(score), "mask": rle_encode(mask)}
    if (R is None) != (t is None):
        raise ValueError("give both R and t, or neither")
    if R is not None:
        part["R"] = np.asarray(R, dtype=float).reshape(3, 3).tolist()
        part["t"] = np.asarray(t, dtype=float).reshape(3).tolist()
    if uncertainty is not None:
        part["uncertainty"] = {k: float(v) for k, v in uncertainty.items()}
    return part


def write_predictions(path: PathLike, views: Iterable[Dict[str, Any]]) -> None:
    """JSON Lines, one {"name", "parts"} object per view."""
    tmp = Path(str(path) + ".tmp")
    with open(tmp, "w") as f:
        for v in views:
            f.write(json.dumps({"name": v["name"], "parts": list(v["parts"])}) + "\n")
    os.replace(tmp, path)


def default_binary() -> Path:
    env = os.environ.get("DFGAP_EVAL")
    if env:
        return Path(env)
    return Path(__file__).resolve().parents[3] / "build" / "eval" / "dfgap-eval"


def evaluate(gt_dirs: Sequence[PathLike], predictions: PathLike,
             binary: Optional[PathLike] = None) -> Dict[str, Any]:
    """Runs dfgap-eval and returns its JSON result (AP values in percent, errors in deg / cm)."""
    exe = Path(binary) if binary else default_binary()
    if not exe.is_file():
        raise EvaluationError(f"{exe}: dfgap-eval not built (run deploy/setup.sh)")
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "result.json"
        cmd: List[str] = [str(exe)]
        for d in gt_dirs:
            cmd += ["--gt", str(d)]
        cmd += ["--predictions", str(predictions), "--json", str(out)]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            raise EvaluationError(proc.stderr.strip() or f"dfgap-eval exited {proc.returncode}")
        return json.loads(out.read_text())
