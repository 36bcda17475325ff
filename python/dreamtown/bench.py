"""``dreamtown bench python``: how fast an episode steps from Python.

The same episode (town, weather, route seed, traffic; the expert's control
fed back from each observation) is stepped through ``Env`` in a Python loop
and through the C++ side of the same Env in a C++ loop that builds the same
observations, in one run, interleaved, with the front rig and without
sensors (privileged only). The ratios are Python's steps/s over C++'s.

With ``--vector N``: ``VectorEnv(N)`` against one ``Env``'s rate: N Envs
stepped one after another, each on its own (the same N episodes, the
expert's controls fed back), interleaved, with the front rig and without
sensors. The ratio is VectorEnv's steps/s (all environments' steps) over the
Envs' on the same ticks, the median of the repetitions' (with their range).
Beside it: the machine's own ceiling, the same ratio for one Env per process
with as many processes as cores, all at once against one at a time (cores
that share their resources, as a VM's may, give less than their number); the
cores each loop kept busy (process CPU time over wall time); the memory each
environment adds; and the N Envs stepped in turn, one step each per batch as
gymnasium's SyncVectorEnv steps them, with VectorEnv's ratio over that.

    PYTHONPATH=build/python /usr/bin/python3 -m dreamtown.bench [--vector N] [--json FILE]
"""

import argparse
import json
import multiprocessing
import os
import statistics
import sys
import time

from .env import Env
from .vector import VectorEnv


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


def _rss_mb():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2 ** 20


def _timed(loop, steps):
    """(steps/s, cores busy) of ``loop()`` making ``steps`` environment steps."""
    t0, c0 = time.perf_counter(), time.process_time()
    loop()
    wall = time.perf_counter() - t0
    return steps / wall, (time.process_time() - c0) / wall


def _process_env(conn, kw, seed):
    """A child process's Env: steps it as told (a step count), answers steps/s."""
    env = Env(**kw)
    obs, _ = env.reset(seed=seed)
    for _ in range(5):
        obs = env.step(obs["expert"]["action"])[0]
    conn.send("ready")
    while (steps := conn.recv()) is not None:
        t0 = time.perf_counter()
        for _ in range(steps):
            obs, _, term, trunc, _ = env.step(obs["expert"]["action"])
            if term or trunc:
                obs, _ = env.reset()
        conn.send(steps / (time.perf_counter() - t0))
    env.close()


class ProcessPair:
    """The machine's own ceiling for k environments at once: k processes,
    each stepping one Env, timed one at a time and all together (k = the
    cores, at most N). Nothing is shared but the machine."""

    def __init__(self, kw, seed, k):
        ctx = multiprocessing.get_context("spawn")
        self.conns, self.procs = [], []
        for i in range(k):
            parent, child = ctx.Pipe()
            p = ctx.Process(target=_process_env, args=(child, kw, seed + i), daemon=True)
            p.start()
            self.conns.append(parent)
            self.procs.append(p)
        for c in self.conns:
            c.recv()

    def ratio(self, steps):
        """All together's steps/s over one at a time's (total steps over total time)."""
        alone = 0.0
        for c in self.conns:
            c.send(steps)
            alone += steps / c.recv()
        for c in self.conns:
            c.send(steps)
        together = max(steps / c.recv() for c in self.conns)
        return alone / together

    def close(self):
        for c, p in zip(self.conns, self.procs):
            c.send(None)
            p.join()


