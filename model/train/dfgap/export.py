"""Turns trainer checkpoints into the model file the board runs (docs/model-format.md):

    /usr/bin/python3 -m dfgap.export --seg SEG_CHECKPOINT --pose POSE_CHECKPOINT --out FILE [--name NAME]
    /usr/bin/python3 -m dfgap.export --seg SEG_CHECKPOINT --pose MODEL_FILE --out FILE
    /usr/bin/python3 -m dfgap.export --list FILE

The paper trains the two stages separately, so a model file is assembled from up to two
checkpoints; either may be left out (a seg-only file is what the segmentation benchmarks need).
Only what inference needs is kept: the state_dict as float32 under "seg." / "pose." names, and
the config the graph is rebuilt from; optimiser and RNG state stay behind. BatchNorm's
num_batches_tracked is dropped: it only counts training steps (and would need an int64 the
format does not have). A checkpoint whose weights hold NaN or Inf is refused, since the board
would run it without complaint and print garbage.

Checkpoints are pickles (torch 1.13's weights_only loader rejects the floats in a config), so
only export checkpoints you trust.

Either stage may instead come from a float model file this exporter wrote (--pose old.dfgap):
one stage retrained, the other kept as shipped, without its trainer checkpoint. Its tensors,
config section, iteration and command are carried over unchanged (f16 -> f32 -> f16 is exact),
and its source records the model file's digest with the checkpoint it came from. A quantized
file is refused: its int8 tensors are not the trained weights. Exit status: 0 done; 2 bad input, one line naming the file
and the problem; 1 the output could not be written.
"""

import argparse
import copy
import json
import math
import os
import sys
from typing import Any, Dict, List, Optional

import numpy as np
import torch

from .model_file import MAGIC, STAGES, ModelFile, ModelFileError, file_sha256, read_model, write_model

CHECKPOINT_FORMAT = "dfgap-checkpoint"
PRODUCER = "dfgap.export"
PRODUCER_VERSION = "1.0"
SKIPPED_SUFFIXES = ("num_batches_tracked",)

# The settings --list shows for each stage: the ones that fix the graph's sizes and switches.
SUMMARY_KEYS = {
    "seg": ["image_size", "widths", "global_channels", "mpm", "components", "prob_channels", "fpn_channels",
            "detections_per_image"],
    "pose": ["crop_size", "patch", "vit_dim", "vit_depth", "vit_heads", "keypoints", "depth", "encoding",
             "num_keypoints"],
}


class InputError(ValueError):
    """Bad input: reported as one line, exit status 2."""


def _first_line(e: BaseException) -> str:
    text = str(e).strip().splitlines()
    return text[0] if text else type(e).__name__


def load_checkpoint(path: str, stage: str) -> Dict[str, Any]:
    """The checkpoint at path, checked to be a trainer checkpoint of `stage`."""
    if not os.path.isfile(path):
        raise InputError(f"{path}: no such file" if not os.path.exists(path) else f"{path}: not a file")
    try:
        state = torch.load(path, map_location="cpu")
    except Exception as e:  # torch raises several types for files that are not checkpoints
        raise InputError(f"{path}: not a torch checkpoint ({_first_line(e)})") from e
    if not isinstance(state, dict) or "format" not in state:
        hint = "; a bare state_dict?" if isinstance(state, dict) and all(
            isinstance(v, torch.Tensor) for v in state.values()) else ""
        raise InputError(f"{path}: not a DFGAP checkpoint (no 'format': '{CHECKPOINT_FORMAT}'{hint})")
    if state["format"] != CHECKPOINT_FORMAT:
        raise InputError(f"{path}: not a DFGAP checkpoint (format {state['format']!r}, expected "
                         f"'{CHECKPOINT_FORMAT}')")
    if state.get("stage") != stage:
        raise InputError(f"{path}: a {state.get('stage')!r} checkpoint, given as --{stage}")
    if not isinstance(state.get("model"), dict):
        raise InputError(f"{path}: 'model' is missing or not a state_dict")
    cfg = state.get("config")
    if not isinstance(cfg, dict) or not isinstance(cfg.get(stage), dict):
        raise InputError(f"{path}: 'config' is missing or has no '{stage}' section")
    it = state.get("iteration")
    if it is not None and (not isinstance(it, int) or isinstance(it, bool) or it < 0):
        raise InputError(f"{path}: 'iteration' is {it!r}, not an integer >= 0")
    cmd = state.get("command")
    if cmd is not None and not isinstance(cmd, str):
        raise InputError(f"{path}: 'command' is not a string")
    return state


def is_model_file(path: str) -> bool:
    """Whether path starts with the model file's magic (a checkpoint is a zip or a pickle)."""
    try:
        with open(path, "rb") as f:
            return f.read(len(MAGIC)) == MAGIC
    except OSError:
        return False


