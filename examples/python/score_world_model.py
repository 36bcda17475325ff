"""Scores a trained world_model.Predictor against the simulator's branches
(dreamtown.evaluate_world_model: `dreamtown imagine`'s figures).

    PYTHONPATH=build/python /usr/bin/python3 examples/python/score_world_model.py \\
        --model world_model.pt --suite test-short --out im/

It has no policy of its own, so no `own` branch; the expert drives.
"""

import argparse
import json

import dreamtown
from world_model import ConvWorldModel


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--model", required=True)
    ap.add_argument("--suite", default="test-short")
    ap.add_argument("--branches", default="expert,brake,keep,left,right")
    ap.add_argument("--horizon", type=int, default=10)
    ap.add_argument("--every", type=float, default=4.0)
    ap.add_argument("--out", default=None)
    args = ap.parse_args(argv)
    r = dreamtown.evaluate_world_model(ConvWorldModel(args.model), suite=args.suite,
                                       branches=args.branches, horizon=args.horizon,
                                       every=args.every, out=args.out, name="conv")
    a = r["agents"][0]
    print(f"{a['forks']} forks; action sensitivity {a['action_sensitivity']['mean']:.3f}")
    for b, v in a["branches"].items():
        road = v["iou"]["road"][-1]["mean"] if v["iou"]["road"] else float("nan")
        print(f"  {b:7s} road IoU at the last step {road:.3f}")
    print(json.dumps(r))


if __name__ == "__main__":
    main()
