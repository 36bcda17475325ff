"""`eval --grid` / `--suite grid`: the four cells tt, tn, nt, nn."""

import collections
import json

import dreamtown
from conftest import run_cli

TINY = ("name: tiny\ntowns: [Harbor]\nweathers: [ClearNoon]\nroute_length_m: [150, 300]\n"
        "seed: 1\nmax_seconds: 1\n")


def split_of(items):
    return {i["name"]: i["split"] for i in items}


def test_the_cells_use_the_towns_and_weathers_their_names_say(tmp_path):
    suite = tmp_path / "tiny.yaml"
    suite.write_text(TINY)
    out = tmp_path / "ev"
    run_cli("eval", "--agent", "expert:rrtconnect", "--suite", suite, "--grid",
            "--traffic", "empty", "--repetitions", "1", "--out", out, "--json", tmp_path / "g.json")
    towns, weathers = split_of(dreamtown.towns()), split_of(dreamtown.weathers())
    eps = [json.loads(l) for l in (out / "episodes.jsonl").read_text().splitlines()]
    per_cell = collections.Counter(e["cell"] for e in eps)
    assert per_cell == {"tt": 16, "tn": 16, "nt": 16, "nn": 16}
    for e in eps:
        want_town = "train" if e["cell"][0] == "t" else "test"
        want_weather = "train" if e["cell"][1] == "t" else "test"
        assert towns[e["town"]] == want_town and weathers[e["weather"]] == want_weather, e
        assert e["traffic_vehicles"] == 0 and e["walkers"] == 0
    seeds = [(e["town"], e["weather"], e["route_seed"]) for e in eps]
    assert len(set(seeds)) == 64, "every route of the grid is its own"
    g = json.loads((tmp_path / "g.json").read_text())
    assert set(g["cells"]) == {"tt", "tn", "nt", "nn"}
    assert g["cells"]["nn"][0]["episodes"] == 16
    gaps = g["gaps"]["expert:rrtconnect"]
    tt = g["cells"]["tt"][0]["driving_score"]["mean"]
    assert gaps["new_town"] == tt - g["cells"]["nt"][0]["driving_score"]["mean"]
    # Shards of a grid merge back with their cells.
    run_cli("score", "--log", out / "episodes.jsonl", "--summary", tmp_path / "m.json")
    assert (tmp_path / "m.json").read_bytes() == (tmp_path / "g.json").read_bytes()


def test_traffic_levels_scale_with_the_town_and_bad_levels_exit_2(tmp_path):
    suite = tmp_path / "tiny.yaml"
    suite.write_text(TINY.replace("max_seconds: 1", "max_seconds: 0.2"))
    r = run_cli("eval", "--agent", "expert:rrtconnect", "--suite", suite, "--grid",
                "--traffic", "heavy", check=False)
    assert r.returncode == 2 and "valid: empty, regular, dense" in r.stderr
    r = run_cli("eval", "--agent", "expert:rrtconnect", "--suite", suite, "--traffic", "dense",
                check=False)
    assert r.returncode == 2 and "go with --grid" in r.stderr
    assert "grid" in [s["name"] for s in dreamtown.suites()]
    # Regular traffic: 12 vehicles and 18 walkers a km of each town's roads.
    out = tmp_path / "ev"
    run_cli("eval", "--agent", "expert:rrtconnect", "--suite", suite, "--grid",
            "--traffic", "regular", "--repetitions", "1", "--out", out)
    eps = [json.loads(l) for l in (out / "episodes.jsonl").read_text().splitlines()]
    counts = {e["town"]: (e["traffic_vehicles"], e["walkers"]) for e in eps}
    assert counts["Harbor"] == (40, 60)    # 3.35 km of road
    assert counts["Maple"] == (18, 27)     # 1.50 km
    assert counts["Orbit"] == (48, 72)     # 3.99 km
