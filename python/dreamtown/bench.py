"""``dreamtown bench python``: how fast an episode steps from Python.

The same episode (town, weather, route seed, traffic; the expert's control
fed back from each observation) is stepped through ``Env`` in a Python loop
and through the C++ side of the same Env in a C++ loop that builds the same
observations, in one run, interleaved, with the front rig and without
sensors (privileged only). The ratios are Python's steps/s over C++'s.

    PYTHONPATH=build/python /usr/bin/python3 -m dreamtown.bench [--json FILE]
"""

import argparse
import json
import os
import statistics
import sys
import time

from .env import Env


def _python_rate(env, seed, steps):
    obs, _ = env.reset(seed=seed)
    t0 = time.perf_counter()
    for _ in range(steps):
        c = obs["expert"]["control"]
        obs, _, term, trunc, _ = env.step(
            {"throttle": c[0], "brake": c[1], "steer": c[2]})
        if term or trunc:
            obs, _ = env.reset()
    return steps / (time.perf_counter() - t0)


def _cpp_rate(env, seed, steps):
    env.reset(seed=seed)
    t0 = time.perf_counter()
    env._core.drive_expert(steps)
    return steps / (time.perf_counter() - t0)


def measure(rig, privileged, args):
    env = Env(town=args.town, weather=args.weather, rig=rig,
              route_length_m=(500, 1500), vehicles=args.vehicles,
              walkers=args.walkers, parked_per_km=0, privileged=privileged,
              expert=args.planner)
    _python_rate(env, args.seed, min(20, args.steps))  # warm-up: town, renderer, caches
    py, cpp = [], []
    for _ in range(args.repetitions):
        py.append(_python_rate(env, args.seed, args.steps))
        cpp.append(_cpp_rate(env, args.seed, args.steps))
    env.close()
    p, c = statistics.median(py), statistics.median(cpp)
    return p, c, py, cpp


def main(argv=None):
    ap = argparse.ArgumentParser(prog="dreamtown bench python", description=__doc__.split("\n")[0])
    ap.add_argument("--town", default="Harbor")
    ap.add_argument("--weather", default="ClearNoon")
    ap.add_argument("--rig", default="front")
    ap.add_argument("--planner", default="rrtconnect")
    ap.add_argument("--vehicles", type=int, default=20)
    ap.add_argument("--walkers", type=int, default=20)
    ap.add_argument("--steps", type=int, default=200, help="steps per measurement")
    ap.add_argument("--repetitions", type=int, default=3,
                    help="interleaved measurements of each loop (the median is reported)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", help="write the figures to FILE")
    args = ap.parse_args(argv)
    if args.steps < 1 or args.repetitions < 1:
        ap.error("--steps and --repetitions must be >= 1")
    try:
        p, c, py, cpp = measure(args.rig, False, args)
        pn, cn, pyn, cppn = measure(None, True, args)
    except ValueError as e:
        print(f"dreamtown bench python: {e}", file=sys.stderr)
        return 2
    out = {"town": args.town, "weather": args.weather, "rig": args.rig,
           "steps": args.steps, "repetitions": args.repetitions,
           "python_steps_per_s": p, "cpp_steps_per_s": c, "ratio": p / c,
           "python_steps_per_s_no_sensors": pn, "cpp_steps_per_s_no_sensors": cn,
           "ratio_no_sensors": pn / cn,
           "runs": {"python": py, "cpp": cpp, "python_no_sensors": pyn,
                    "cpp_no_sensors": cppn}}
    print(f"{args.rig} rig: Python {p:.1f} steps/s, C++ {c:.1f} steps/s, ratio {p / c:.3f}")
    print(f"no sensors (privileged): Python {pn:.1f} steps/s, C++ {cn:.1f} steps/s, "
          f"ratio {pn / cn:.3f}")
    if args.json:
        tmp = args.json + ".partial"
        with open(tmp, "w") as f:
            json.dump(out, f, indent=2)
        os.replace(tmp, args.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())
