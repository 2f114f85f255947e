"""Training CLI for either stage (the paper trains them separately):

    /usr/bin/python3 -m dfgap.train --stage seg --config edge --train DIR --out RUN_DIR
        [--iterations N] [--set section.key=value ...] [--threads 2]

A run directory holds checkpoint.pt (the latest; written atomically every train.checkpoint_every
iterations and when the process is interrupted by SIGINT or SIGTERM), log.csv and log.jsonl
(one row per train.log_every iterations: every loss term, the total, the learning rate,
seconds per iteration), config.json and command.txt. Running the same command again resumes
from checkpoint.pt: model, optimiser, schedule, data order and random state, so an interrupted
run ends where an uninterrupted one would (up to floating-point non-determinism of the kernels).

Data order is a fixed permutation per epoch (seeded by train.seed and the epoch), so resuming
at iteration i restarts the epoch's permutation at the right offset without reading the
samples before it.
"""

import argparse
import csv
import json
import math
import os
import signal
import sys
import time
from typing import Dict, Iterator, List

import torch
from torch.utils.data import DataLoader, Sampler

from . import balance
from . import config as config_mod

try:
    from tqdm import tqdm
except ImportError:  # tqdm is in deploy/debian-packages.txt; without it, plain log lines
    tqdm = None

CHECKPOINT_FORMAT = "dfgap-checkpoint"


class EpochSampler(Sampler):
    """Indices of epoch e, starting at `start`: a permutation seeded by (seed, e), or with
    weights, n draws with replacement from them under the same seed."""

    def __init__(self, n: int, seed: int, epoch: int, start: int = 0, weights=None):
        self.n, self.seed, self.epoch, self.start = n, seed, epoch, start
        self.weights = None if weights is None else torch.as_tensor(weights, dtype=torch.float64)

    def __iter__(self) -> Iterator[int]:
        g = torch.Generator().manual_seed(self.seed * 100003 + self.epoch)
        if self.weights is not None:
            order = torch.multinomial(self.weights, self.n, replacement=True, generator=g)
        else:
            order = torch.randperm(self.n, generator=g)
        return iter(order[self.start:].tolist())

    def __len__(self) -> int:
        return self.n - self.start


def stage_for(name: str, cfg: Dict):
    if name == "seg":
        from .seg_stage import SegStage
        return SegStage(cfg)
    if name == "pose":
        from .pose_stage import PoseStage
        return PoseStage(cfg)
    raise config_mod.ConfigError(f"unknown stage '{name}' (seg or pose)")


def learning_rate(it: int, cfg: Dict) -> float:
    """Linear warm-up, then cosine decay to 5% of train.lr at train.iterations."""
    base, warm, total = cfg["lr"], cfg["warmup"], max(1, cfg["iterations"])
    if it < warm:
        return base * (it + 1) / warm
    p = min(1.0, (it - warm) / max(1, total - warm))
    return base * (0.05 + 0.95 * 0.5 * (1 + math.cos(math.pi * p)))


def clip_gradients(params, max_norm: float) -> float:
    """Global 2-norm clipping with the norm summed in float64: float32 squares of gradients above
    ~1e19 overflow to an infinite norm, which would zero the step instead of scaling it."""
    total = math.sqrt(sum(float(p.grad.double().pow(2).sum()) for p in params if p.grad is not None))
    if total > max_norm:
        for p in params:
            if p.grad is not None:
                p.grad.mul_(max_norm / total)
    return total


def save_checkpoint(path: str, state: Dict) -> None:
    tmp = path + ".tmp"
    torch.save(state, tmp)
    os.replace(tmp, path)


def read_state(path: str, fmt: str, what: str) -> Dict:
    """A torch file holding a dict whose "format" is fmt; RuntimeError naming the file otherwise."""
    try:
        state = torch.load(path, map_location="cpu")
    except Exception as e:  # torch raises several types for damaged files
        raise RuntimeError(f"{path}: not a readable {what} ({e})") from e
    if not isinstance(state, dict) or state.get("format") != fmt:
        raise RuntimeError(f"{path}: not a DFGAP {what}")
    return state


def load_checkpoint(path: str, stage: str) -> Dict:
    state = read_state(path, CHECKPOINT_FORMAT, "checkpoint")
    if state.get("stage") != stage:
        raise RuntimeError(f"{path}: a '{state.get('stage')}' checkpoint, not '{stage}'")
    return state


