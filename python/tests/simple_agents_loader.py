"""Imports python/tests/agents/simple_agents.py for the tests that make agents in Python."""

import importlib.util
from pathlib import Path

_PATH = Path(__file__).parent / "agents" / "simple_agents.py"


def load(name):
    spec = importlib.util.spec_from_file_location("simple_agents", _PATH)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return getattr(mod, name)
