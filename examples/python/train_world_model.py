"""Trains world_model.Predictor on a collected dataset: from each window's
first BEV label and the actions the car drove with, the labels after it.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/train_world_model.py \\
        --data data/expert --steps 500 --out world_model.pt
"""

import argparse
import json
import os
import time

import torch
import torch.nn.functional as F

import dreamtown
from world_model import Predictor, planes


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--data", required=True, nargs="+", help="dataset directories")
    ap.add_argument("--steps", type=int, default=500)
    ap.add_argument("--horizon", type=int, default=4, help="steps rolled out in training")
    ap.add_argument("--batch-size", type=int, default=8)
    ap.add_argument("--width", type=int, default=32)
    ap.add_argument("--lr", type=float, default=2e-3)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=os.cpu_count())
    ap.add_argument("--out", default="world_model.pt")
    args = ap.parse_args(argv)
    torch.manual_seed(args.seed)
    torch.set_num_threads(max(1, args.threads))
    data = dreamtown.data.TorchSequences(args.data, sequence_length=args.horizon + 1,
                                         batch_size=args.batch_size, seed=args.seed,
                                         fields=["bev/label", "ego/applied_action"],
                                         batches=args.steps)
    loader = torch.utils.data.DataLoader(data, batch_size=None, num_workers=0)
    model = Predictor(args.width)
    opt = torch.optim.AdamW(model.parameters(), lr=args.lr)
    t0, log = time.time(), []
    for step, b in enumerate(loader, 1):
        truth = planes(b["bev"]["label"])                # (B, T+1, 8, G, G)
        actions = b["ego"]["applied_action"][:, :-1]     # what moved the car to each next frame
        pred = model.roll(truth[:, 0], actions)          # its own predictions fed back
        loss = F.binary_cross_entropy(pred.clamp(1e-4, 1 - 1e-4), truth[:, 1:])
        opt.zero_grad()
        loss.backward()
        opt.step()
        if step % 25 == 0 or step == args.steps:
            log.append({"step": step, "loss": loss.item()})
            print(f"step {step}/{args.steps}: loss {loss.item():.4f}, "
                  f"{step * args.batch_size / (time.time() - t0):.1f} windows/s", flush=True)
    tmp = args.out + ".partial"
    torch.save({"model": model.state_dict(), "args": vars(args), "log": log}, tmp)
    os.replace(tmp, args.out)
    print(json.dumps({"out": args.out, "steps": args.steps,
                      "final_loss": log[-1]["loss"] if log else None}))


if __name__ == "__main__":
    main()
