"""float32 against bfloat16 autocast for one training stage, on this CPU, in the same run:

    /usr/bin/python3 -m dfgap.autocast_bench --stage seg|pose --config gripper --train SPLIT
        [--steps 20] [--threads 1] [--set section.key=value ...]

Both start from the same weights and take the same batches in the same order; each prints the
median seconds per training step (forward, backward, AdamW) and the mean loss of its last half,
then the ratio. Pause other jobs while it runs: the figures are only as quiet as the machine.
"""

import argparse
import copy
import statistics
import sys
import time

import torch
from torch.utils.data import DataLoader

from . import config as config_mod
from .train import stage_for


def run(stage, model, batches, bf16: bool, lr: float):
    opt = torch.optim.AdamW([p for p in model.parameters() if p.requires_grad], lr=lr)
    times, losses = [], []
    model.train()
    for b in batches:
        t0 = time.perf_counter()
        terms = stage.losses(stage.autocast_forward(model) if bf16 else model, b)
        loss = sum(terms.values())
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        times.append(time.perf_counter() - t0)
        losses.append(float(loss))
    half = losses[len(losses) // 2:]
    return statistics.median(times[1:]), sum(half) / len(half)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="dfgap.autocast_bench", description=__doc__.split("\n\n")[0])
    ap.add_argument("--stage", required=True, choices=["seg", "pose"])
    ap.add_argument("--config", default="gripper")
    ap.add_argument("--train", required=True)
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE")
    args = ap.parse_args(sys.argv[1:] if argv is None else argv)
    cfg = config_mod.preset(args.config)
    for o in args.set:
        config_mod.apply_override(cfg, o)
    torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    stage = stage_for(args.stage, cfg)
    data = stage.dataset(args.train, train=True)
    loader = DataLoader(data, batch_size=int(cfg["train"]["batch"]), shuffle=True, drop_last=True,
                        collate_fn=stage.collate, generator=torch.Generator().manual_seed(0))
    batches = []
    for b in loader:
        batches.append(b)
        if len(batches) == args.steps:
            break
    base = stage.build_model()
    results = {}
    for name, bf16 in (("float32", False), ("bf16 autocast", True)):
        model = copy.deepcopy(base)
        torch.manual_seed(1)
        results[name] = run(stage, model, batches, bf16, 5e-4)
        print(f"{args.stage} {name}: {results[name][0]:.3f} s/step (median of {args.steps - 1}), "
              f"mean loss of the last {args.steps - args.steps // 2} steps {results[name][1]:.4f}", flush=True)
    f, b = results["float32"][0], results["bf16 autocast"][0]
    print(f"{args.stage}: bf16 autocast takes {b / f:.2f}x the time of float32 per step")
    return 0


if __name__ == "__main__":
    sys.exit(main())
