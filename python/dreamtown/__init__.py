"""dreamtown from Python: the environment, your agent in the benchmark, and data.

Install with ``pip install .`` from the repository (into any Python 3 with
numpy), or build with ``make build`` and import with ``PYTHONPATH=build/python``.
See docs/python.md.
"""

from ._core import __version__
from .listing import (agents, blueprints, planners, presets, rigs, styles,
                      suites, towns, weathers)
from .env import Env
from .multi import MultiAgentEnv
from .vector import VectorEnv
from .state import EnvState
from .evaluate import evaluate, evaluate_world_model
from . import data

__all__ = ["__version__", "Env", "VectorEnv", "MultiAgentEnv", "EnvState", "evaluate",
           "evaluate_world_model", "data", "towns", "weathers", "styles", "rigs", "planners",
           "suites", "agents", "blueprints", "presets", "register"]

from importlib.util import find_spec as _find_spec  # noqa: E402
from .registration import register  # noqa: E402

if _find_spec("gymnasium") is not None:  # pragma: no cover - gymnasium.make finds them
    try:
        register()
    except Exception as _e:  # an older gymnasium (0.x has no vector entry points)
        import warnings as _warnings
        _warnings.warn(f"dreamtown: not registered with gymnasium: {_e}")
