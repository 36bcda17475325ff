"""Trains policy.Policy by behaviour cloning on a collected dataset.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/train_policy.py \\
        --data data/expert --steps 2000 --out policy.pt

The batches come from dreamtown.data.TorchSequences: the trainer's own
windows (single frames here), order and cleaning, read ahead by its C++
threads. Deterministic for a seed on one machine.
"""

import argparse
import json
import os
import time

import torch
import torch.nn.functional as F

import dreamtown
from policy import Policy, preprocess

FIELDS = ["cameras/front/rgb", "route_map", "ego/speed", "expert/action"]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--data", required=True, nargs="+", help="dataset directories")
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--batch-size", type=int, default=32)
    ap.add_argument("--lr", type=float, default=1e-3)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=os.cpu_count(),
                    help="torch threads (Debian's torch starts with one)")
    ap.add_argument("--out", default="policy.pt")
    args = ap.parse_args(argv)
    torch.manual_seed(args.seed)
    torch.set_num_threads(max(1, args.threads))
    data = dreamtown.data.TorchSequences(args.data, sequence_length=1,
                                         batch_size=args.batch_size, seed=args.seed,
                                         fields=FIELDS, batches=args.steps)
    loader = torch.utils.data.DataLoader(data, batch_size=None, num_workers=0)
    model = Policy()
    opt = torch.optim.AdamW(model.parameters(), lr=args.lr, weight_decay=1e-4)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, T_max=max(1, args.steps))
    t0, log = time.time(), []
    for step, b in enumerate(loader, 1):
        image, route, speed = preprocess(b["cameras"]["front"]["rgb"][:, 0],
                                         b["route_map"][:, 0], b["ego"]["speed"][:, 0])
        target = b["expert"]["action"][:, 0]
        pred = model(image, route, speed)
        # Steering errors cost twice: the car leaves its lane on them.
        loss = F.l1_loss(pred[:, 0], target[:, 0]) + 2 * F.l1_loss(pred[:, 1], target[:, 1])
        opt.zero_grad()
        loss.backward()
        opt.step()
        sched.step()
        if step % 50 == 0 or step == args.steps:
            rate = step * args.batch_size / (time.time() - t0)
            log.append({"step": step, "loss": loss.item(), "samples_per_s": rate})
            print(f"step {step}/{args.steps}: loss {loss.item():.4f}, {rate:.0f} samples/s",
                  flush=True)
    tmp = args.out + ".partial"
    torch.save({"model": model.state_dict(), "args": vars(args), "log": log}, tmp)
    os.replace(tmp, args.out)
    print(json.dumps({"out": args.out, "steps": args.steps,
                      "final_loss": log[-1]["loss"] if log else None}))


if __name__ == "__main__":
    main()
