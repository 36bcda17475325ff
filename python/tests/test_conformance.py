"""The rules gymnasium's env checker and PettingZoo's parallel API test hold
environments to, checked here on Env, MultiAgentEnv and their spaces (neither
package is needed), and dreamtown.register() against a stand-in registry."""

import importlib
import importlib.util
import sys
import types

import numpy as np
import pytest

import dreamtown
from dreamtown import registration, spaces
from conftest import arrays

SMALL = dict(town="Harbor", weather="ClearNoon", route_length_m=(150, 300),
             vehicles=5, walkers=5, parked_per_km=0, max_seconds=2.0)
FULL = dict(SMALL, rig="front", privileged=True, expert="rrtconnect")
BARE = dict(SMALL, rig=None)
MULTI = dict(SMALL, agents=2, rig=None, route_length_m=(150, 200), max_seconds=50.0,
             expert="rrtconnect")
ENV_IDS = ["dreamtown/Env-v0", "dreamtown/VectorEnv-v0"]


# helpers -----------------------------------------------------------------

def is_dict_space(space):
    return isinstance(getattr(space, "spaces", None), dict)


def is_sequence(space):
    return hasattr(space, "feature_space")


def leaf_spaces(space, prefix=""):
    """Every leaf space of a nested Dict space, by its '/' path, in order."""
    out = {}
    for key, sub in space.spaces.items():
        if is_dict_space(sub):
            out.update(leaf_spaces(sub, prefix + key + "/"))
        else:
            out[prefix + key] = sub
    return out


def within(value, box):
    """Every element of ``value`` in [box.low, box.high] (NaN is not)."""
    return bool(np.all((value >= box.low) & (value <= box.high)))


def check_in_space(space, obs):
    """The observation lies in the space, leaf by leaf (the failure names the
    field) and as a whole, with the space's key order."""
    leaves, values = leaf_spaces(space), arrays(obs)
    assert list(values) == list(leaves)
    for name, value in values.items():
        leaf = leaves[name]
        assert isinstance(value, np.ndarray), f"{name}: a {type(value).__name__}"
        box = leaf.feature_space if is_sequence(leaf) else leaf
        shape = value.shape[1:] if is_sequence(leaf) else value.shape
        assert value.dtype == box.dtype, f"{name}: {value.dtype}, space {box.dtype}"
        assert shape == box.shape, f"{name}: {value.shape}, space {box.shape}"
        assert within(value, box), f"{name}: out of the space's bounds"
        assert leaf.contains(value), f"{name}: not in its space"
    assert space.contains(obs)


def same_data(a, b):
    """Equal nested dicts/lists of arrays and scalars, arrays byte for byte."""
    if isinstance(a, dict):
        return (isinstance(b, dict) and list(a) == list(b)
                and all(same_data(a[k], b[k]) for k in a))
    if isinstance(a, (list, tuple)):
        return (type(a) is type(b) and len(a) == len(b)
                and all(same_data(x, y) for x, y in zip(a, b)))
    if isinstance(a, np.ndarray):
        return (isinstance(b, np.ndarray) and a.dtype == b.dtype
                and a.shape == b.shape and a.tobytes() == b.tobytes())
    return type(a) is type(b) and a == b


def check_step_types(reward, terminated, truncated, info):
    assert isinstance(reward, (float, np.floating)) and np.isfinite(reward)
    assert isinstance(terminated, (bool, np.bool_))
    assert isinstance(truncated, (bool, np.bool_))
    assert isinstance(info, dict)


def check_action_space(space):
    assert space.dtype == np.float32 and space.shape == (2,)
    assert np.array_equal(space.low, [-1, -1]) and np.array_equal(space.high, [1, 1])
    space.seed(0)
    for _ in range(20):
        a = space.sample()
        assert a.dtype == np.float32 and a.shape == (2,) and space.contains(a)
    assert not space.contains(np.array([1.5, 0.0], np.float32))


def expert_action(obs):
    throttle, brake, steer = obs["expert"]["control"]
    return {"throttle": throttle, "brake": brake, "steer": steer}


