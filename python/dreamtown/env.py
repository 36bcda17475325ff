"""``dreamtown.Env``: one car in a dreamtown town, with gymnasium's API.

The episode is the one ``dreamtown eval`` and ``dreamtown collect`` would set
up from the same arguments (the C++ Scenario), stepped through the same C++
Episode loop; the observation is one frame of the episode file format
(docs/datasets.md), the reward the Roach reward, the end the leaderboard's.
"""

import copy

import numpy as np

from . import _core
from .spaces import EnvBase, box, observation_space_of
from .state import EnvState, checked


def core_arguments(town, weather, rig, route_length_m, vehicles, walkers, jaywalkers,
                   parked_per_km, max_seconds, privileged, expert):
    """The C++ cores' arguments (EnvCore's, VectorCore's) from Env's."""
    try:
        lo, hi = (float(x) for x in route_length_m)
    except (TypeError, ValueError):
        raise ValueError("route_length_m: give (min, max) metres, "
                         f"got {route_length_m!r}") from None
    return dict(
        town=str(town), weather=str(weather), rig=None if rig is None else str(rig),
        min_route_m=lo, max_route_m=hi, vehicles=int(vehicles), walkers=int(walkers),
        jaywalkers=float(jaywalkers), parked_per_km=int(parked_per_km),
        max_seconds=0.0 if max_seconds is None else float(max_seconds),
        privileged=bool(privileged), expert="" if expert is None else str(expert))


def make_core(town, weather, rig, route_length_m, vehicles, walkers, jaywalkers,
              parked_per_km, max_seconds, privileged, expert, agents=1):
    """The C++ half of Env and MultiAgentEnv, from their arguments."""
    return _core.EnvCore(core_arguments(town, weather, rig, route_length_m, vehicles, walkers,
                                        jaywalkers, parked_per_km, max_seconds, privileged,
                                        expert),
                         agents=int(agents))


class RouteSeeds:
    """Which route a reset runs: ``seed`` or ``options["route_seed"]``, else
    the one after the previous episode's (the first is ``first``)."""

    def __init__(self, first):
        self.next_seed = int(first)

    def episode(self, seed, options):
        """(route_seed, repetition) of the next episode."""
        options = dict(options or {})
        unknown = set(options) - {"route_seed", "repetition"}
        if unknown:
            raise ValueError(f"reset options: unknown keys {sorted(unknown)}; "
                             "valid: route_seed, repetition")
        if seed is not None:
            self.next_seed = int(seed)
        if "route_seed" in options:
            self.next_seed = int(options["route_seed"])
        route_seed = self.next_seed
        self.next_seed += 1
        return route_seed, int(options.get("repetition", 0))


class Closable:
    """close() (twice is fine), ``with``, and RuntimeError once closed: the
    part of Env's and VectorEnv's lifetime they share."""

    _closed = False

    def close(self, **kwargs):
        self._closed = True
        self._core = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    @property
    def tick_s(self):
        """Seconds of simulated time per step."""
        self._check_open()
        return self._core.tick_s

    def _check_open(self):
        if self._closed:
            raise RuntimeError(f"{type(self).__name__}: closed")


class Env(Closable, EnvBase):
    """One car driven from Python. See docs/python.md for every argument.

    ``reset(seed=None, options=None) -> (obs, info)`` and
    ``step(action) -> (obs, reward, terminated, truncated, info)``.
    ``seed`` (or ``options["route_seed"]``) picks the episode's route seed;
    without one, each reset takes the next seed after the previous episode's,
    starting at ``route_seed``. ``options["repetition"]`` is eval's repetition.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": None}

    def __init__(self, town="Metro", weather="WetSunset", rig="front",
                 route_seed=0, route_length_m=(500, 2000), vehicles=40,
                 walkers=60, jaywalkers=0.1, parked_per_km=0, max_seconds=None,
                 privileged=False, expert=None, render_mode=None):
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode: {render_mode!r}; valid: None, 'rgb_array'")
        self._core = make_core(town, weather, rig, route_length_m, vehicles, walkers,
                               jaywalkers, parked_per_km, max_seconds, privileged, expert)
        self.town, self.weather, self.rig = town, weather, rig
        self.privileged, self.expert = bool(privileged), expert
        self.render_mode = render_mode
        self.route_seed = int(route_seed)
        self._seeds = RouteSeeds(self.route_seed)
        self._closed = False
        self.action_space = box(low=[-1.0, -1.0], high=[1.0, 1.0], shape=(2,),
                                dtype=np.float32)
        self.observation_space = observation_space_of(self._core.observation_fields)
        self.metadata = dict(self.metadata, render_fps=1.0 / self._core.tick_s)

    # gymnasium API -----------------------------------------------------
    def reset(self, seed=None, options=None):
        self._check_open()
        route_seed, repetition = self._seeds.episode(seed, options)
        if EnvBase is not object:  # pragma: no cover - gymnasium.Env seeds np_random
            super().reset(seed=seed)
        obs, _, _, _, info = self._core.reset(route_seed, repetition)[0]
        self.episode_route_seed = route_seed
        info["route_seed"] = route_seed
        return obs, info

    def step(self, action):
        self._check_open()
        if not self._core.running:
            raise RuntimeError("Env.step: call reset() first")
        if self._core.done:
            raise RuntimeError("Env.step: the episode is over; call reset()")
        return self._core.act(action)

    def render(self):
        """The first camera's RGB frame (H x W x 3, uint8), or None without a rig."""
        self._check_started("render")
        return self._core.video_frame()

    # forks (docs/python.md) ------------------------------------------------
    def fork(self):
        """A new, independent Env in exactly this one's state: driven as this
        one, it gives the same observations byte for byte."""
        self._check_open()
        twin = copy.copy(self)
        twin._core = self._core.fork()
        twin._seeds = RouteSeeds(self._seeds.next_seed)
        twin.metadata = dict(self.metadata)
        return twin

    def save_state(self):
        """The whole environment's state (an EnvState: opaque, it pickles)."""
        self._check_open()
        extra = {"next_seed": self._seeds.next_seed,
                 "episode_route_seed": getattr(self, "episode_route_seed", None)}
        return EnvState("Env", self._core.save_state(), extra)

    def load_state(self, state):
        """Puts this Env in a saved state (ValueError if it is not one of an
        Env of the same town, rig, traffic and options)."""
        self._check_open()
        state = checked(state, "Env")
        self._core.load_state(state.core)
        self._seeds.next_seed = int(state.extra["next_seed"])
        if state.extra["episode_route_seed"] is not None:
            self.episode_route_seed = state.extra["episode_route_seed"]

    # helpers -----------------------------------------------------------
    @property
    def max_ticks(self):
        """Steps after which the episode is truncated (the route's timeout or max_seconds)."""
        return self._core.max_ticks


    def _check_started(self, what):
        self._check_open()
        if not self._core.running:
            raise RuntimeError(f"Env.{what}: call reset() first")
