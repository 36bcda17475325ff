"""dreamtown.Env: arguments, determinism, the file format, and the one loop.

The episode stepped from Python must be the episode the CLI runs: the expert's
labels fed back score what `eval --agent expert:...` scores on that route, and
the frames `collect` writes are the observations.
"""

import json
import math

import numpy as np
import pytest

import dreamtown
from conftest import arrays, run_cli

SMALL = dict(town="Harbor", weather="ClearNoon", route_length_m=(150, 300),
             vehicles=6, walkers=6, parked_per_km=0)


@pytest.mark.parametrize("kwargs, needle", [
    (dict(town="Nowhere"), "Nowhere"),
    (dict(weather="Sandstorm"), "ClearNoon"),
    (dict(rig="fisheye"), "front"),
    (dict(expert="astar"), "rrtconnect"),
    (dict(route_length_m=(300, 100)), "route_length_m"),
    (dict(vehicles=-1), "vehicles"),
])
def test_bad_arguments_raise_value_error_naming_valid_choices(kwargs, needle):
    with pytest.raises(ValueError, match=needle):
        dreamtown.Env(**{**SMALL, "rig": None, **kwargs})


def test_bad_actions_and_options_raise_value_error():
    with dreamtown.Env(**SMALL, rig=None) as env:
        env.reset(seed=1)
        for bad in ([1.0], np.zeros(3), [float("nan"), 0.0], {"gas": 1.0},
                    ["a", "b"]):
            with pytest.raises(ValueError, match="action"):
                env.step(bad)
        with pytest.raises(ValueError, match="route_seed, repetition"):
            env.reset(options={"seed": 3})
        env.step(np.array([0.2, 0.0], np.float32))  # still usable


def test_observation_keys_shapes_and_dtypes_are_the_files():
    with dreamtown.Env(**SMALL, rig="front", privileged=True,
                       expert="rrtconnect") as env:
        obs, info = env.reset(seed=3)
        a = arrays(obs)
        cam = a["cameras/front/rgb"]
        h, w = cam.shape[:2]
        assert cam.dtype == np.uint8 and cam.shape == (h, w, 3)
        assert a["cameras/front/depth_mm"].dtype == np.uint16
        assert a["cameras/front/semantic"].shape == (h, w)
        assert a["cameras/front/instance"].dtype == np.uint32
        assert a["cameras/front/intrinsics"].shape == (3, 3)
        assert a["cameras/front/extrinsics"].shape == (4, 4)
        assert a["bev/label"].dtype == np.uint8 and a["bev/label"].ndim == 2
        assert a["bev/offset"].shape[-1] == 2 and a["bev/flow"].dtype == np.float32
        assert a["route_map"].dtype == np.uint8
        assert a["ego/pose"].shape == (6,) and a["ego/pose"].dtype == np.float64
        assert a["ego/speed"].shape == () and a["ego/velocity"].shape == (3,)
        assert a["command"].dtype == np.uint8
        assert a["actors"].shape == (12, 11) and a["actors"].dtype == np.float32
        assert a["lights"].dtype == np.uint8
        assert a["expert/action"].shape == (2,) and a["expert/control"].shape == (3,)
        assert not cam.flags.writeable
        assert cam.std() > 5, "the camera image is flat"
        assert (a["bev/label"] > 0).mean() > 0.05, "the BEV label is empty"
        assert a["route_map"].max() > 0, "no route on the route map"
        assert env.observation_space["cameras"]["front"]["rgb"].shape == (h, w, 3)
        assert info["tick"] == 0 and info["route_length_m"] > 0
        frame = env.render()
        assert frame.shape == (h, w, 3)


def test_same_arguments_and_seed_give_identical_observations():
    def run():
        with dreamtown.Env(**SMALL, rig="front", privileged=True) as env:
            obs, _ = env.reset(seed=5)
            seen = [arrays(obs)]
            for k in range(12):
                obs, r, term, trunc, info = env.step(
                    np.array([0.6, 0.1 * math.sin(k)], np.float32))
                seen.append({**arrays(obs), "reward": np.float64(r)})
            return seen

    a, b = run(), run()
    for fa, fb in zip(a, b):
        assert fa.keys() == fb.keys()
        for k in fa:
            assert fa[k].tobytes() == fb[k].tobytes(), k


def test_reset_without_seed_takes_the_next_route():
    with dreamtown.Env(**SMALL, rig=None, route_seed=10) as env:
        env.reset()
        assert env.episode_route_seed == 10
        env.reset()
        assert env.episode_route_seed == 11
        env.reset(seed=4)
        assert env.episode_route_seed == 4


def drive_with_expert_labels(env, seed):
    obs, info = env.reset(seed=seed)
    total, steps = 0.0, 0
    while True:
        c = obs["expert"]["control"]
        obs, r, term, trunc, info = env.step(
            {"throttle": c[0], "brake": c[1], "steer": c[2]})
        total += r
        steps += 1
        if term or trunc:
            return info, total, steps, term