WEAVE = [np.array([0.6, 0.3 * np.sin(k)], np.float32) for k in range(4)]


# Env: spaces -------------------------------------------------------------

@pytest.mark.parametrize("kwargs", [BARE, FULL], ids=["bare", "full"])
def test_spaces_exist_at_construction_and_match_the_fields(kwargs):
    with dreamtown.Env(**kwargs) as env:
        check_action_space(env.action_space)
        fields = env._core.observation_fields
        leaves = leaf_spaces(env.observation_space)
        assert list(leaves) == [f[0] for f in fields]
        for name, dtype, shape, rows_vary in fields:
            leaf = leaves[name]
            assert is_sequence(leaf) == rows_vary, name
            box = leaf.feature_space if rows_vary else leaf
            expected_shape = tuple(shape)[1:] if rows_vary else tuple(shape)
            assert box.dtype == dtype and box.shape == expected_shape, name
            lo, hi = ((np.iinfo(dtype).min, np.iinfo(dtype).max)
                      if np.dtype(dtype).kind in "ui" else (-np.inf, np.inf))
            assert np.all(box.low == lo) and np.all(box.high == hi), name
            if rows_vary:
                assert leaf.stack, name
        obs, _ = env.reset(seed=2)
        assert list(arrays(obs)) == list(leaves)
    if kwargs is FULL:
        assert {"cameras/front/rgb", "bev/label", "lights", "expert/control"} <= set(leaves)
        assert is_sequence(leaves["actors"])
        assert leaves["actors"].feature_space.shape == (11,)


@pytest.mark.parametrize("kwargs", [BARE, FULL], ids=["bare", "full"])
def test_observations_lie_in_the_space_at_reset_and_every_step(kwargs):
    with dreamtown.Env(**kwargs) as env:
        space = env.observation_space
        obs, info = env.reset(seed=3)
        assert isinstance(info, dict) and info["tick"] == 0
        check_in_space(space, obs)
        steps, done = 0, False
        while not done:
            obs, reward, terminated, truncated, info = env.step(WEAVE[steps % 4])
            check_step_types(reward, terminated, truncated, info)
            check_in_space(space, obs)
            steps += 1
            done = terminated or truncated
        assert env.observation_space is space
        assert truncated and steps == env.max_ticks == 20
        assert info["end_reason"] is not None


# Env: reset and step -----------------------------------------------------

def test_reset_with_a_seed_is_reproducible_and_seeds_differ():
    with dreamtown.Env(**FULL) as env:
        def episode(seed):
            first = env.reset(seed=seed)
            assert isinstance(first, tuple) and len(first) == 2
            steps = [env.step(a) for a in WEAVE]
            assert not steps[0][3], "truncated after one step"
            return first, steps

        (obs_a, info_a), steps_a = episode(7)
        (obs_b, info_b), steps_b = episode(7)
        assert same_data(obs_a, obs_b) and same_data(info_a, info_b)
        for a, b in zip(steps_a, steps_b):
            assert same_data(list(a), list(b))
        (obs_c, info_c), _ = episode(8)
        assert info_c["route_seed"] == 8 != info_a["route_seed"]
        assert not np.array_equal(obs_c["ego"]["pose"], obs_a["ego"]["pose"])
        # reset() after reset(seed=S) runs the same next route each time.
        env.reset(seed=123)
        after_1 = env.reset()
        env.reset(seed=123)
        after_2 = env.reset()
        assert same_data(list(after_1), list(after_2))
        obs, info = env.reset(options={})
        check_in_space(env.observation_space, obs)


def test_step_before_reset_and_after_the_end_raise():
    with dreamtown.Env(**BARE) as env:
        for call in (lambda: env.step(WEAVE[0]), env.render):
            with pytest.raises(RuntimeError, match="reset"):
                call()
        env.reset(seed=1)
        steps = 0
        while not any(env.step(WEAVE[0])[2:4]):
            steps += 1
        assert steps + 1 == env.max_ticks
        with pytest.raises(RuntimeError, match="over"):
            env.step(WEAVE[0])
        env.reset(seed=1)
        assert isinstance(env.step(WEAVE[0])[0], dict)


