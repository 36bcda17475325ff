"""``dreamtown.MultiAgentEnv``: several cars driven from Python in one street.

PettingZoo's parallel API: ``reset()`` gives ``(observations, infos)`` and
``step(actions)`` five dicts keyed by agent id (``"car_0"``, ...). Each car
has its own route, route monitor and Roach reward, among the usual traffic
and walkers; collisions between two of them are infractions of both. It is
``Env`` with more cars (the same C++ core; car 0's episode is ``Env``'s).
"""

import copy

import numpy as np

from .env import RouteSeeds, make_core
from .spaces import box, observation_space_of
from .state import EnvState, checked


class MultiAgentEnv:
    """``agents`` cars; every other argument as ``Env``'s (docs/python.md).

    A car whose route has ended (terminated or truncated) leaves ``agents``
    and stands with its brake on; the episode ends when every car has.
    """

    metadata = {"name": "dreamtown_multi_v0", "render_modes": ["rgb_array"]}

    def __init__(self, agents=2, town="Metro", weather="WetSunset", rig="front",
                 route_seed=0, route_length_m=(500, 2000), vehicles=40, walkers=60,
                 jaywalkers=0.1, parked_per_km=0, max_seconds=None, privileged=False,
                 expert=None):
        n = int(agents)
        self._core = make_core(town, weather, rig, route_length_m, vehicles, walkers,
                               jaywalkers, parked_per_km, max_seconds, privileged, expert,
                               agents=n)
        self.possible_agents = [f"car_{k}" for k in range(n)]
        self.agents = []
        self.route_seed = int(route_seed)
        self._seeds = RouteSeeds(self.route_seed)
        self._observation_space = observation_space_of(self._core.observation_fields)
        self._action_space = box(low=[-1.0, -1.0], high=[1.0, 1.0], shape=(2,),
                                 dtype=np.float32)

    def observation_space(self, agent):
        """Every car's observation space (the same object for all of them)."""
        self._check_agent(agent)
        return self._observation_space

    def action_space(self, agent):
        """Every car's action space (the same object for all of them)."""
        self._check_agent(agent)
        return self._action_space

    def reset(self, seed=None, options=None):
        self._check_open()
        route_seed, repetition = self._seeds.episode(seed, options)
        out = self._core.reset(route_seed, repetition)
        self.agents = list(self.possible_agents)
        self.episode_route_seed = route_seed
        obs = {a: o[0] for a, o in zip(self.possible_agents, out)}
        infos = {a: dict(o[4], route_seed=route_seed) for a, o in zip(self.possible_agents, out)}
        return obs, infos

    def step(self, actions):
        self._check_open()
        if not self.agents:
            raise RuntimeError("MultiAgentEnv.step: no car is driving; call reset()")
        unknown = set(actions) - set(self.possible_agents)
        if unknown:
            raise ValueError(f"actions: unknown agents {sorted(unknown)}; "
                             f"valid: {self.possible_agents}")
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise ValueError(f"actions: none given for {missing}")
        live = set(self.agents)
        out = self._core.act_all([actions[a] if a in live else None
                                  for a in self.possible_agents])
        obs, rewards, terms, truncs, infos = {}, {}, {}, {}, {}
        for a, (o, r, te, tr, i) in zip(self.possible_agents, out):
            if a not in live:
                continue
            obs[a], rewards[a], terms[a], truncs[a], infos[a] = o, r, te, tr, i
        self.agents = [a for a in self.agents if not (terms[a] or truncs[a])]
        return obs, rewards, terms, truncs, infos

    def render(self):
        """Car 0's first camera frame, or None without a rig."""
        self._check_open()
        if not self._core.running:
            raise RuntimeError("MultiAgentEnv.render: call reset() first")
        return self._core.video_frame()

    def fork(self):
        """A new, independent MultiAgentEnv in exactly this one's state."""
        self._check_open()
        twin = copy.copy(self)
        twin._core = self._core.fork()
        twin._seeds = RouteSeeds(self._seeds.next_seed)
        twin.agents = list(self.agents)
        return twin

    def save_state(self):
        """The whole environment's state (an EnvState: opaque, it pickles)."""
        self._check_open()
        extra = {"next_seed": self._seeds.next_seed, "agents": list(self.agents),
                 "episode_route_seed": getattr(self, "episode_route_seed", None)}
        return EnvState("MultiAgentEnv", self._core.save_state(), extra)

    def load_state(self, state):
        """Puts this MultiAgentEnv in a saved state (ValueError if it does not fit)."""
        self._check_open()
        state = checked(state, "MultiAgentEnv")
        self._core.load_state(state.core)
        self._seeds.next_seed = int(state.extra["next_seed"])
        self.agents = list(state.extra["agents"])
        if state.extra["episode_route_seed"] is not None:
            self.episode_route_seed = state.extra["episode_route_seed"]

    def close(self):
        self._core = None
        self.agents = []

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def _check_open(self):
        if self._core is None:
            raise RuntimeError("MultiAgentEnv: closed")

    def _check_agent(self, agent):
        if agent not in self.possible_agents:
            raise ValueError(f"unknown agent {agent!r}; valid: {self.possible_agents}")