class Logger:
    def __init__(self, run_dir: str, resume: bool):
        self.csv_path = os.path.join(run_dir, "log.csv")
        self.jsonl = open(os.path.join(run_dir, "log.jsonl"), "a" if resume else "w")
        self.fields: List[str] = []
        if resume and os.path.exists(self.csv_path):
            with open(self.csv_path) as f:
                header = f.readline().strip()
            self.fields = header.split(",") if header else []
        else:
            open(self.csv_path, "w").close()

    def write(self, row: Dict) -> None:
        self.jsonl.write(json.dumps(row) + "\n")
        self.jsonl.flush()
        if not self.fields:
            self.fields = list(row)
            with open(self.csv_path, "w") as f:
                f.write(",".join(self.fields) + "\n")
        with open(self.csv_path, "a", newline="") as f:
            csv.DictWriter(f, self.fields, extrasaction="ignore").writerow(row)


def parse_args(argv):
    ap = argparse.ArgumentParser(prog="dfgap.train", description=__doc__.split("\n\n")[0])
    ap.add_argument("--stage", required=True, choices=["seg", "pose"])
    ap.add_argument("--config", default="edge", help="preset: edge or paper")
    ap.add_argument("--train", required=True, help="training split directory (GAPartNet layout)")
    ap.add_argument("--out", required=True, help="run directory (created; resumed if it has a checkpoint)")
    ap.add_argument("--iterations", type=int, help="overrides train.iterations")
    ap.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE")
    ap.add_argument("--threads", type=int, help="overrides train.threads")
    ap.add_argument("--autocast", choices=["off", "bf16"],
                    help="overrides train.autocast, also on a resumed run (the arithmetic, not the model)")
    ap.add_argument("--stop-after", type=int, metavar="N",
                    help="stop at iteration N without changing the schedule (ablations compare runs "
                         "at the same point of the same schedule)")
    ap.add_argument("--snapshot-at", type=int, action="append", default=[], metavar="N",
                    help="also keep a copy checkpoint-N.pt at iteration N; repeatable")
    ap.add_argument("--quiet", action="store_true", help="no progress bar")
    return ap.parse_args(argv)


def build_config(args) -> Dict:
    cfg = config_mod.preset(args.config)
    for o in args.set:
        config_mod.apply_override(cfg, o)
    if args.iterations is not None:
        cfg["train"]["iterations"] = args.iterations
    if args.threads is not None:
        cfg["train"]["threads"] = args.threads
    if args.autocast is not None:
        cfg["train"]["autocast"] = args.autocast
    return cfg