def test_step_after_termination_raises():
    with dreamtown.Env(**dict(BARE, expert="rrtconnect", max_seconds=60.0,
                              route_length_m=(150, 200))) as env:
        obs, _ = env.reset(seed=0)
        terminated = truncated = False
        while not (terminated or truncated):
            obs, _, terminated, truncated, info = env.step(expert_action(obs))
        assert terminated and not truncated and info["end_reason"] == "completed"
        with pytest.raises(RuntimeError, match="over"):
            env.step(WEAVE[0])


# Env: render and close ---------------------------------------------------

def test_render_gives_the_first_cameras_rgb_frame():
    with dreamtown.Env(**dict(SMALL, rig="front"), render_mode="rgb_array") as env:
        assert env.render_mode == "rgb_array"
        assert "rgb_array" in env.metadata["render_modes"]
        obs, _ = env.reset(seed=1)
        assert env.metadata["render_fps"] == pytest.approx(1.0 / env.tick_s)
        first_camera = next(iter(obs["cameras"]))
        rgb_space = env.observation_space["cameras"][first_camera]["rgb"]
        for _ in range(2):
            frame = env.render()
            assert isinstance(frame, np.ndarray) and frame.dtype == np.uint8
            assert frame.ndim == 3 and frame.shape == rgb_space.shape
            assert frame.tobytes() == obs["cameras"][first_camera]["rgb"].tobytes()
            obs = env.step(WEAVE[0])[0]
    with dreamtown.Env(**BARE, render_mode="rgb_array") as env:
        env.reset(seed=1)
        assert env.render() is None
    with pytest.raises(ValueError, match="rgb_array"):
        dreamtown.Env(**BARE, render_mode="human")


def test_close_twice_is_fine_and_closed_envs_raise():
    env = dreamtown.Env(**BARE)
    env.reset(seed=1)
    env.close()
    env.close()
    for call in (env.reset, lambda: env.step(WEAVE[0]), env.render):
        with pytest.raises(RuntimeError, match="closed"):
            call()


# MultiAgentEnv -----------------------------------------------------------

def test_multi_spaces_exist_at_construction_and_are_one_object():
    env = dreamtown.MultiAgentEnv(**MULTI)
    assert env.possible_agents == ["car_0", "car_1"] and env.agents == []
    space = env.observation_space("car_0")
    for agent in env.possible_agents:
        assert env.observation_space(agent) is env.observation_space(agent) is space
        assert env.action_space(agent) is env.action_space(agent)
        check_action_space(env.action_space(agent))
    assert list(leaf_spaces(space)) == [f[0] for f in env._core.observation_fields]
    with pytest.raises(ValueError, match="car_0"):
        env.observation_space("car_9")
    obs, infos = env.reset(seed=0)
    assert env.agents == env.possible_agents
    assert set(obs) == set(infos) == set(env.possible_agents)
    for agent in env.agents:
        check_in_space(env.observation_space(agent), obs[agent])
    env.close()
    env.close()
    with pytest.raises(RuntimeError, match="closed"):
        env.reset(seed=0)


