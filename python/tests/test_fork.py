"""Env.fork, save_state and load_state: a fork driven as the original gives
the same observations byte for byte, another action diverges, the original is
unchanged, states pickle, and a state that does not fit is a ValueError."""

import pickle

import numpy as np
import pytest

import dreamtown
from conftest import arrays

BUSY = dict(town="Harbor", weather="ClearNoon", route_length_m=(150, 400),
            vehicles=20, walkers=30, parked_per_km=0)


def same_obs(a, b):
    xa, xb = arrays(a), arrays(b)
    assert xa.keys() == xb.keys()
    for k in xa:
        assert xa[k].dtype == xb[k].dtype and np.array_equal(xa[k], xb[k]), k


def drive(env, actions):
    return [env.step(a) for a in actions]


WEAVE = [np.array([0.6, 0.4 * np.sin(0.2 * t)], np.float32) for t in range(25)]


def test_a_fork_driven_as_the_original_sees_the_same_and_leaves_it_alone():
    with dreamtown.Env(**BUSY, rig="front", privileged=True, expert="rrtconnect") as env, \
            dreamtown.Env(**BUSY, rig="front", privileged=True, expert="rrtconnect") as alone:
        env.reset(seed=3)
        alone.reset(seed=3)
        drive(env, WEAVE[:10])
        drive(alone, WEAVE[:10])
        twin = env.fork()
        # The fork takes another way first: the original must not notice.
        brake = np.array([-1.0, 0.0], np.float32)
        drive(twin, [brake] * 5)
        a, c = drive(env, WEAVE[10:]), drive(alone, WEAVE[10:])
        for (oa, ra, *_), (oc, rc, *_) in zip(a, c):
            same_obs(oa, oc)
            assert ra == rc
        # A fork taken now and driven as the original: the same, byte for byte.
        twin2 = env.fork()
        for action in WEAVE[:8]:
            oa, ra, ta, ua, ia = env.step(action)
            ob, rb, tb, ub, ib = twin2.step(action)
            same_obs(oa, ob)
            assert (ra, ta, ua) == (rb, tb, ub)
            assert ia["driving_score"] == ib["driving_score"]
        # The braking fork went elsewhere.
        ot = twin.step(WEAVE[0])[0]
        assert not np.array_equal(arrays(ot)["cameras/front/rgb"],
                                  arrays(env.step(WEAVE[0])[0])["cameras/front/rgb"])


def test_save_load_save_is_the_same_and_pickles():
    with dreamtown.Env(**BUSY, rig=None, privileged=True) as env:
        env.reset(seed=4)
        drive(env, WEAVE)
        s = env.save_state()
        back = pickle.loads(pickle.dumps(s))
        assert back == s
        later = drive(env, WEAVE[:6])
        env.load_state(back)
        assert env.save_state() == s
        again = drive(env, WEAVE[:6])
        for (o1, r1, *_), (o2, r2, *_) in zip(later, again):
            same_obs(o1, o2)
            assert r1 == r2
        # Into another Env of the same arguments, before its first reset.
        with dreamtown.Env(**BUSY, rig=None, privileged=True) as other:
            other.load_state(s)
            assert other.save_state() == s
            env.load_state(s)
            same_obs(env.step(WEAVE[0])[0], other.step(WEAVE[0])[0])
            assert other.observation_space is not None


def test_states_that_do_not_fit_are_value_errors_and_change_nothing():
    with dreamtown.Env(**BUSY, rig=None) as env:
        env.reset(seed=5)
        drive(env, WEAVE[:5])
        s = env.save_state()
        with dreamtown.Env(**{**BUSY, "vehicles": 21}, rig=None) as other:
            with pytest.raises(ValueError, match="vehicles=20"):
                other.load_state(s)
        with dreamtown.Env(**{**BUSY, "town": "Metro"}, rig=None) as other:
            with pytest.raises(ValueError, match="town=Harbor"):
                other.load_state(s)
        damaged = dreamtown.EnvState("Env", s.core[: len(s.core) // 2], s.extra)
        before = env.save_state()
        with pytest.raises(ValueError, match="truncated"):
            env.load_state(damaged)
        flipped = bytearray(s.core)
        flipped[-5] ^= 1
        with pytest.raises(ValueError, match="corrupted"):
            env.load_state(dreamtown.EnvState("Env", flipped, s.extra))
        with pytest.raises(ValueError, match="save_state"):
            env.load_state(b"not a state")
        assert env.save_state() == before


def test_multi_agent_env_forks_too():
    with dreamtown.MultiAgentEnv(agents=2, **BUSY, rig=None) as env:
        env.reset(seed=6)
        go = {a: np.array([0.5, 0.0], np.float32) for a in env.possible_agents}
        for _ in range(5):
            env.step(go)
        twin = env.fork()
        s = env.save_state()
        for _ in range(5):
            oa, ra, *_ = env.step(go)
            ob, rb, *_ = twin.step(go)
            assert ra == rb
            for a in oa:
                same_obs(oa[a], ob[a])
        env.load_state(s)
        assert env.save_state() == s
        with pytest.raises(ValueError, match="MultiAgentEnv"):
            dreamtown.Env(**BUSY, rig=None).load_state(s)
