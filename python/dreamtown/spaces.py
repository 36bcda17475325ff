"""Observation and action spaces. gymnasium is not a Debian package: where it
is importable the spaces are ``gymnasium.spaces`` objects; otherwise these
small stand-ins with the same attributes (shape, dtype, low, high, spaces,
sample(), contains())."""

import numpy as np

try:  # pragma: no cover - depends on the machine
    import gymnasium as _gym
except ImportError:  # pragma: no cover
    _gym = None


class Box:
    """An array of a fixed shape and dtype within [low, high]."""

    def __init__(self, low, high, shape, dtype):
        self.shape = tuple(shape)
        self.dtype = np.dtype(dtype)
        self.low = np.broadcast_to(np.asarray(low, self.dtype), self.shape)
        self.high = np.broadcast_to(np.asarray(high, self.dtype), self.shape)
        self._rng = np.random.default_rng()

    def seed(self, seed=None):
        self._rng = np.random.default_rng(seed)

    def sample(self):
        if self.dtype.kind == "f":
            lo = np.maximum(self.low, -1e6)
            hi = np.minimum(self.high, 1e6)
            return self._rng.uniform(lo, hi).astype(self.dtype)
        return self._rng.integers(self.low, self.high, endpoint=True,
                                  dtype=self.dtype)

    def contains(self, x):
        x = np.asarray(x)
        return (x.shape == self.shape and np.can_cast(x.dtype, self.dtype)
                and bool(np.all(x >= self.low)) and bool(np.all(x <= self.high)))

    def __contains__(self, x):
        return self.contains(x)

    def __repr__(self):
        return f"Box({self.shape}, {self.dtype})"


class Dict:
    """A dict of spaces."""

    def __init__(self, spaces):
        self.spaces = dict(spaces)

    def __getitem__(self, key):
        return self.spaces[key]

    def keys(self):
        return self.spaces.keys()

    def items(self):
        return self.spaces.items()

    def seed(self, seed=None):
        for i, s in enumerate(self.spaces.values()):
            s.seed(None if seed is None else seed + i)

    def sample(self):
        return {k: s.sample() for k, s in self.spaces.items()}

    def contains(self, x):
        return (isinstance(x, dict) and x.keys() == self.spaces.keys()
                and all(s.contains(x[k]) for k, s in self.spaces.items()))

    def __contains__(self, x):
        return self.contains(x)

    def __repr__(self):
        return "Dict(" + ", ".join(f"{k}: {v}" for k, v in self.spaces.items()) + ")"


def box(low, high, shape, dtype):
    if _gym is not None:  # pragma: no cover
        return _gym.spaces.Box(low=low, high=high, shape=tuple(shape),
                               dtype=np.dtype(dtype))
    return Box(low, high, shape, dtype)


def dict_space(spaces):
    if _gym is not None:  # pragma: no cover
        return _gym.spaces.Dict(spaces)
    return Dict(spaces)


_BOUNDS = {np.dtype(np.uint8): (0, 255), np.dtype(np.uint16): (0, 65535),
           np.dtype(np.uint32): (0, 2 ** 32 - 1)}


def space_of(obs):
    """The space an observation (nested dict of arrays) lives in."""
    if isinstance(obs, dict):
        return dict_space({k: space_of(v) for k, v in obs.items()})
    a = np.asarray(obs)
    lo, hi = _BOUNDS.get(a.dtype, (-np.inf, np.inf))
    return box(lo, hi, a.shape, a.dtype)
