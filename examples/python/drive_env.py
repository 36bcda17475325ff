"""Drives dreamtown.Env with the privileged expert's labels for one route.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/drive_env.py

Prints what a gymnasium user sees: the observation's keys, the reward and
the leaderboard's figures at the end.
"""

import dreamtown


def keys(tree, prefix=""):
    for k, v in tree.items():
        if isinstance(v, dict):
            yield from keys(v, prefix + k + "/")
        else:
            yield f"{prefix}{k} {v.dtype} {tuple(v.shape)}"


def main():
    with dreamtown.Env(town="Harbor", weather="ClearNoon", rig="front",
                       route_length_m=(200, 400), vehicles=10, walkers=10,
                       privileged=True, expert="rrtconnect") as env:
        obs, info = env.reset(seed=0)
        print("\n".join(keys(obs)))
        total, done = 0.0, False
        while not done:
            c = obs["expert"]["control"]
            obs, reward, terminated, truncated, info = env.step(
                {"throttle": c[0], "brake": c[1], "steer": c[2]})
            total += reward
            done = terminated or truncated
        print(f"{info['tick']} steps, reward {total:.1f}, driving score "
              f"{info['driving_score']:.1f}, route completion {info['route_completion']:.1f} %, "
              f"end: {info['end_reason']}")


if __name__ == "__main__":
    main()