def test_expert_labels_fed_back_score_as_eval_expert(tmp_path):
    suite = tmp_path / "one.yaml"
    suite.write_text(
        "name: one\ntowns: [Harbor]\nweathers: [ClearNoon]\nroutes_per_pair: 1\n"
        "route_length_m: [150, 300]\nseed: 7\nvehicles: 6\nwalkers: 6\n"
        "jaywalkers: 0.1\nparked_per_km: 0\nmax_seconds: 60\n")
    out = tmp_path / "ev"
    run_cli("eval", "--agent", "expert:rrtconnect", "--suite", suite, "--out", out)
    ep = json.loads((out / "episodes.jsonl").read_text().splitlines()[0])
    env = dreamtown.Env(**SMALL, rig=None, expert="rrtconnect", max_seconds=60)
    info, total, steps, term = drive_with_expert_labels(env, ep["route_seed"])
    assert steps == ep["ticks"]
    assert info["driving_score"] == pytest.approx(ep["driving_score"], abs=1e-9)
    assert info["route_completion"] == pytest.approx(ep["route_completion"], abs=1e-9)
    assert total == pytest.approx(ep["reward"], abs=1e-6)
    assert info["end_reason"] == ep["end_reason"]
    assert term == (ep["end_reason"] in ("completed", "blocked", "route deviation"))


def test_collected_frames_are_the_observations(tmp_path):
    h5py = pytest.importorskip("h5py")
    data = tmp_path / "d"
    run_cli("collect", "--towns", "Harbor", "--weathers", "ClearNoon",
            "--episodes", "1", "--out", data, "--vehicles", "6", "--walkers", "6",
            "--parked-per-km", "0", "--max-ticks", "15", "--min-usable-s", "0")
    path = next(data.glob("*.h5"))
    with h5py.File(path, "r") as f:
        seed = int(f.attrs["route_seed"])
        frames = {k: f[k][()] for k in [
            "cameras/front/rgb", "cameras/front/depth_mm", "cameras/front/semantic",
            "cameras/front/instance", "bev/label", "bev/centre", "bev/offset",
            "bev/flow", "route_map", "ego/pose", "ego/velocity", "ego/speed",
            "expert/action", "expert/control", "expert/command", "lights",
            "actors/rows", "actors/first", "actors/count", "reward"]}
        intr = f["cameras/front/intrinsics"][()]
    env = dreamtown.Env(town="Harbor", weather="ClearNoon", rig="front",
                        route_length_m=(300, 1500), vehicles=6, walkers=6,
                        parked_per_km=0, privileged=True, expert="rrtconnect")
    obs, _ = env.reset(seed=seed)
    assert np.array_equal(obs["cameras"]["front"]["intrinsics"], intr)
    n = len(frames["reward"])
    assert n == 15
    for j in range(n):
        # Before tick j + 1 the expert chooses what frame j records it did.
        assert np.array_equal(obs["expert"]["action"], frames["expert/action"][j]), j
        assert np.array_equal(obs["expert"]["control"], frames["expert/control"][j]), j
        c = obs["expert"]["control"]
        obs, r, _, _, info = env.step({"throttle": c[0], "brake": c[1], "steer": c[2]})
        if j > 0:  # the previous observation's flow, one tick late
            assert np.array_equal(info["previous_bev_flow"], frames["bev/flow"][j - 1])
        a = arrays(obs)
        for k in ["cameras/front/rgb", "cameras/front/depth_mm", "cameras/front/semantic",
                  "cameras/front/instance", "bev/label", "bev/centre", "bev/offset",
                  "route_map", "ego/pose", "ego/velocity", "ego/speed", "lights"]:
            assert np.array_equal(a[k], frames[k][j]), (k, j)
        assert a["command"] == frames["expert/command"][j]
        first, count = frames["actors/first"][j], frames["actors/count"][j]
        assert np.array_equal(a["actors"], frames["actors/rows"][first:first + count])
        assert np.float32(r) == frames["reward"][j]


def test_an_opendrive_map_is_a_town(tmp_path):
    from conftest import ROOT
    town = ROOT / "tests" / "data" / "opendrive" / "tjunction.xodr"
    with dreamtown.Env(town=str(town), weather="ClearNoon", rig="front",
                       route_length_m=(50, 250), vehicles=2, walkers=2,
                       parked_per_km=0) as env:
        obs, info = env.reset(seed=1)
        for _ in range(10):
            obs, reward, terminated, truncated, info = env.step([0.3, 0.0])
        frame = env.render()
    assert frame.shape[2] == 3 and frame.std() > 10  # a picture, not a blank
    bad = tmp_path / "bad.xodr"
    bad.write_text(town.read_text().replace("<line/>", "<clothoid/>", 1))
    with pytest.raises(ValueError, match="unknown geometry 'clothoid'"):
        dreamtown.Env(town=str(bad), rig=None)
