"""dreamtown.VectorEnv: N episodes on worker threads, as N separate Envs."""

import numpy as np
import pytest

import dreamtown
from dreamtown.vector import VectorEnv

SMALL = dict(town="Harbor", weather="ClearNoon", vehicles=6, walkers=6,
             route_length_m=(300, 800), max_seconds=2.0)


def leaves(obs, prefix=""):
    """(key, array) of every array of a nested observation (tuples of arrays too)."""
    for k, v in obs.items():
        if isinstance(v, dict):
            yield from leaves(v, prefix + k + "/")
        else:
            yield prefix + k, v


def row(obs, i):
    """Environment i's observation out of a batched one."""
    return {k: row(v, i) if isinstance(v, dict) else v[i] for k, v in obs.items()}


def assert_same_obs(a, b, what):
    la, lb = dict(leaves(a)), dict(leaves(b))
    assert la.keys() == lb.keys(), what
    for k in la:
        assert la[k].dtype == lb[k].dtype and la[k].shape == lb[k].shape, f"{what}: {k}"
        assert la[k].tobytes() == lb[k].tobytes(), f"{what}: {k} differs"


def test_the_same_episodes_as_separate_envs_frame_for_frame():
    n = 3
    kw = dict(SMALL, rig="front", privileged=True, expert="rrtconnect")
    vec = VectorEnv(num_envs=n, threads=2, **kw)
    envs = [dreamtown.Env(**kw) for _ in range(n)]
    obs, infos = vec.reset(seed=7)
    singles = [e.reset(seed=7 + i) for i, e in enumerate(envs)]
    assert list(infos["route_seed"]) == [7, 8, 9]
    for i in range(n):
        assert_same_obs(row(obs, i), singles[i][0], f"reset, env {i}")
    ended = [False] * n
    autoresets = 0
    # max_seconds 2: every episode is truncated at tick 20 and autoreset on
    # the next step, into route seed 7 + i + n.
    for t in range(26):
        actions = np.asarray(obs["expert"]["action"])
        obs, rewards, terms, truncs, infos = vec.step(actions)
        for i, e in enumerate(envs):
            if ended[i]:
                o, info = e.reset(seed=7 + i + n)
                r, te, tr = 0.0, False, False
                assert infos["_route_seed"][i] and infos["route_seed"][i] == 7 + i + n
                autoresets += 1
            else:
                o, r, te, tr, info = e.step(actions[i])
                assert not infos.get("_route_seed", np.zeros(n, bool))[i]
            assert_same_obs(row(obs, i), o, f"step {t}, env {i}")
            assert (rewards[i], terms[i], truncs[i]) == (r, te, tr), f"step {t}, env {i}"
            assert infos["_previous_bev_flow"][i] == ("previous_bev_flow" in info)
            if "previous_bev_flow" in info:
                assert (infos["previous_bev_flow"][i].tobytes()
                        == info["previous_bev_flow"].tobytes()), f"step {t}, env {i}: flow"
            assert infos["tick"][i] == info["tick"]
            assert infos["driving_score"][i] == info["driving_score"]
            ended[i] = te or tr
    assert autoresets == n
    frames = vec.render()
    assert len(frames) == n and frames[0].shape == (320, 832, 3)
    vec.close()


def test_the_worker_count_does_not_change_the_episodes():
    kw = dict(SMALL, rig="front")
    runs = []
    for threads in (1, 3):
        vec = VectorEnv(num_envs=3, threads=threads, **kw)
        assert vec.threads == threads
        obs, _ = vec.reset(seed=3)
        for _ in range(5):
            obs, *_ = vec.step(np.tile(np.float32([0.6, 0.1]), (3, 1)))
        runs.append(obs)
        vec.close()
    assert_same_obs(runs[0], runs[1], "1 thread against 3")


def test_spaces_and_observations_agree():
    n = 2
    vec = VectorEnv(num_envs=n, rig=None, privileged=True, **SMALL)
    assert vec.action_space.shape == (n, 2) and vec.action_space.dtype == np.float32
    assert vec.single_action_space.shape == (2,)
    obs, _ = vec.reset(seed=0)
    assert vec.observation_space.contains(obs)
    assert vec.single_observation_space.contains(row(obs, 0))
    assert isinstance(obs["actors"], tuple) and len(obs["actors"]) == n
    assert obs["bev"]["label"].shape == (n, 192, 192)
    for _ in range(3):
        obs, rewards, terms, truncs, _ = vec.step(vec.action_space.sample())
        assert vec.observation_space.contains(obs)
        assert rewards.shape == (n,) and rewards.dtype == np.float64
        assert terms.dtype == bool and truncs.shape == (n,)
    vec.close()


