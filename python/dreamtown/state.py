"""The saved state of an ``Env`` or ``MultiAgentEnv`` (``save_state()``).

Opaque: the C++ core's sealed bytes (docs/world.md, "Forks") and the few
Python-side values of the environment (its next route seed, its live agents).
It pickles, and ``load_state`` takes it back into an environment of the same
town, rig, traffic and options; anything else is a ValueError naming what
differs.
"""


class EnvState:
    """What ``save_state()`` returns; hand it to ``load_state()``."""

    def __init__(self, kind, core, extra):
        self.kind = kind      # "Env" or "MultiAgentEnv"
        self.core = bytes(core)
        self.extra = dict(extra)

    def __repr__(self):
        return f"<dreamtown {self.kind} state, {len(self.core)} bytes>"

    def __eq__(self, other):
        return (isinstance(other, EnvState) and self.kind == other.kind
                and self.core == other.core and self.extra == other.extra)

    def __hash__(self):
        return hash((self.kind, self.core))


def checked(state, kind):
    """``state`` if it is a state of ``kind``; else a ValueError saying what it is."""
    if not isinstance(state, EnvState):
        raise ValueError(f"load_state: give what {kind}.save_state() returned, "
                         f"not {type(state).__name__}")
    if state.kind != kind:
        raise ValueError(f"load_state: that is the state of a {state.kind}, not of a {kind}")
    return state