def stage_from_model_file(path: str, stage: str):
    """(tensors, config, iteration, command, source) of `stage` in the float model file at path."""
    with read_model(path) as m:
        if m.quant:
            raise InputError(f"{path}: a quantized model file; give the float one (or the checkpoint) as --{stage}")
        if stage not in m.stages:
            raise InputError(f"{path}: has no {stage} stage (stages: {', '.join(m.stages)})")
        tensors = {k: np.array(v, dtype=np.float32) for k, v in m.tensors.items() if k.startswith(stage + ".")}
        meta = m.meta
        source: Dict[str, Any] = {"model_file_sha256": file_sha256(path)}
        old = meta.get("sources", {}).get(stage) if isinstance(meta.get("sources"), dict) else None
        if isinstance(old, dict):
            source.update({k: copy.deepcopy(v) for k, v in old.items() if k != "model_file_sha256"})
        it = meta.get("iteration", {}).get(stage) if isinstance(meta.get("iteration"), dict) else None
        cmd = meta.get("command", {}).get(stage) if isinstance(meta.get("command"), dict) else None
        return tensors, copy.deepcopy(m.config), it, cmd, source


def stage_tensors(path: str, stage: str, state_dict: Dict[str, Any]) -> Dict[str, np.ndarray]:
    """The state_dict as float32 arrays named '<stage>.<key>'."""
    out: Dict[str, np.ndarray] = {}
    for key, value in state_dict.items():
        if not isinstance(key, str) or not key:
            raise InputError(f"{path}: model has a key {key!r} that is not a name")
        if key.rsplit(".", 1)[-1] in SKIPPED_SUFFIXES:
            continue
        if not isinstance(value, torch.Tensor):
            raise InputError(f"{path}: model.{key} is a {type(value).__name__}, not a tensor")
        if not value.is_floating_point():
            raise InputError(f"{path}: model.{key} is {str(value.dtype).replace('torch.', '')}; only float "
                             f"tensors are exported")
        arr = value.detach().to("cpu", torch.float32).contiguous().numpy()
        bad = int(arr.size - np.count_nonzero(np.isfinite(arr)))
        if bad:
            raise InputError(f"{path}: model.{key} has {bad} non-finite values (NaN or Inf); the run diverged")
        out[f"{stage}.{key}"] = arr
    if not out:
        raise InputError(f"{path}: the state_dict has no tensors to export")
    return out


def stage_from_checkpoint(path: str, stage: str):
    """(tensors, config, iteration, command, source) of the trainer checkpoint at path."""
    state = load_checkpoint(path, stage)
    cfg = state["config"]
    source: Dict[str, Any] = {"checkpoint_sha256": file_sha256(path)}
    if isinstance(cfg.get("train"), dict):
        source["train"] = copy.deepcopy(cfg["train"])
    if isinstance(state.get("train_split"), str):
        source["train_split"] = state["train_split"]
    return (stage_tensors(path, stage, state["model"]), copy.deepcopy(cfg), state.get("iteration"),
            state.get("command"), source)


def assemble(checkpoints: Dict[str, str], name: str):
    """(tensors, config, meta) for the model file from {stage: checkpoint or model file path}."""
    stages = [s for s in STAGES if s in checkpoints]
    tensors: Dict[str, np.ndarray] = {}
    config: Optional[Dict[str, Any]] = None
    meta: Dict[str, Any] = {"name": name, "producer": PRODUCER, "producer_version": PRODUCER_VERSION,
                            "stages": stages, "iteration": {}, "command": {}, "sources": {}}
    for stage in stages:
        path = checkpoints[stage]
        read = stage_from_model_file if is_model_file(path) else stage_from_checkpoint
        stage_tensors_, cfg, iteration, command, source = read(path, stage)
        tensors.update(stage_tensors_)
        # The first source gives every section; a later one only its own stage's.
        if config is None:
            config = cfg
        else:
            config[stage] = cfg[stage]
        if iteration is not None:
            meta["iteration"][stage] = iteration
        if command is not None:
            meta["command"][stage] = command
        meta["sources"][stage] = source
    return tensors, config, meta


def _fmt_bytes(n: int) -> str:
    return f"{n:,} bytes"


