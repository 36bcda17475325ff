"""The PyTorch example of examples/python/ runs end to end (tiny sizes)."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import ROOT, run_cli

EXAMPLES = ROOT / "examples" / "python"


def python(script, *args, cwd):
    env = dict(os.environ, OMP_WAIT_POLICY="PASSIVE")
    r = subprocess.run([sys.executable, str(EXAMPLES / script), *map(str, args)],
                       capture_output=True, text=True, env=env, cwd=cwd)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-3000:]
    return r.stdout


def test_collect_train_evaluate(tmp_path):
    pytest.importorskip("torch")
    data = tmp_path / "data"
    run_cli("collect", "--towns", "Harbor", "--weathers", "ClearNoon", "--episodes", "1",
            "--out", data, "--vehicles", "2", "--walkers", "2", "--parked-per-km", "0",
            "--max-ticks", "30", "--min-usable-s", "0")
    out = python("train_policy.py", "--data", data, "--steps", "3", "--batch-size", "4",
                 "--out", tmp_path / "p.pt", cwd=tmp_path)
    assert json.loads(out.strip().splitlines()[-1])["steps"] == 3
    suite = tmp_path / "s.yaml"
    suite.write_text("name: s\ntowns: [Harbor]\nweathers: [ClearNoon]\nroutes_per_pair: 1\n"
                     "route_length_m: [150, 300]\nseed: 1\nvehicles: 0\nwalkers: 0\n"
                     "max_seconds: 3\n")
    out = python("evaluate_policy.py", "--model", tmp_path / "p.pt", "--suite", suite,
                 cwd=tmp_path)
    summary = json.loads(out.strip().splitlines()[-1])
    assert [a["agent"] for a in summary["agents"]] == ["policy", "constant", "expert"]
    # The same policy from the command line, beside the built-in expert.
    env = dict(os.environ, DREAMTOWN_POLICY=str(tmp_path / "p.pt"))
    r = subprocess.run([os.environ.get("DREAMTOWN", str(ROOT / "build" / "dreamtown")), "eval",
                        "--agent", f"python:{EXAMPLES / 'policy_agent.py'}:PolicyAgent",
                        "--suite", suite, "--repetitions", "1", "--json", tmp_path / "e.json"],
                       capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr[-2000:]
    cli = json.loads((tmp_path / "e.json").read_text())
    assert cli["agents"][0]["driving_score"] == summary["agents"][0]["driving_score"]


def test_world_model_collect_train_score(tmp_path):
    """The world-model example: a dataset, a few training steps, then scored
    against the simulator's branches (docs/python.md)."""
    pytest.importorskip("torch")
    data = tmp_path / "data"
    run_cli("collect", "--towns", "Harbor", "--weathers", "ClearNoon", "--episodes", "1",
            "--out", data, "--vehicles", "4", "--walkers", "4", "--parked-per-km", "0",
            "--max-ticks", "60", "--min-usable-s", "0")
    out = python("train_world_model.py", "--data", data, "--steps", "3", "--horizon", "3",
                 "--batch-size", "2", "--out", tmp_path / "wm.pt", cwd=tmp_path)
    assert json.loads(out.strip().splitlines()[-1])["steps"] == 3
    suite = tmp_path / "s.yaml"
    suite.write_text("name: s\ntowns: [Harbor]\nweathers: [ClearNoon]\nroutes_per_pair: 1\n"
                     "route_length_m: [150, 300]\nseed: 1\nvehicles: 4\nwalkers: 4\n"
                     "max_seconds: 8\n")
    out = python("score_world_model.py", "--model", tmp_path / "wm.pt", "--suite", suite,
                 "--horizon", "3", "--every", "2", "--out", tmp_path / "im", cwd=tmp_path)
    r = json.loads(out.strip().splitlines()[-1])
    a = r["agents"][0]
    assert a["agent"] == "conv" and a["forks"] >= 2 and a["errors"] == []
    assert set(a["branches"]) == {"expert", "brake", "keep", "left", "right"}
    road = a["branches"]["keep"]["iou"]["road"]
    assert len(road) == 3 and all(0 <= s["mean"] <= 1 for s in road)
    assert (tmp_path / "im" / "agent0_fork.png").exists()