def test_seeds_without_a_seed_never_repeat_a_route():
    vec = VectorEnv(num_envs=2, rig=None, route_seed=10, **SMALL)
    _, infos = vec.reset()
    assert list(infos["route_seed"]) == [10, 11]
    _, infos = vec.reset()
    assert list(infos["route_seed"]) == [12, 13]
    _, infos = vec.reset(seed=[5, 9])
    assert list(infos["route_seed"]) == [5, 9]
    vec.close()


def test_disabled_autoreset_resets_only_what_the_mask_names():
    vec = VectorEnv(num_envs=2, rig=None, autoreset_mode="disabled", **SMALL)
    vec.reset(seed=0)
    ended = np.zeros(2, bool)
    while not ended.all():
        _, _, terms, truncs, _ = vec.step(np.zeros((2, 2), np.float32))
        ended |= terms | truncs
    with pytest.raises(RuntimeError, match="have ended"):
        vec.step(np.zeros((2, 2), np.float32))
    _, infos = vec.reset(options={"reset_mask": np.array([True, False])})
    assert list(infos["_route_seed"]) == [True, False] and infos["route_seed"][0] == 2
    vec.close()


def test_bad_input_is_a_value_error_naming_it():
    with pytest.raises(ValueError, match="num_envs"):
        VectorEnv(num_envs=0, rig=None, **SMALL)
    with pytest.raises(ValueError, match="town"):
        VectorEnv(num_envs=2, town="Atlantis", rig=None)
    with pytest.raises(ValueError, match="autoreset_mode"):
        VectorEnv(num_envs=2, rig=None, autoreset_mode="sometimes", **SMALL)
    vec = VectorEnv(num_envs=2, rig=None, **SMALL)
    with pytest.raises(RuntimeError, match="reset"):
        vec.step(np.zeros((2, 2), np.float32))
    vec.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(2, 2\)"):
        vec.step(np.zeros(2, np.float32))
    with pytest.raises(ValueError, match=r"actions\[1\].*finite"):
        vec.step(np.array([[0, 0], [np.nan, 0]], np.float32))
    with pytest.raises(ValueError, match="unknown keys"):
        vec.reset(options={"route": 1})
    with pytest.raises(ValueError, match="reset_mask"):
        vec.reset(options={"reset_mask": [1, 0]})
    vec.step(np.zeros((2, 2), np.float32))  # still usable after the errors
    vec.close()
    vec.close()
    with pytest.raises(RuntimeError, match="closed"):
        vec.reset()


def test_infos_are_arrays_with_masks():
    vec = VectorEnv(num_envs=2, rig=None, privileged=True, autoreset_mode="disabled", **SMALL)
    _, infos = vec.reset(seed=4)
    assert infos["tick"].dtype == np.int64 and infos["tick"].tolist() == [0, 0]
    assert infos["_tick"].tolist() == [True, True]
    assert infos["route_seed"].tolist() == [4, 5] and infos["_route_seed"].all()
    assert infos["end_reason"].dtype == object and infos["end_reason"].tolist() == [None, None]
    assert infos["route_length_m"].dtype == np.float64 and (infos["route_length_m"] > 0).all()
    assert not infos["_previous_bev_flow"].any(), "a reset has no previous flow"
    _, _, _, _, infos = vec.step(np.zeros((2, 2), np.float32))
    assert infos["tick"].tolist() == [1, 1] and "route_seed" not in infos
    assert infos["previous_bev_flow"].shape == (2, 192, 192, 2) and infos["_previous_bev_flow"].all()
    assert infos["infractions"].dtype == object
    assert all(isinstance(x, list) for x in infos["infractions"])
    _, infos = vec.reset(options={"reset_mask": np.array([False, True])})
    assert infos["_tick"].tolist() == [False, True] and infos["tick"][1] == 0
    assert infos["_route_seed"].tolist() == [False, True] and infos["route_seed"][1] == 7
    vec.close()
