"""A training run's resumable state as one small file that can be committed, and back:

    /usr/bin/python3 -m dfgap.runstate pack    --run RUN_DIR --out FILE.pt
    /usr/bin/python3 -m dfgap.runstate restore --packed FILE.pt --run RUN_DIR

Every process of a session ends with it and a new machine has only what is committed, while a
run directory's checkpoint.pt is float32 with AdamW's two moments (12 bytes per parameter). The
packed file keeps the weights in float16 and the moments in bfloat16 (6 bytes per parameter):
AdamW's second moment holds squares of gradients, down to 1e-20 and below, which float16 would
flush to zero and turn the first resumed steps into huge ones; bfloat16 keeps float32's range.
It also carries the run's log.csv and command.txt, so the curves and the command survive too.

restore writes RUN_DIR/checkpoint.pt only when the packed state is further along than what the
run directory has (a machine that kept its cache goes on from its own, newer state).
"""

import argparse
import io
import os
import sys
from typing import Dict

import torch

from .train import CHECKPOINT_FORMAT, load_checkpoint, read_state, save_checkpoint

PACKED_FORMAT = "dfgap-run-state"
_MOMENTS = ("exp_avg", "exp_avg_sq", "max_exp_avg_sq")


def _read(path: str) -> bytes:
    with open(path, "rb") as f:
        return f.read()


def pack(run_dir: str, out: str) -> Dict:
    ckpt = os.path.join(run_dir, "checkpoint.pt")
    state = read_state(ckpt, CHECKPOINT_FORMAT, "checkpoint")
    model = {k: v.half() if v.is_floating_point() else v for k, v in state["model"].items()}
    opt = state["optimizer"]
    packed_opt = {"param_groups": opt["param_groups"], "state": {}}
    for pid, s in opt["state"].items():
        packed_opt["state"][pid] = {k: v.bfloat16() if k in _MOMENTS and torch.is_tensor(v) else v
                                    for k, v in s.items()}
    files = {}
    for name in ("log.csv", "command.txt"):
        p = os.path.join(run_dir, name)
        if os.path.exists(p):
            files[name] = _read(p)
    packed = {"format": PACKED_FORMAT, "stage": state["stage"], "config": state["config"],
              "iteration": state["iteration"], "model": model, "optimizer": packed_opt,
              "rng": state["rng"], "command": state.get("command", ""), "files": files}
    buf = io.BytesIO()
    torch.save(packed, buf)
    tmp = out + ".tmp"
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    with open(tmp, "wb") as f:
        f.write(buf.getvalue())
    os.replace(tmp, out)
    return {"iteration": state["iteration"], "bytes": len(buf.getvalue())}


def _unpack(packed: Dict) -> Dict:
    model = {k: v.float() if v.is_floating_point() else v for k, v in packed["model"].items()}
    opt = {"param_groups": packed["optimizer"]["param_groups"], "state": {}}
    for pid, s in packed["optimizer"]["state"].items():
        opt["state"][pid] = {k: v.float() if k in _MOMENTS and torch.is_tensor(v) else v for k, v in s.items()}
    return {"format": CHECKPOINT_FORMAT, "stage": packed["stage"], "config": packed["config"],
            "iteration": packed["iteration"], "model": model, "optimizer": opt, "rng": packed["rng"],
            "command": packed["command"]}


def restore(packed_path: str, run_dir: str) -> str:
    packed = read_state(packed_path, PACKED_FORMAT, "packed run state")
    ckpt = os.path.join(run_dir, "checkpoint.pt")
    if os.path.exists(ckpt):
        have = int(load_checkpoint(ckpt, packed["stage"])["iteration"])
        if have >= int(packed["iteration"]):
            return f"{ckpt}: at iteration {have}, not behind the packed {packed['iteration']}; kept"
    os.makedirs(run_dir, exist_ok=True)
    save_checkpoint(ckpt, _unpack(packed))
    for name, data in packed.get("files", {}).items():
        with open(os.path.join(run_dir, name), "wb") as f:
            f.write(data)
    return f"{ckpt}: restored at iteration {packed['iteration']} from {packed_path}"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="dfgap.runstate", description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    p = sub.add_parser("pack", help="RUN_DIR/checkpoint.pt -> a committable file")
    p.add_argument("--run", required=True)
    p.add_argument("--out", required=True)
    r = sub.add_parser("restore", help="a packed file -> RUN_DIR/checkpoint.pt, unless RUN_DIR is further")
    r.add_argument("--packed", required=True)
    r.add_argument("--run", required=True)
    args = ap.parse_args(sys.argv[1:] if argv is None else argv)
    try:
        if args.cmd == "pack":
            info = pack(args.run, args.out)
            print(f"{args.out}: iteration {info['iteration']}, {info['bytes'] / 2**20:.1f} MiB")
        else:
            print(restore(args.packed, args.run))
        return 0
    except (RuntimeError, OSError, KeyError) as e:
        print(f"dfgap.runstate: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
