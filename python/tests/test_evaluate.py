"""Your agent in the benchmark: dreamtown.evaluate and `eval --agent python:...`."""

import json
from pathlib import Path

import pytest

import dreamtown
from conftest import run_cli

AGENTS = Path(__file__).parent / "agents" / "simple_agents.py"

SUITE = ("name: two\ntowns: [Harbor]\nweathers: [ClearNoon]\nroutes_per_pair: 2\n"
         "route_length_m: [150, 300]\nseed: 3\nvehicles: 4\nwalkers: 4\n"
         "jaywalkers: 0.1\nparked_per_km: 0\nmax_seconds: 20\n")


def spec(cls):
    return f"python:{AGENTS}:{cls}"


@pytest.fixture
def suite(tmp_path):
    p = tmp_path / "two.yaml"
    p.write_text(SUITE)
    return p


def timeless(summary):
    """The summary without its wall-clock figures."""
    out = json.loads(json.dumps(summary))
    for a in out["agents"]:
        a.pop("step_hz")
    return out


def test_evaluate_and_cli_give_identical_summaries(tmp_path, suite):
    run_cli("eval", "--agent", f"{spec('Constant')},expert:rrtconnect", "--suite", suite,
            "--repetitions", "1", "--json", tmp_path / "cli.json")
    cli = json.loads((tmp_path / "cli.json").read_text())
    from simple_agents_loader import load  # noqa: E402  (the same file, imported here)
    got = dreamtown.evaluate({spec("Constant"): load("Constant")(),
                              "expert:rrtconnect": "expert:rrtconnect"},
                             suite=str(suite), repetitions=1, out=tmp_path / "ev")
    assert timeless(got) == timeless(cli)
    assert timeless(json.loads((tmp_path / "ev" / "summary.json").read_text())) == timeless(cli)
    assert len((tmp_path / "ev" / "episodes.jsonl").read_text().splitlines()) == 4


def test_an_agent_feeding_back_the_experts_labels_scores_as_the_expert(suite):
    from simple_agents_loader import load
    got = dreamtown.evaluate({"copy": load("ExpertCopy")(), "expert": "expert:rrtconnect"},
                             suite=str(suite), repetitions=1)
    copy, expert = got["agents"]
    assert copy["agent"] == "copy" and expert["agent"] == "expert"
    for k in ("driving_score", "route_completion", "reward", "km_driven"):
        assert copy[k] == expert[k], k


def test_a_camera_agent_sees_its_rig(suite):
    from simple_agents_loader import load
    got = dreamtown.evaluate(load("Camera")(), suite=str(suite), repetitions=1)
    assert got["agents"][0]["agent"] == "Camera"
    assert got["agents"][0]["km_driven"] > 0


@pytest.mark.parametrize("cls, needle", [
    ("Raises", "act() raised RuntimeError: my model broke"),
    ("ReturnsNaN", "not finite"),
    ("WrongShape", "shape (3,)"),
])
def test_a_failing_agent_ends_its_episodes_and_the_rest_is_kept(tmp_path, suite, cls, needle):
    out = tmp_path / "ev"
    r = run_cli("eval", "--agent", f"{spec(cls)},expert:rrtconnect", "--suite", suite,
                "--repetitions", "1", "--out", out)
    log = r.stdout + r.stderr
    assert needle in log and f"agent '{spec(cls)}' at tick" in log
    eps = [json.loads(l) for l in (out / "episodes.jsonl").read_text().splitlines()]
    assert len(eps) == 4
    bad = [e for e in eps if e["agent"] == spec(cls)]
    good = [e for e in eps if e["agent"] == "expert:rrtconnect"]
    assert all(e["end_reason"] == "agent error" and needle in e["error"] for e in bad)
    assert all("error" not in e and e["route_completion"] > 0 for e in good)


def test_bad_agents_are_value_errors_and_exit_2(tmp_path, suite):
    from simple_agents_loader import load
    with pytest.raises(ValueError, match="lidar.*valid: rig, privileged, expert"):
        dreamtown.evaluate(load("BadSensors")(), suite=str(suite))
    with pytest.raises(ValueError, match="unknown planner 'astar'; valid: rrtconnect"):
        dreamtown.evaluate({"x": "expert:astar"}, suite=str(suite))
    with pytest.raises(ValueError, match="suite"):
        dreamtown.evaluate({"x": "expert:rrtconnect"}, suite="nosuch")
    for bad, needle in [(f"python:{AGENTS}:Nope", "has no class Nope"),
                        ("python:/no/such.py:A", "no file /no/such.py"),
                        (spec("BadSensors"), "lidar")]:
        r = run_cli("eval", "--agent", bad, "--suite", suite, check=False)
        assert r.returncode == 2 and needle in r.stderr, r.stderr