def test_multi_episode_follows_the_parallel_api():
    env = dreamtown.MultiAgentEnv(**MULTI)
    possible = list(env.possible_agents)
    obs, _ = env.reset(seed=0)
    finished, left_early, ends = set(), [], {}
    while env.agents:
        before = list(env.agents)
        # car_0 follows the expert to the end of its route; car_1 brakes.
        actions = {a: expert_action(obs[a]) if a == "car_0"
                   else np.array([-1.0, 0.0], np.float32) for a in before}
        obs, rewards, terms, truncs, infos = env.step(actions)
        for result in (obs, rewards, terms, truncs, infos):
            assert set(result) == set(before)
        for a in before:
            check_step_types(rewards[a], terms[a], truncs[a], infos[a])
            check_in_space(env.observation_space(a), obs[a])
            if terms[a] or truncs[a]:
                ends[a] = (terms[a], truncs[a], infos[a]["end_reason"])
        assert env.agents == [a for a in before if not (terms[a] or truncs[a])]
        gone = set(before) - set(env.agents)
        if gone and env.agents:
            left_early.extend(sorted(gone))
        finished |= gone
        assert not finished & set(env.agents)
        assert env.possible_agents == possible
    assert finished == set(possible) and env.agents == []
    assert left_early == ["car_0"]
    assert ends == {"car_0": (True, False, "completed"),
                    "car_1": (False, True, "tick limit")}
    with pytest.raises(RuntimeError, match="reset"):
        env.step({})
    env.close()


def test_multi_reset_with_a_seed_is_reproducible():
    with dreamtown.MultiAgentEnv(**dict(MULTI, max_seconds=2.0)) as env:
        def episode(seed):
            first = env.reset(seed=seed)
            return first, [env.step({a: w for a in env.agents}) for w in WEAVE]

        first_a, steps_a = episode(3)
        first_b, steps_b = episode(3)
        assert same_data(list(first_a), list(first_b))
        for a, b in zip(steps_a, steps_b):
            assert same_data(list(a), list(b))
        first_c, _ = episode(4)
        assert not np.array_equal(first_c[0]["car_0"]["ego"]["pose"],
                                  first_a[0]["car_0"]["ego"]["pose"])


# spaces ------------------------------------------------------------------

def test_stacked_sequence_holds_arrays_of_rows():
    feature = spaces.Box(0.0, 1.0, (3,), np.float32)
    seq = spaces.Sequence(feature, stack=True)
    assert seq.feature_space is feature and seq.stack
    assert seq.shape is None and seq.dtype is None
    assert seq.contains(np.zeros((0, 3), np.float32))
    assert seq.contains(np.full((4, 3), 0.5, np.float32))
    assert not seq.contains(np.full((4, 3), 2.0, np.float32))
    assert not seq.contains(np.zeros((2, 4), np.float32))
    assert not seq.contains(np.zeros((2, 3), np.float64))
    assert not seq.contains(np.float32(0.5))
    seq.seed(5)
    first = [seq.sample() for _ in range(20)]
    seq.seed(5)
    again = [seq.sample() for _ in range(20)]
    assert all(a.tobytes() == b.tobytes() for a, b in zip(first, again))
    for s in first:
        assert s.dtype == np.float32 and s.ndim == 2 and s.shape[1] == 3
        assert len(s) >= 1 and seq.contains(s)
    assert len({len(s) for s in first}) > 1
    loose = spaces.Sequence(feature)
    assert isinstance(loose.sample(), tuple) and loose.contains(loose.sample())
    assert not loose.contains(np.zeros((2, 3), np.float32))


def test_the_sequence_factory_stacks():
    seq = spaces.sequence(spaces.box(-np.inf, np.inf, (11,), np.float32))
    assert seq.stack and seq.feature_space.shape == (11,)
    assert seq.contains(np.zeros((0, 11), np.float32))
    assert seq.contains(np.ones((5, 11), np.float32))
    assert not seq.contains(np.full((2, 11), np.nan, np.float32))
    sample = seq.sample()
    assert sample.shape[1:] == (11,) and seq.contains(sample)


