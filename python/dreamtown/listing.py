"""The registries of ``dreamtown list``: lists of dicts with the same keys
(name, split, description) as ``dreamtown list WHAT --json``'s items."""

from . import _core


def _items(what):
    return _core.registry(what)


def towns():
    """Named towns (split ``train`` or ``test``)."""
    return _items("towns")


def weathers():
    """Weather presets (split ``train`` or ``test``)."""
    return _items("weathers")


def styles():
    """Town styles: ``STYLE:SEED`` makes a town of that style."""
    return _items("styles")


def rigs():
    """Camera rigs."""
    return _items("rigs")


def planners():
    """The expert's OMPL planners."""
    return _items("planners")


def suites():
    """Built-in evaluation suites."""
    return _items("suites")


def agents():
    """Built-in agent specs for ``evaluate`` and ``dreamtown eval --agent``."""
    return _items("agents")


def blueprints():
    """Vehicle blueprints."""
    return _items("blueprints")


def presets():
    """The MILE model's presets."""
    return _items("presets")


def names(items):
    """The ``name`` of each item: ``names(towns())``."""
    return [i["name"] for i in items]
