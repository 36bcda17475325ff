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


def evaluate_world_model(model, suite="test-short", branches=("own", "expert", "brake", "keep"),
                         horizon=10, every=4.0, repetitions=1, out=None, name=None):
    """Scores a world model's imagination against the simulator's branches;
    returns ``dreamtown imagine --json``'s figures (docs/python.md).

    ``model`` has ``reset(info)`` (optional), ``observe(obs)`` at each of its
    steps, ``imagine(actions)`` -> the BEV of each step ahead for a (T, 2)
    float32 array of (acceleration, steering): (T, 192, 192) uint8 bits, or
    (T, 8, 192, 192) probabilities; optionally ``act(obs)`` when it drives
    (else the privileged expert drives and the model watches), ``plan(steps)``
    -> (steps, 2) for the ``own`` branch, an ``hz`` attribute (its steps a
    second; default every tick, 10) and a ``sensors`` dict as agents have.
    ``imagine`` must leave the model's own state as it was.
    """
    if isinstance(branches, str):
        branches = [b for b in branches.split(",") if b]
    return _core.evaluate_world_model(
        model, str(name or type(model).__name__), str(suite), [str(b) for b in branches],
        int(horizon), float(every), int(repetitions), "" if out is None else str(out))
