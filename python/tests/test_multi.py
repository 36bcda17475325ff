"""dreamtown.MultiAgentEnv: several Python-driven cars in one street."""

import math

import numpy as np
import pytest

import dreamtown

ARGS = dict(town="Harbor", weather="ClearNoon", rig=None, route_length_m=(150, 400))


def test_three_cars_three_routes_three_rewards():
    env = dreamtown.MultiAgentEnv(agents=3, vehicles=6, walkers=6, privileged=True,
                                  expert="rrtconnect", **ARGS)
    obs, infos = env.reset(seed=4)
    assert env.agents == env.possible_agents == ["car_0", "car_1", "car_2"]
    starts = [obs[a]["ego"]["pose"][:2] for a in env.agents]
    for i in range(3):
        for j in range(i):
            assert np.hypot(*(starts[i] - starts[j])) >= 20.0
    lengths = {infos[a]["route_length_m"] for a in env.agents}
    assert len(lengths) == 3, "each car has its own route"
    # Each car's actors are everyone else, the other two Python cars included.
    assert all(obs[a]["actors"].shape[0] == 6 + 6 + 2 for a in env.agents)
    total = {a: 0.0 for a in env.agents}
    for _ in range(40):
        actions = {}
        for a in env.agents:
            c = obs[a]["expert"]["control"]
            actions[a] = {"throttle": c[0], "brake": c[1], "steer": c[2]}
        obs, rewards, terms, truncs, infos = env.step(actions)
        assert set(rewards) == set(obs) == set(infos)
        for a, r in rewards.items():
            total[a] += r
    assert all(infos[a]["route_completion"] > 0 for a in infos), infos
    assert len(set(round(v, 6) for v in total.values())) == 3


def test_one_car_is_env():
    a = dreamtown.MultiAgentEnv(agents=1, vehicles=4, walkers=4, privileged=True, **ARGS)
    b = dreamtown.Env(vehicles=4, walkers=4, privileged=True, **ARGS)
    oa, _ = a.reset(seed=9)
    ob, _ = b.reset(seed=9)
    for k in range(10):
        act = np.array([0.5, 0.05 * math.sin(k)], np.float32)
        oa, ra, *_ = a.step({"car_0": act})
        ob, rb, *_ = b.step(act)
        assert ra["car_0"] == rb
        assert oa["car_0"]["ego"]["pose"].tobytes() == ob["ego"]["pose"].tobytes()
        assert oa["car_0"]["bev"]["label"].tobytes() == ob["bev"]["label"].tobytes()


def test_a_collision_between_two_python_cars_is_reported_to_both():
    # Route seed 140 starts car_2 59 m behind car_1 in its lane (no traffic).
    env = dreamtown.MultiAgentEnv(agents=3, vehicles=0, walkers=0, **ARGS)
    obs, _ = env.reset(seed=140)
    stop = np.array([-1.0, 0.0], np.float32)

    def toward(me, other):
        ang = math.atan2(other[1] - me[1], other[0] - me[0]) - me[3]
        ang = (ang + math.pi) % (2 * math.pi) - math.pi
        return np.array([0.6, float(np.clip(2 * ang, -1, 1))], np.float32)

    for _ in range(300):
        p = {a: obs[a]["ego"]["pose"] for a in obs}
        obs, _, _, _, infos = env.step({"car_0": stop, "car_1": stop,
                                        "car_2": toward(p["car_2"], p["car_1"])})
        hit = {a: [i["type"] for i in infos[a]["infractions"]] for a in infos}
        if any(hit.values()):
            break
    assert hit["car_1"] == ["collision_vehicle"] and hit["car_2"] == ["collision_vehicle"]
    assert hit["car_0"] == []
    assert infos["car_1"]["infraction_penalty"] < 1 and infos["car_2"]["infraction_penalty"] < 1


def test_finished_cars_leave_and_bad_actions_are_value_errors():
    env = dreamtown.MultiAgentEnv(agents=2, vehicles=0, walkers=0, max_seconds=1.0, **ARGS)
    obs, _ = env.reset(seed=1)
    with pytest.raises(ValueError, match="none given for"):
        env.step({"car_0": np.zeros(2, np.float32)})
    with pytest.raises(ValueError, match="unknown agents"):
        env.step({"car_0": np.zeros(2), "car_1": np.zeros(2), "car_9": np.zeros(2)})
    with pytest.raises(ValueError, match="action"):
        env.step({"car_0": np.zeros(3), "car_1": np.zeros(2)})
    steps = 0
    while env.agents:
        _, _, terms, truncs, infos = env.step({a: np.zeros(2, np.float32) for a in env.agents})
        steps += 1
    assert steps == 10 and all(truncs.values()) and infos["car_0"]["end_reason"] == "tick limit"
    with pytest.raises(ValueError, match="agents: give 1 to 64"):
        dreamtown.MultiAgentEnv(agents=0, **ARGS)
