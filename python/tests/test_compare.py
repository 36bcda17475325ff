"""`dreamtown compare`: paired differences of two evaluations, on hand-made logs."""

import json
import random
from pathlib import Path

from conftest import run_cli


def write_log(path, agent, scores, reps=2):
    """episodes.jsonl with one line per (route, repetition); scores[i] per line."""
    lines, i = [], 0
    for route in range(len(scores) // reps):
        for rep in range(reps):
            s = scores[i]
            i += 1
            lines.append(json.dumps({
                "agent": agent, "town": "Metro" if route % 2 else "Orbit",
                "weather": "WetSunset", "route_seed": 100 + route, "repetition": rep,
                "driving_score": s, "route_completion": min(100.0, s + 10),
                "infraction_penalty": 1.0, "reward": s * 3, "normalized_reward": s / 100}))
    path.write_text("\n".join(lines) + "\n")
    return path


def compare(tmp_path, a, b, *extra):
    out = tmp_path / "c.json"
    run_cli("compare", "--log", a, "--log", b, "--json", out, *extra)
    return json.loads(out.read_text())


def test_a_log_with_itself_is_zero_with_p_one(tmp_path):
    rng = random.Random(1)
    a = write_log(tmp_path / "a.jsonl", "mine", [rng.uniform(0, 100) for _ in range(16)])
    c = compare(tmp_path, a, a)
    assert c["n_matched"] == 16
    for f in c["figures"].values():
        assert f["difference"] == 0 and f["ci95"] == [0, 0] and f["p_value"] == 1


def test_a_planted_ten_point_difference_over_64_episodes_is_significant(tmp_path):
    rng = random.Random(2)
    base = [rng.uniform(20, 70) for _ in range(64)]
    a = write_log(tmp_path / "a.jsonl", "old", [x + rng.gauss(0, 4) for x in base])
    b = write_log(tmp_path / "b.jsonl", "new", [x + 10 + rng.gauss(0, 4) for x in base])
    ds = compare(tmp_path, a, b)["figures"]["driving_score"]
    assert 8 < ds["difference"] < 12
    assert ds["ci95"][0] > 0 and ds["p_value"] < 0.001


def test_logs_that_do_not_pair_exit_2(tmp_path):
    a = write_log(tmp_path / "a.jsonl", "x", [50.0] * 8)
    b = write_log(tmp_path / "b.jsonl", "x", [50.0] * 6)
    r = run_cli("compare", "--log", a, "--log", b, check=False)
    assert r.returncode == 2 and "is in log a but not in log b" in r.stderr
    # Several agents in one log need --agent-a.
    two = tmp_path / "two.jsonl"
    two.write_text(a.read_text() + a.read_text().replace('"agent": "x"', '"agent": "y"'))
    r = run_cli("compare", "--log", two, "--log", a, check=False)
    assert r.returncode == 2 and "several agents (x, y)" in r.stderr
    c = compare(tmp_path, two, a, "--agent-a", "y")
    assert c["a"] == "y" and c["n_matched"] == 8
    bad = tmp_path / "bad.jsonl"
    bad.write_text('{"agent": "x"}\n')
    r = run_cli("compare", "--log", bad, "--log", a, check=False)
    assert r.returncode == 2 and "bad.jsonl:1: no 'town'" in r.stderr


def test_eval_summaries_carry_n_and_ci95(tmp_path):
    suite = tmp_path / "s.yaml"
    suite.write_text("name: s\ntowns: [Harbor]\nweathers: [ClearNoon]\nroutes_per_pair: 2\n"
                     "route_length_m: [150, 300]\nseed: 3\nvehicles: 0\nwalkers: 0\n"
                     "max_seconds: 8\n")
    out = tmp_path / "s.json"
    run_cli("eval", "--agent", "expert:rrtconnect", "--suite", suite, "--repetitions", "2",
            "--json", out)
    ds = json.loads(out.read_text())["agents"][0]["driving_score"]
    assert ds["n"] == 4 and ds["ci95"][0] <= ds["mean"] <= ds["ci95"][1]


def test_leaderboard_results_and_the_penalty_as_a_factor(tmp_path):
    suite = tmp_path / "s.yaml"
    suite.write_text("name: s\ntowns: [Harbor]\nweathers: [ClearNoon]\nroutes_per_pair: 2\n"
                     "route_length_m: [150, 300]\nseed: 5\nvehicles: 4\nwalkers: 4\n"
                     "max_seconds: 8\n")
    out = tmp_path / "ev"
    agent = Path(__file__).parent / "agents" / "simple_agents.py"
    run_cli("eval", "--agent", f"expert:rrtconnect,python:{agent}:Constant", "--suite", suite,
            "--repetitions", "1", "--out", out)
    summary = json.loads((out / "summary.json").read_text())
    episodes = [json.loads(l) for l in (out / "episodes.jsonl").read_text().splitlines()]
    assert all(0 <= e["infraction_penalty"] <= 1 for e in episodes)
    files = sorted((out / "leaderboard").iterdir())
    assert files[0].name == "0_expert_rrtconnect.json"
    assert files[1].name.startswith("1_python_")
    assert files[1].name.endswith("_agents_simple_agents.py_Constant.json")
    for f, agent in zip(files, summary["agents"]):
        lb = json.loads(f.read_text())
        g = lb["_checkpoint"]["global_record"]
        assert g["index"] == -1 and lb["entry_status"] == "Finished"
        assert g["scores"]["score_composed"] == agent["driving_score"]["mean"]
        assert g["scores"]["score_route"] == agent["route_completion"]["mean"]
        assert g["scores"]["score_penalty"] == agent["infraction_penalty"]["mean"]
        assert 0 <= g["scores"]["score_penalty"] <= 1
        recs = lb["_checkpoint"]["records"]
        assert len(recs) == agent["episodes"] == 2
        assert set(recs[0]["infractions"]) == {
            "collisions_pedestrian", "collisions_vehicle", "collisions_layout", "red_light",
            "stop_infraction", "outside_route_lanes", "route_dev", "route_timeout",
            "vehicle_blocked"}
        assert len(lb["labels"]) == len(lb["values"]) == 12
