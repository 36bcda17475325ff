"""``dreamtown.evaluate``: your agent in the closed-loop benchmark.

It is ``dreamtown eval``: the same suites, the same episodes for every agent,
the same scoring, the same summary JSON (returned) and the same files in
``out`` (episodes.jsonl, summary.json, summary.md).
"""

from . import _core


def evaluate(agents, suite="test", repetitions=3, out=None, video=False, bev_iou=False):
    """Scores agents on a suite; returns ``eval --json``'s summary.

    ``agents``: a dict from the name each agent gets in the summary to either
    an object with ``act(obs)`` (and optionally ``reset(info)`` and a
    ``sensors`` dict of Env arguments: rig, privileged, expert) or a spec
    string as ``eval --agent`` takes it (``expert:rrtconnect``,
    ``mile:RUN/checkpoints/last.pt``, ``python:FILE.py:Class``). A single
    agent may be given without a dict: it is named by its spec, or by its
    class name. ``suite``: a built-in suite name or a suite YAML file.
    """
    if not isinstance(agents, dict):
        name = agents if isinstance(agents, str) else type(agents).__name__
        agents = {name: agents}
    return _core.evaluate(agents, str(suite), int(repetitions),
                          "" if out is None else str(out), bool(video), bool(bev_iou))
