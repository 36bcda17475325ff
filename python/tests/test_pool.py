"""Pooled agents (a|b: training seeds reported as one), the `mile` suite's
traffic, and the plots `eval --out` writes."""

import json

import pytest

import dreamtown
from conftest import cli_json, run_cli

TINY = ("name: tiny\ntowns: [Harbor, Metro]\nweathers: [ClearNoon]\nroute_length_m: [150, 300]\n"
        "seed: 1\nmax_seconds: 2\nvehicles: 4\nwalkers: 4\n")
POOL = "expert:rrtconnect|bitstar"


@pytest.fixture
def tiny(tmp_path):
    path = tmp_path / "tiny.yaml"
    path.write_text(TINY)
    return path


def test_a_pool_drives_every_episode_with_each_member_and_reports_their_spread(tmp_path, tiny):
    out = tmp_path / "ev"
    run_cli("eval", "--agent", POOL + ",expert:rrtconnect", "--suite", tiny,
            "--repetitions", "2", "--out", out, "--json", tmp_path / "s.json")
    eps = [json.loads(l) for l in (out / "episodes.jsonl").read_text().splitlines()]
    pooled = [e for e in eps if e["agent"] == "expert:rrtconnect|bitstar"]
    assert len(pooled) == 8 and len(eps) == 12
    assert sorted({e["member"] for e in pooled}) == ["expert:bitstar", "expert:rrtconnect"]
    assert all("member" not in e for e in eps if e not in pooled)
    s = json.loads((tmp_path / "s.json").read_text())
    pool, single = s["agents"]
    assert pool["episodes"] == 8 and single["episodes"] == 4
    members = {m["agent"]: m for m in pool["members"]}
    assert set(members) == {"expert:rrtconnect", "expert:bitstar"}
    # The pooled mean is every member's episodes; its std the members' spread.
    ds = [e["driving_score"] for e in pooled]
    assert abs(pool["driving_score"]["mean"] - sum(ds) / len(ds)) < 1e-9
    means = [m["driving_score"]["mean"] for m in members.values()]
    spread = (sum((x - sum(means) / 2) ** 2 for x in means) / 2) ** 0.5
    assert abs(pool["driving_score"]["std"] - spread) < 1e-9
    assert members["expert:rrtconnect"]["driving_score"] == single["driving_score"]
    md = (out / "summary.md").read_text()
    assert "expert:rrtconnect\\|bitstar (2 pooled" in md
    # Shards of a pool merge back with their members.
    run_cli("score", "--log", out / "episodes.jsonl", "--summary", tmp_path / "m.json")
    assert (tmp_path / "m.json").read_bytes() == (tmp_path / "s.json").read_bytes()
    for png in ("scores.png", "infractions.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", png


def test_bad_pools_exit_2_naming_the_member(tmp_path):
    for spec, says in [("expert:rrtconnect|", "two or more"),
                       ("expert:rrtconnect|rrtconnect", "twice"),
                       ("expert:rrtconnect|nosuch", "unknown planner 'nosuch'")]:
        r = run_cli("eval", "--agent", spec, "--suite", "smoke", check=False)
        assert r.returncode == 2 and says in r.stderr, (spec, r.stderr)


def test_mile_suite_has_town05s_traffic_a_km_of_lane(tmp_path):
    mile = {s["name"]: s for s in dreamtown.suites()}["mile"]
    assert mile["split"] == "test" and "no parked cars" in mile["description"]
    suite = tmp_path / "dense.yaml"
    suite.write_text(TINY.replace("vehicles: 4\nwalkers: 4\n",
                                  "vehicles_per_lane_km: 6.4343\nwalkers_per_lane_km: 2\n"))
    out = tmp_path / "ev"
    run_cli("eval", "--agent", "expert:rrtconnect", "--suite", suite, "--repetitions", "1",
            "--out", out)
    for e in map(json.loads, (out / "episodes.jsonl").read_text().splitlines()):
        lane_km = cli_json(tmp_path, "town", "--town", e["town"])["lane_length_m"] / 1000
        assert e["traffic_vehicles"] == round(6.4343 * lane_km), e["town"]
        assert e["walkers"] == round(2 * lane_km), e["town"]


def test_compare_pairs_a_pools_members(tmp_path, tiny):
    out = tmp_path / "ev"
    run_cli("eval", "--agent", POOL, "--suite", tiny, "--repetitions", "2", "--out", out)
    log = out / "episodes.jsonl"
    c = cli_json(tmp_path, "compare", "--log", log, "--log", log,
                 "--agent-a", "expert:rrtconnect", "--agent-b", "expert:bitstar")
    assert c["n_matched"] == 4
    r = run_cli("compare", "--log", log, "--log", log, check=False)
    assert r.returncode == 2  # two members in each log: name the ones to pair
