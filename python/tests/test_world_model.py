"""dreamtown.evaluate_world_model: a Python world model scored against the
simulator's branches, through the same code and JSON as `dreamtown imagine`.

The models here are ones whose answers are known: one that imagines the BEV
it last observed, whatever the actions (its action sensitivity is exactly 0),
and ones that break the interface (a clear, named error)."""

import numpy as np
import pytest

import dreamtown

SUITE_YAML = """name: tiny
towns: [Harbor]
weathers: [ClearNoon]
routes_per_pair: 1
route_length_m: [150, 300]
seed: 5
vehicles: 8
walkers: 8
max_seconds: 12
"""


@pytest.fixture
def suite(tmp_path):
    p = tmp_path / "tiny.yaml"
    p.write_text(SUITE_YAML)
    return str(p)


class StillPicture:
    """Imagines the last BEV label it observed, for every step and action."""
    sensors = {"rig": None, "privileged": True}
    hz = 5.0

    def reset(self, info):
        self.last = None
        self.observed = 0

    def observe(self, obs):
        self.last = np.array(obs["bev"]["label"], dtype=np.uint8)
        self.observed += 1

    def imagine(self, actions):
        assert actions.shape[1] == 2 and actions.dtype == np.float32
        return np.repeat(self.last[None], len(actions), axis=0)

    def plan(self, steps):
        return np.tile(np.array([0.3, 0.0]), (steps, 1))


def test_an_action_blind_model_scores_no_sensitivity(suite, tmp_path):
    model = StillPicture()
    r = dreamtown.evaluate_world_model(model, suite=suite, branches=["own", "brake", "keep", "left"],
                                       horizon=5, every=3.0, out=str(tmp_path / "im"))
    a = r["agents"][0]
    assert a["agent"] == "StillPicture"
    assert a["forks"] >= 2
    s = a["action_sensitivity"]
    assert s["n"] == a["forks"] and abs(s["mean"]) < 1e-12
    road = a["branches"]["brake"]["iou"]["road"]
    assert len(road) == 5 and all(0 < x["mean"] <= 1 for x in road)
    # Vehicles' VPQ per step, its instances the components of its vehicle pixels.
    vpq = a["branches"]["brake"]["vpq_vehicle"]
    assert len(vpq) == 5 and vpq[0]["n"] == a["forks"]
    assert all(v["mean"] is None or 0 <= v["mean"] <= 1 for v in vpq)
    assert model.observed > 20  # it watched the expert drive, at its 5 Hz
    assert r["driving"]["agents"][0]["episodes"] == 1
    assert (tmp_path / "im" / "agent0_fork.png").exists()


class NoCentres(StillPicture):
    """Its instance head finds no centre: no instances, whatever its classes say."""

    def imagined_instances(self):
        t = self.imagined
        return np.zeros((t, 192, 192), np.float32), np.zeros((t, 2, 192, 192), np.float32)

    def imagine(self, actions):
        self.imagined = len(actions)
        return super().imagine(actions)


def test_a_models_own_instances_are_scored_when_it_gives_them(suite):
    # Without imagined_instances() its vehicles are the components of its
    # vehicle pixels; with a head that finds no centre, it has none.
    kw = dict(suite=suite, branches=["brake", "keep"], horizon=3, every=3.0)
    parts = dreamtown.evaluate_world_model(StillPicture(), **kw)["agents"][0]
    none = dreamtown.evaluate_world_model(NoCentres(), **kw)["agents"][0]
    first = parts["branches"]["brake"]["vpq_vehicle"][0]
    assert first["instances"] > 0 and first["imagined"] > 0
    for v in none["branches"]["brake"]["vpq_vehicle"]:
        assert v["imagined"] == 0 and v["mean"] in (0.0, None)
    assert none["branches"]["brake"]["iou"] == parts["branches"]["brake"]["iou"]


class BadInstances(NoCentres):
    def imagined_instances(self):
        return np.zeros((self.imagined, 96, 96), np.float32), None


class WrongShape(StillPicture):
    def imagine(self, actions):
        return np.zeros((len(actions), 96, 96), np.uint8)


class Raises(StillPicture):
    def imagine(self, actions):
        raise RuntimeError("no future today")


class NoPlan(StillPicture):
    plan = None


def test_broken_models_get_named_errors(suite):
    r = dreamtown.evaluate_world_model(WrongShape(), suite=suite, branches=["brake", "keep"],
                                       horizon=3, every=3.0)
    a = r["agents"][0]  # the episode ended at its first fork, with the error
    assert a["forks"] == 0 and "(3, 96, 96)" in a["errors"][0] and "192" in a["errors"][0]
    with pytest.raises(ValueError, match="observe"):
        dreamtown.evaluate_world_model(object(), suite=suite)
    with pytest.raises(ValueError, match="sideways"):
        dreamtown.evaluate_world_model(StillPicture(), suite=suite, branches=["sideways"])
    r = dreamtown.evaluate_world_model(BadInstances(), suite=suite, branches=["brake"],
                                       horizon=3, every=3.0)
    assert "imagined_instances() must return" in r["agents"][0]["errors"][0]
    r = dreamtown.evaluate_world_model(Raises(), suite=suite, branches=["brake"], horizon=3,
                                       every=3.0)
    assert "no future today" in r["agents"][0]["errors"][0]
    with pytest.raises(ValueError, match="plan"):
        dreamtown.evaluate_world_model(NoPlan(), suite=suite, branches=["own", "brake"])
