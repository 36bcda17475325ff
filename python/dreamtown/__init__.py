"""dreamtown from Python: the environment, your agent in the benchmark, and data.

Build with ``make build``; import with ``PYTHONPATH=build/python`` and Debian's
``/usr/bin/python3`` (it has the numpy, torch and pytest the package uses).
See docs/python.md.
"""

from ._core import __version__
from .listing import (agents, blueprints, planners, presets, rigs, styles,
                      suites, towns, weathers)
from .env import Env
from .multi import MultiAgentEnv
from .state import EnvState
from .evaluate import evaluate, evaluate_world_model
from . import data

__all__ = ["__version__", "Env", "MultiAgentEnv", "EnvState", "evaluate", "evaluate_world_model", "data", "towns", "weathers", "styles", "rigs",
           "planners", "suites", "agents", "blueprints", "presets"]