def test_observation_space_of_nests_names_in_order():
    space = spaces.observation_space_of([
        ("a/b/x", np.dtype(np.uint8), (2,), False),
        ("a/y", np.dtype(np.float32), (), False),
        ("rows", np.dtype(np.float32), (0, 4), True),
        ("c", np.dtype(np.uint16), (3,), False),
        ("a/b/z", np.dtype(np.int16), (1,), False),
    ])
    assert list(space.spaces) == ["a", "rows", "c"]
    assert list(space["a"].spaces) == ["b", "y"]
    assert list(space["a"]["b"].spaces) == ["x", "z"]
    x, z, c = space["a"]["b"]["x"], space["a"]["b"]["z"], space["c"]
    assert x.dtype == np.uint8 and x.low.min() == 0 and x.high.max() == 255
    assert z.low.min() == -32768 and z.high.max() == 32767
    assert c.dtype == np.uint16 and c.high.max() == 65535
    assert space["a"]["y"].shape == () and space["a"]["y"].high == np.inf
    assert space["rows"].feature_space.shape == (4,) and space["rows"].stack
    obs = {"a": {"b": {"x": np.array([0, 255], np.uint8), "z": np.array([-3], np.int16)},
                 "y": np.array(1.5, np.float32)},
           "rows": np.zeros((7, 4), np.float32), "c": np.array([1, 2, 3], np.uint16)}
    assert space.contains(obs)
    obs["rows"] = np.zeros((7, 5), np.float32)
    assert not space.contains(obs)
    for fields in ([("a", np.dtype(np.uint8), (), False)] * 2,
                   [("a", np.dtype(np.uint8), (), False),
                    ("a/b", np.dtype(np.uint8), (), False)]):
        with pytest.raises(ValueError, match="'a"):
            spaces.observation_space_of(fields)


def test_env_bases_are_gymnasiums_where_importable():
    if importlib.util.find_spec("gymnasium") is None:
        assert spaces.EnvBase is object and spaces.VectorEnvBase is object
    else:  # pragma: no cover - gymnasium is not installed here
        import gymnasium
        assert spaces.EnvBase is gymnasium.Env
        assert spaces.VectorEnvBase is gymnasium.vector.VectorEnv
    assert issubclass(dreamtown.Env, spaces.EnvBase)


# register() --------------------------------------------------------------

@pytest.fixture
def fake_gymnasium(monkeypatch):
    """A stand-in ``gymnasium`` module: ``register`` and ``registry`` only."""
    module = types.ModuleType("gymnasium")
    module.registry = {}
    module.calls = []

    def register(id, entry_point=None, vector_entry_point=None, **kwargs):
        module.calls.append(id)
        module.registry[id] = dict(entry_point=entry_point,
                                   vector_entry_point=vector_entry_point, **kwargs)

    module.register = register
    monkeypatch.setitem(sys.modules, "gymnasium", module)
    return module


def resolve(entry_point):
    module, _, name = entry_point.partition(":")
    return getattr(importlib.import_module(module), name)


def test_register_adds_both_environments_once(fake_gymnasium):
    assert dreamtown.register is registration.register
    assert "register" in dreamtown.__all__
    assert dreamtown.register() == ENV_IDS
    registry = fake_gymnasium.registry
    assert sorted(registry) == sorted(ENV_IDS)
    assert registry["dreamtown/Env-v0"]["entry_point"] == "dreamtown.env:Env"
    for env_id in ENV_IDS:
        assert registry[env_id]["vector_entry_point"] == "dreamtown.vector:VectorEnv"
    assert registry["dreamtown/VectorEnv-v0"]["entry_point"] is None
    env_class = resolve(registry["dreamtown/Env-v0"]["entry_point"])
    assert env_class is dreamtown.Env
    with env_class(**BARE) as env:
        assert isinstance(env, dreamtown.Env) and env.town == "Harbor"
    assert dreamtown.register() == ENV_IDS
    assert fake_gymnasium.calls == ENV_IDS


def test_register_skips_ids_already_registered(fake_gymnasium):
    fake_gymnasium.registry["dreamtown/Env-v0"] = {"entry_point": "elsewhere:Env"}
    assert dreamtown.register() == ENV_IDS
    assert fake_gymnasium.calls == ["dreamtown/VectorEnv-v0"]
    assert fake_gymnasium.registry["dreamtown/Env-v0"] == {"entry_point": "elsewhere:Env"}


def test_register_without_gymnasium_is_an_import_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "gymnasium", None)
    with pytest.raises(ImportError, match="gymnasium"):
        dreamtown.register()