def train(args) -> int:
    os.makedirs(args.out, exist_ok=True)
    ckpt_path = os.path.join(args.out, "checkpoint.pt")
    resume = os.path.exists(ckpt_path)
    if resume:
        state = load_checkpoint(ckpt_path, args.stage)
        cfg = state["config"]
        if args.iterations is not None:  # a resumed run may be extended
            cfg["train"]["iterations"] = args.iterations
        if args.threads is not None:  # does not change the result, only the speed
            cfg["train"]["threads"] = args.threads
        if args.autocast is not None:
            cfg["train"]["autocast"] = args.autocast
    else:
        state = None
        cfg = build_config(args)
    tcfg = cfg["train"]
    torch.set_num_threads(int(tcfg["threads"]))
    torch.manual_seed(tcfg["seed"])
    stage = stage_for(args.stage, cfg)
    model = stage.build_model()
    params = [p for p in model.parameters() if p.requires_grad]
    opt = torch.optim.AdamW(params, lr=tcfg["lr"], weight_decay=tcfg["weight_decay"])
    it = 0
    if state is not None:
        model.load_state_dict(state["model"])
        opt.load_state_dict(state["optimizer"])
        it = int(state["iteration"])
        torch.set_rng_state(state["rng"])
    command = " ".join(["/usr/bin/python3 -m dfgap.train"] + sys.argv[1:])
    with open(os.path.join(args.out, "config.json"), "w") as f:
        json.dump(cfg, f, indent=1)
    with open(os.path.join(args.out, "command.txt"), "a") as f:
        f.write(command + "\n")
    if tcfg.get("autocast", "off") not in ("off", "bf16"):
        raise config_mod.ConfigError(f"train.autocast '{tcfg['autocast']}': off or bf16")
    forward = stage.autocast_forward(model) if tcfg.get("autocast", "off") == "bf16" else model
    data = stage.dataset(args.train, train=True)
    n, batch = len(data), int(tcfg["batch"])
    weights = None
    mode = tcfg.get("balance", "none")
    if mode == "class":
        weights = stage.sample_weights(data, float(tcfg.get("balance_power", 1.0)))
        shares = balance.class_shares(weights, stage.sample_classes(data))
        plain = balance.class_shares([1.0] * n, stage.sample_classes(data))
        print("class shares of the parts drawn (plain -> balanced): " +
              ", ".join(f"{c}: {plain[c]:.1%} -> {shares[c]:.1%}" for c in shares), file=sys.stderr, flush=True)
    elif mode != "none":
        raise config_mod.ConfigError(f"train.balance '{mode}': none or class")
    per_epoch = max(1, n // batch)
    total = int(tcfg["iterations"])
    end = min(total, args.stop_after) if args.stop_after else total
    logger = Logger(args.out, resume)
    stop = {"signal": None}

    def on_signal(signum, _frame):
        stop["signal"] = signum

    old_handlers = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}

    def snapshot(iteration: int) -> Dict:
        return {"format": CHECKPOINT_FORMAT, "stage": args.stage, "config": cfg, "iteration": iteration,
                "model": model.state_dict(), "optimizer": opt.state_dict(), "rng": torch.get_rng_state(),
                "command": command, "train_split": os.path.abspath(args.train)}

    bar = tqdm(total=end, initial=it, unit="it", dynamic_ncols=True) if tqdm and not args.quiet else None
    model.train()
    sums: Dict[str, float] = {}
    count, good, t_last = 0, 0, time.time()
    skipped = consecutive_skips = 0
    try:
        while it < end and stop["signal"] is None:
            epoch, offset = divmod(it, per_epoch)
            loader = DataLoader(data, batch_size=batch, drop_last=True, collate_fn=stage.collate,
                                num_workers=int(tcfg["workers"]),
                                sampler=EpochSampler(n, tcfg["seed"], epoch, offset * batch, weights))
            for b in loader:
                lr = learning_rate(it, tcfg)
                for g in opt.param_groups:
                    g["lr"] = lr
                terms = stage.losses(forward, b)
                loss = sum(terms.values())
                opt.zero_grad(set_to_none=True)
                grad_norm = float("nan")
                bad: List[str] = []
                if torch.isfinite(loss):
                    loss.backward()
                    bad = [n for n, p in model.named_parameters()
                           if p.grad is not None and not torch.isfinite(p.grad).all()]
                    if not bad:
                        grad_norm = clip_gradients(params, 10.0)
                if not math.isfinite(grad_norm):
                    # one bad batch must not poison the weights: skip the step, say so, and give
                    # up only if it keeps happening
                    skipped += 1
                    consecutive_skips += 1
                    print(f"iteration {it}: non-finite loss or gradient (in {bad[:3]}), step skipped "
                          f"({ {k: float(v) for k, v in terms.items()} })", file=sys.stderr)
                    dump = os.path.join(args.out, "nonfinite-step.pt")
                    if not os.path.exists(dump):  # the first one, to reproduce it offline
                        torch.save({"iteration": it, "batch": b, "model": model.state_dict()}, dump)
                    if consecutive_skips >= 20:
                        raise FloatingPointError(f"iteration {it}: 20 non-finite steps in a row")
                    opt.zero_grad(set_to_none=True)
                else:
                    consecutive_skips = 0
                    opt.step()
                    for k, v in terms.items():
                        sums[k] = sums.get(k, 0.0) + float(v)
                    sums["loss"] = sums.get("loss", 0.0) + float(loss)
                    good += 1
                it += 1
                count += 1
                if bar:
                    bar.update(1)
                    bar.set_postfix(loss=f"{float(loss):.3f}", lr=f"{lr:.1e}")
                if it % tcfg["log_every"] == 0 or it == end:
                    now = time.time()
                    row = {"iteration": it, "epoch": epoch, "lr": lr, "s_per_it": (now - t_last) / count,
                           "skipped": skipped}
                    row.update({k: v / max(1, good) for k, v in sums.items()})
                    logger.write(row)
                    if not bar:
                        print(json.dumps(row), flush=True)
                    sums, count, good, t_last = {}, 0, 0, now
                if it % tcfg["checkpoint_every"] == 0 or it == end:
                    save_checkpoint(ckpt_path, snapshot(it))
                if it in args.snapshot_at:
                    save_checkpoint(os.path.join(args.out, f"checkpoint-{it}.pt"), snapshot(it))
                if it >= end or stop["signal"] is not None:
                    break
    except RuntimeError:
        # a signal sent to the whole process group also ends the data-loading workers, and the
        # loader then raises: that is still an interruption, with the state of step `it` intact
        if stop["signal"] is None:
            raise
    finally:
        if bar:
            bar.close()
        for s, h in old_handlers.items():
            signal.signal(s, h)
    if stop["signal"] is not None:
        save_checkpoint(ckpt_path, snapshot(it))
        print(f"interrupted at iteration {it}; checkpoint saved, run the same command to resume", file=sys.stderr)
        return 130
    return 0


def main(argv=None) -> int:
    args = parse_args(sys.argv[1:] if argv is None else argv)
    try:
        return train(args)
    except (config_mod.ConfigError, RuntimeError, ValueError, OSError) as e:
        print(f"dfgap.train: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