def listing(m: ModelFile) -> str:
    h = m.header
    flag_names = [n for bit, n in ((1, "seg"), (2, "pose"), (4, "quantized")) if h.flags & bit]
    meta = m.meta
    lines = [
        f"file      {m.path} ({_fmt_bytes(m.file_size)})",
        f"header    magic {h.magic.decode('ascii')}, version {h.version}, {h.header_size} bytes, flags 0x{h.flags:x} "
        f"({' '.join(flag_names)}), {h.tensor_count} tensors",
        f"sections  json at {h.json_offset} ({_fmt_bytes(h.json_size)}), data at {h.data_offset} "
        f"({_fmt_bytes(h.data_size)}); crc32 0x{h.checksum:08x}, header crc32 0x{h.header_checksum:08x}",
        f"model     {meta['name']!r} by {meta['producer']} {meta['producer_version']}, stages {', '.join(m.stages)}",
    ]
    iterations = meta.get("iteration") if isinstance(meta.get("iteration"), dict) else {}
    for stage in m.stages:
        section = m.config[stage]
        shown = " ".join(f"{k}={json.dumps(section[k])}" for k in SUMMARY_KEYS.get(stage, []) if k in section)
        parts = ([f"iteration {iterations[stage]}"] if stage in iterations else []) + [f"{len(section)} settings"]
        lines.append(f"{stage:<9} {', '.join(parts)}" + (f": {shown}" if shown else ""))
    rows = [("name", "dtype", "shape", "bytes", "quant")]
    for e in m.entries:
        q = ""
        if e.quant is not None:
            q = "per tensor" if e.quant.axis == -1 else f"axis {e.quant.axis} ({len(e.quant.scale)} channels)"
        rows.append((e.name, e.dtype, "x".join(map(str, e.shape)) or "scalar", f"{e.size:,}", q))
    widths = [max(len(r[i]) for r in rows) for i in range(5)]
    lines.append("tensors")
    for r in rows:
        lines.append("  " + f"{r[0]:<{widths[0]}}  {r[1]:<{widths[1]}}  {r[2]:<{widths[2]}}  "
                     f"{r[3]:>{widths[3]}}  {r[4]}".rstrip())
    values = sum(math.prod(e.shape) for e in m.entries)
    tensor_bytes = sum(e.size for e in m.entries)
    lines.append(f"total     {len(m.entries)} tensors, {values:,} values, {_fmt_bytes(tensor_bytes)} of tensor data "
                 f"({_fmt_bytes(h.data_size)} with alignment); file {_fmt_bytes(m.file_size)}")
    return "\n".join(lines)


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


def main(argv: Optional[List[str]] = None) -> int:
    torch.set_num_threads(1)  # loading and converting is not worth a second core
    ap = _Parser(prog="dfgap.export", description=__doc__.split("\n\n")[0],
                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seg", metavar="CHECKPOINT", help="segmentation-stage trainer checkpoint (or a float "
                                                        "model file holding the seg stage)")
    ap.add_argument("--pose", metavar="CHECKPOINT", help="pose-stage trainer checkpoint (or a float model file "
                                                         "holding the pose stage)")
    ap.add_argument("--out", metavar="FILE", help="the model file to write (atomically)")
    ap.add_argument("--name", help="model name stored in the file (default: FILE's name without extension)")
    ap.add_argument("--dtype", choices=["f32", "f16"], default="f32",
                    help="weight storage: f16 halves the file (the shipped float model: the repository "
                         "keeps weights under 25 MB); readers widen to float32 at load")
    ap.add_argument("--list", metavar="FILE", help="check a model file and print its header, config and tensors")
    args = ap.parse_args(argv)
    try:
        if args.list is not None:
            if args.seg or args.pose or args.out or args.name:
                ap.error("--list takes no other option")
            with read_model(args.list) as m:
                print(listing(m))
            return 0
        if not args.seg and not args.pose:
            ap.error("give --seg and/or --pose (or --list FILE)")
        if not args.out:
            ap.error("--out FILE is required")
        name = args.name if args.name is not None else os.path.splitext(os.path.basename(args.out))[0]
        checkpoints = {s: p for s, p in (("seg", args.seg), ("pose", args.pose)) if p}
        tensors, config, meta = assemble(checkpoints, name)
        if args.dtype == "f16":
            for k, v in tensors.items():
                h = v.astype(np.float16)
                if not np.isfinite(h).all():
                    raise InputError(f"model tensor {k} overflows float16 (|x| > 65504); export as f32")
                tensors[k] = h
            meta["weights_dtype"] = "f16"
        try:
            write_model(args.out, tensors, config, meta)
        except OSError as e:
            print(f"dfgap.export: error: {args.out}: cannot write ({e.strerror or e})", file=sys.stderr)
            return 1
        counts = ", ".join(f"{s} {sum(1 for n in tensors if n.startswith(s + '.'))}" for s in meta["stages"])
        print(f"wrote {args.out}: {len(tensors)} tensors ({counts}), {_fmt_bytes(os.path.getsize(args.out))}")
        return 0
    except (InputError, ModelFileError) as e:
        print(f"dfgap.export: error: {e}", file=sys.stderr)
        return 2
    except OSError as e:  # reading a checkpoint (hashing it) failed
        print(f"dfgap.export: error: {e.filename}: cannot read ({e.strerror or e})", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
