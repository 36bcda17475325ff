"""``dreamtown.VectorEnv``: N episodes stepped at once, with gymnasium 1.x's
vector API.

The N environments are ``Env``'s C++ cores, stepped as one batch on C++
worker threads with the GIL released for the whole batch; each observation
field comes stacked, ``(N, ...)``. Environment i runs on worker ``i %
threads``, whose thread renders on its own EGL context: the frames are the
ones N separate ``Env`` would give (docs/python.md).
"""

import numpy as np

from . import _core
from .env import Closable, core_arguments
from .spaces import VectorEnvBase, batch_space, box, observation_space_of

try:  # pragma: no cover - depends on the machine
    from gymnasium.vector import AutoresetMode as _AutoresetMode
    _MODES = {"next_step": _AutoresetMode.NEXT_STEP, "disabled": _AutoresetMode.DISABLED}
except ImportError:  # pragma: no cover
    _MODES = {"next_step": "NextStep", "disabled": "Disabled"}


class VectorEnv(Closable, VectorEnvBase):
    """``num_envs`` independent episodes, every other argument as ``Env``'s.

    ``reset(seed=S)`` starts episode i on route seed S + i (a list gives each
    its own); ``reset()`` without a seed, and every autoreset, gives
    environment i the seed ``num_envs`` after its previous one, so no two
    environments run the same route. ``autoreset_mode`` is gymnasium's:
    ``"next_step"`` (an episode that ended is reset by the next ``step``,
    which ignores its action and returns the new episode's first observation
    with reward 0) or ``"disabled"`` (``reset(options={"reset_mask": m})``
    resets the environments where ``m`` is true). ``threads`` is the number
    of worker threads (None: one per core, at most ``num_envs``).
    """

    def __init__(self, num_envs=2, town="Metro", weather="WetSunset", rig="front",
                 route_seed=0, route_length_m=(500, 2000), vehicles=40, walkers=60,
                 jaywalkers=0.1, parked_per_km=0, max_seconds=None, privileged=False,
                 expert=None, render_mode=None, threads=None, autoreset_mode="next_step"):
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode: {render_mode!r}; valid: None, 'rgb_array'")
        if autoreset_mode not in _MODES:
            raise ValueError(f"autoreset_mode: {autoreset_mode!r}; valid: {sorted(_MODES)}")
        try:
            n = int(num_envs)
        except (TypeError, ValueError):
            raise ValueError(f"num_envs: give a number of environments, got {num_envs!r}") from None
        self._core = _core.VectorCore(
            core_arguments(town, weather, rig, route_length_m, vehicles, walkers, jaywalkers,
                           parked_per_km, max_seconds, privileged, expert),
            num_envs=n, threads=0 if threads is None else int(threads))
        self.num_envs = n
        self.town, self.weather, self.rig = town, weather, rig
        self.privileged, self.expert = bool(privileged), expert
        self.render_mode = render_mode
        self.autoreset_mode = autoreset_mode
        self.route_seed = int(route_seed)
        self._next = [self.route_seed + i for i in range(n)]
        self.episode_route_seeds = np.full(n, -1, dtype=np.int64)
        self._ended = np.zeros(n, dtype=bool)
        self._running = False
        self._closed = False
        self.single_action_space = box(low=[-1.0, -1.0], high=[1.0, 1.0], shape=(2,),
                                       dtype=np.float32)
        self.action_space = batch_space(self.single_action_space, n)
        self.single_observation_space = observation_space_of(self._core.observation_fields)
        self.observation_space = batch_space(self.single_observation_space, n)
        self.metadata = {"render_modes": ["rgb_array"], "render_fps": 1.0 / self._core.tick_s,
                         "autoreset_mode": _MODES[autoreset_mode]}

    @property
    def threads(self):
        """The worker threads that step the environments."""
        return self._core.workers

    def _seed_for(self, i):
        s = self._next[i]
        self._next[i] = s + self.num_envs
        self.episode_route_seeds[i] = s
        return s

    def reset(self, seed=None, options=None):
        self._check_open()
        options = dict(options or {})
        unknown = set(options) - {"repetition", "reset_mask"}
        if unknown:
            raise ValueError(f"reset options: unknown keys {sorted(unknown)}; "
                             "valid: repetition, reset_mask")
        n = self.num_envs
        mask = np.ones(n, dtype=bool)
        if "reset_mask" in options:
            mask = np.asarray(options["reset_mask"])
            if mask.shape != (n,) or mask.dtype != bool:
                raise ValueError(f"reset_mask: a bool array of shape ({n},), got "
                                 f"{mask.dtype} {mask.shape}")
            if not self._running and not mask.all():
                raise ValueError("reset_mask: the first reset resets every environment")
        if seed is not None:
            seeds = [int(seed) + i for i in range(n)] if np.ndim(seed) == 0 else list(seed)
            if len(seeds) != n:
                raise ValueError(f"seed: one int, or {n} of them; got {len(seeds)}")
            for i in range(n):
                if mask[i] and seeds[i] is not None:
                    self._next[i] = int(seeds[i])
        repetition = int(options.get("repetition", 0))
        ops = [("reset", self._seed_for(i), repetition) if mask[i] else None for i in range(n)]
        obs, _, _, _, infos = self._core.run(ops)
        self._running = True
        self._ended[mask] = False
        infos["route_seed"] = self.episode_route_seeds.copy()
        infos["_route_seed"] = mask.copy()
        return obs, infos

    def step(self, actions):
        self._check_open()
        if not self._running:
            raise RuntimeError("VectorEnv.step: call reset() first")
        n = self.num_envs
        a = np.asarray(actions)
        if a.shape != (n, 2):
            raise ValueError(f"actions: expected shape ({n}, 2) ([acceleration, steering] per "
                             f"environment), got {a.shape}")
        autoreset = self.autoreset_mode == "next_step"
        if not autoreset and self._ended.any():
            raise RuntimeError(
                f"VectorEnv.step: environments {np.flatnonzero(self._ended).tolist()} have "
                "ended; reset them with reset(options={'reset_mask': ...})")
        ops = [("reset", self._seed_for(i), 0) if self._ended[i] else ("step", a[i])
               for i in range(n)]
        reset = self._ended.copy()
        obs, rewards, terms, truncs, infos = self._core.run(ops)
        rewards[reset] = 0.0
        terms[reset] = False
        truncs[reset] = False
        if reset.any():  # the new episodes' route seeds, as Env's reset info has them
            infos["route_seed"] = self.episode_route_seeds.copy()
            infos["_route_seed"] = reset
        self._ended = terms | truncs
        return obs, rewards, terms, truncs, infos

    def render(self):
        """Each environment's first camera frame (H x W x 3, uint8), or Nones without a rig."""
        self._check_open()
        if not self._running:
            return None
        return self._core.video_frames()

    def __repr__(self):
        return f"VectorEnv(num_envs={self.num_envs}, town={self.town!r}, rig={self.rig!r})"
