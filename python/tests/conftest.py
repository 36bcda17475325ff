"""Shared fixtures: the CLI binary (DREAMTOWN, set by ctest) and small runs of it."""

import json
import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def dreamtown_bin():
    path = os.environ.get("DREAMTOWN", str(ROOT / "build" / "dreamtown"))
    if not Path(path).exists():
        pytest.skip(f"no dreamtown binary at {path}; run make build")
    return path


def run_cli(*args, check=True):
    """Runs the CLI; returns the CompletedProcess."""
    env = dict(os.environ, OMP_WAIT_POLICY="PASSIVE")
    r = subprocess.run([dreamtown_bin(), *map(str, args)], capture_output=True,
                       text=True, env=env)
    if check and r.returncode != 0:
        raise AssertionError(f"dreamtown {' '.join(map(str, args))} exited "
                             f"{r.returncode}:\n{r.stderr[-3000:]}")
    return r


def cli_json(tmp_path, *args):
    out = tmp_path / "out.json"
    run_cli(*args, "--json", out)
    return json.loads(out.read_text())


def pytest_configure(config):
    config.addinivalue_line("markers", "slow: long end-to-end checks (ctest label slow)")


def arrays(tree, prefix=""):
    """Every array of a nested observation dict, by its file path."""
    out = {}
    for k, v in tree.items():
        if isinstance(v, dict):
            out.update(arrays(v, prefix + k + "/"))
        else:
            out[prefix + k] = v
    return out