def measure_vector(rig, privileged, n, args):
    kw = dict(town=args.town, weather=args.weather, rig=rig, route_length_m=(500, 1500),
              vehicles=args.vehicles, walkers=args.walkers, parked_per_km=0,
              privileged=privileged, expert=args.planner)
    m0 = _rss_mb()
    vec = VectorEnv(num_envs=n, threads=args.threads, **kw)
    obs, _ = vec.reset(seed=args.seed)
    for _ in range(5):  # the towns' renderers on every worker, the caches
        obs, *_ = vec.step(obs["expert"]["action"])
    m1 = _rss_mb()
    envs = [Env(**kw) for _ in range(n)]
    singles = [e.reset(seed=args.seed + i)[0] for i, e in enumerate(envs)]
    for _ in range(5):
        singles = [e.step(o["expert"]["action"])[0] for e, o in zip(envs, singles)]
    m2 = _rss_mb()

    def run_vector():
        nonlocal obs
        for _ in range(args.steps):
            obs, *_ = vec.step(obs["expert"]["action"])

    def run_envs():  # each Env on its own, one after another: one Env's rate
        for k, e in enumerate(envs):
            for _ in range(args.steps):
                o, _, term, trunc, _ = e.step(singles[k]["expert"]["action"])
                singles[k] = e.reset()[0] if term or trunc else o

    def run_in_turn():  # one step each per batch, as gymnasium's SyncVectorEnv
        for _ in range(args.steps):
            for k, e in enumerate(envs):
                o, _, term, trunc, _ = e.step(singles[k]["expert"]["action"])
                singles[k] = e.reset()[0] if term or trunc else o

    pair = ProcessPair(kw, args.seed, min(n, os.cpu_count() or 1))
    v, s, turn, ceiling = [], [], [], []
    for _ in range(args.repetitions):  # interleaved
        s.append(_timed(run_envs, n * args.steps))
        v.append(_timed(run_vector, n * args.steps))
        turn.append(_timed(run_in_turn, n * args.steps))
        ceiling.append(pair.ratio(args.steps))
    pair.close()
    threads = vec.threads
    vec.close()
    for e in envs:
        e.close()
    ratios = [a[0] / b[0] for a, b in zip(v, s)]
    turn_ratios = [a[0] / b[0] for a, b in zip(v, turn)]
    return {"num_envs": n, "threads": threads,
            "vector_steps_per_s": statistics.median(r for r, _ in v),
            "envs_steps_per_s": statistics.median(r for r, _ in s),
            "ratio": statistics.median(ratios), "ratio_min": min(ratios),
            "ratio_max": max(ratios), "in_turn_steps_per_s": statistics.median(r for r, _ in turn),
            "ratio_in_turn": statistics.median(turn_ratios), "processes": len(pair.procs),
            "process_ratio": statistics.median(ceiling),
            "vector_cores_busy": statistics.median(c for _, c in v),
            "envs_cores_busy": statistics.median(c for _, c in s),
            "vector_mb_per_env": (m1 - m0) / n, "env_mb_per_env": (m2 - m1) / n,
            "runs": {"vector": [r for r, _ in v], "envs": [r for r, _ in s], "ratios": ratios,
                     "in_turn": [r for r, _ in turn], "ratios_in_turn": turn_ratios,
                     "process_ratios": ceiling}}


def main_vector(args):
    out = {"town": args.town, "weather": args.weather, "rig": args.rig, "steps": args.steps,
           "repetitions": args.repetitions}
    for key, rig, privileged in (("rig", args.rig, False), ("no_sensors", None, True)):
        r = measure_vector(rig, privileged, args.vector, args)
        out[key] = r
        what = f"{args.rig} rig" if rig else "no sensors (privileged)"
        print(f"{what}: VectorEnv({args.vector}) {r['vector_steps_per_s']:.1f} steps/s on "
              f"{r['threads']} threads ({r['vector_cores_busy']:.2f} cores busy), "
              f"{args.vector} x Env {r['envs_steps_per_s']:.1f} steps/s "
              f"({r['envs_cores_busy']:.2f} cores busy), ratio {r['ratio']:.2f} "
              f"[{r['ratio_min']:.2f}, {r['ratio_max']:.2f}] (the machine's, "
              f"{r['processes']} processes at once: {r['process_ratio']:.2f}); "
              f"{args.vector} Envs in turn {r['in_turn_steps_per_s']:.1f} steps/s "
              f"(ratio {r['ratio_in_turn']:.2f}); "
              f"memory per env {r['vector_mb_per_env']:.0f} MB (VectorEnv), "
              f"{r['env_mb_per_env']:.0f} MB (Env)")
    return out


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
    ap.add_argument("--vector", type=int, default=0, metavar="N",
                    help="VectorEnv(N) against N x Env instead")
    ap.add_argument("--threads", type=int, default=None,
                    help="VectorEnv's worker threads (default: one per core)")
    ap.add_argument("--json", help="write the figures to FILE")
    args = ap.parse_args(argv)
    if args.steps < 1 or args.repetitions < 1:
        ap.error("--steps and --repetitions must be >= 1")
    if args.vector < 0 or (args.threads is not None and args.threads < 1):
        ap.error("--vector and --threads must be >= 1")
    if args.vector:
        try:
            out = main_vector(args)
        except ValueError as e:
            print(f"dreamtown bench python: {e}", file=sys.stderr)
            return 2
        write_json(args.json, out)
        return 0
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
    write_json(args.json, out)
    return 0


def write_json(path, out):
    if path:
        tmp = path + ".partial"
        with open(tmp, "w") as f:
            json.dump(out, f, indent=2)
        os.replace(tmp, path)


if __name__ == "__main__":
    sys.exit(main())
