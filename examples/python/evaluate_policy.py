"""Scores the trained policy beside the expert and a constant agent.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/evaluate_policy.py \\
        --model policy.pt --suite test-short --out ev/

dreamtown.evaluate is `dreamtown eval`: the same episodes for every agent,
the same scoring, and it returns eval --json's summary.
"""

import argparse
import json

import dreamtown
from policy_agent import PolicyAgent
from simple_agents import Constant


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--model", default="policy.pt")
    ap.add_argument("--suite", default="test-short")
    ap.add_argument("--repetitions", type=int, default=1)
    ap.add_argument("--out", default=None)
    args = ap.parse_args(argv)
    summary = dreamtown.evaluate({"policy": PolicyAgent(args.model), "constant": Constant(),
                                  "expert": "expert:rrtconnect"},
                                 suite=args.suite, repetitions=args.repetitions, out=args.out)
    for a in summary["agents"]:
        print(f"{a['agent']:10s} driving score {a['driving_score']['mean']:5.1f}  "
              f"route completion {a['route_completion']['mean']:5.1f}  "
              f"infraction penalty {a['infraction_penalty']['mean']:5.3f}  "
              f"({a['episodes']} episodes, {a['km_driven']:.2f} km)")
    print(json.dumps(summary))


if __name__ == "__main__":
    main()
