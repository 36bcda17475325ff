"""`dreamtown bench soak`: episodes back to back, memory and step rate per episode."""

import json

from conftest import run_cli


def test_soak_reports_memory_and_rate_per_episode(tmp_path):
    out = tmp_path / "soak.json"
    run_cli("bench", "soak", "--episodes", "3", "--suite", "smoke", "--json", out)
    j = json.loads(out.read_text())
    assert j["episodes"] == 3 and len(j["rss_mb"]) == 3 and len(j["steps_per_s"]) == 3
    assert all(m > 10 for m in j["rss_mb"]) and all(h > 0 for h in j["steps_per_s"])
    assert j["ticks"] > 100 and j["nan_ticks"] == 0
    assert j["steps_per_s_first"] == j["steps_per_s"][0]
    assert abs(j["rss_growth_mb"] - (j["rss_mb"][-1] - j["rss_mb"][0])) < 1e-9
    assert j["rss_first_mb"] == j["rss_mb"][0] and j["nan_episodes"] == 0
    assert abs(j["rss_growth_per_episode_kb"] - 1000 * j["rss_growth_mb"] / 2) < 1e-6


def test_soak_bad_input_exits_2(tmp_path):
    r = run_cli("bench", "soak", "--suite", "nope", check=False)
    assert r.returncode == 2 and "valid: smoke" in r.stderr, r.stderr
    r = run_cli("bench", "soak", "--agent", "expert:astar", "--suite", "smoke", check=False)
    assert r.returncode == 2 and "valid:" in r.stderr, r.stderr
