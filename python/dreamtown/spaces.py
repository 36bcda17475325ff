"""Observation and action spaces. gymnasium is not a Debian package: where it
is importable the spaces are ``gymnasium.spaces`` objects and the environments
``gymnasium.Env`` and ``gymnasium.vector.VectorEnv``; otherwise these small
stand-ins with the same attributes (shape, dtype, low, high, spaces,
feature_space, sample(), contains())."""

import numpy as np

try:  # pragma: no cover - depends on the machine
    import gymnasium as _gym
except ImportError:  # pragma: no cover
    _gym = None

EnvBase = object if _gym is None else _gym.Env
VectorEnvBase = object if _gym is None else _gym.vector.VectorEnv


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
            return np.asarray(self._rng.uniform(lo, hi), self.dtype)
        return np.asarray(self._rng.integers(self.low, self.high, endpoint=True,
                                             dtype=self.dtype))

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


class Sequence:
    """A varying number of elements of ``feature_space``; with ``stack`` they are
    one array of shape (n, *feature_space.shape), as gymnasium's
    ``Sequence(feature_space, stack=True)``."""

    def __init__(self, feature_space, stack=False):
        self.feature_space = feature_space
        self.stack = bool(stack)
        self.shape = None
        self.dtype = None
        self._rng = np.random.default_rng()

    def seed(self, seed=None):
        self._rng = np.random.default_rng(seed)
        self.feature_space.seed(None if seed is None else seed + 1)

    def sample(self):
        items = [self.feature_space.sample() for _ in range(self._rng.geometric(0.25))]
        return np.stack(items) if self.stack else tuple(items)

    def contains(self, x):
        if self.stack:
            x = np.asarray(x)
            return x.ndim > 0 and all(self.feature_space.contains(row) for row in x)
        return isinstance(x, tuple) and all(self.feature_space.contains(e) for e in x)

    def __contains__(self, x):
        return self.contains(x)

    def __repr__(self):
        return f"Sequence({self.feature_space}, stack={self.stack})"


def box(low, high, shape, dtype):
    if _gym is not None:  # pragma: no cover
        return _gym.spaces.Box(low=low, high=high, shape=tuple(shape),
                               dtype=np.dtype(dtype))
    return Box(low, high, shape, dtype)


def dict_space(spaces):
    """A Dict space keeping the order of ``spaces`` (gymnasium sorts a plain
    dict's keys, not a list of pairs)."""
    if _gym is not None:  # pragma: no cover
        return _gym.spaces.Dict(list(dict(spaces).items()))
    return Dict(spaces)


def sequence(feature_space):
    """Stacked rows of ``feature_space``: one array of shape (n, *its shape)."""
    if _gym is not None:  # pragma: no cover
        return _gym.spaces.Sequence(feature_space, stack=True)
    return Sequence(feature_space, stack=True)


def bounds(dtype):
    """(low, high) of an observation field: an integer dtype's whole range,
    -inf..inf for floats."""
    dtype = np.dtype(dtype)
    if dtype.kind in "ui":
        info = np.iinfo(dtype)
        return info.min, info.max
    if dtype.kind == "b":
        return False, True
    return -np.inf, np.inf


def field_space(dtype, shape, rows_vary):
    """The space of one observation field; ``rows_vary``: its first dimension
    changes between episodes, so it is a stacked Sequence of its rows."""
    lo, hi = bounds(dtype)
    shape = tuple(shape)
    if rows_vary:
        return sequence(box(lo, hi, shape[1:], dtype))
    return box(lo, hi, shape, dtype)


def observation_space_of(fields):
    """The nested Dict space of observations with these fields: (name, dtype,
    shape, rows_vary) as ``EnvCore.observation_fields``, '/' nesting names."""
    tree = {}
    for name, dtype, shape, rows_vary in fields:
        *parents, leaf = name.split("/")
        node = tree
        for part in parents:
            node = node.setdefault(part, {})
            if not isinstance(node, dict):
                raise ValueError(f"observation field {name!r}: {part!r} is a field")
        if leaf in node:
            raise ValueError(f"observation field {name!r} given twice")
        node[leaf] = field_space(dtype, shape, rows_vary)

    def nested(node):
        return dict_space({k: nested(v) if isinstance(v, dict) else v
                           for k, v in node.items()})

    return nested(tree)


class Tuple:
    """A tuple of spaces (a batch of Sequence spaces)."""

    def __init__(self, spaces):
        self.spaces = tuple(spaces)
        self.shape = None
        self.dtype = None

    def __getitem__(self, i):
        return self.spaces[i]

    def __len__(self):
        return len(self.spaces)

    def seed(self, seed=None):
        for i, s in enumerate(self.spaces):
            s.seed(None if seed is None else seed + i)

    def sample(self):
        return tuple(s.sample() for s in self.spaces)

    def contains(self, x):
        return (isinstance(x, tuple) and len(x) == len(self.spaces)
                and all(s.contains(e) for s, e in zip(self.spaces, x)))

    def __contains__(self, x):
        return self.contains(x)

    def __repr__(self):
        return "Tuple(" + ", ".join(map(repr, self.spaces)) + ")"


def batch_space(space, n):
    """The space of ``n`` stacked observations of ``space``, as gymnasium's
    ``batch_space``: a Box gains a leading dimension n, a Dict is batched key
    by key, a Sequence (rows that vary) becomes a Tuple of n of them."""
    if _gym is not None:  # pragma: no cover
        return _gym.vector.utils.batch_space(space, n)
    if isinstance(space, Box):
        return Box(np.broadcast_to(space.low, (n, *space.shape)),
                   np.broadcast_to(space.high, (n, *space.shape)), (n, *space.shape),
                   space.dtype)
    if isinstance(space, Dict):
        return Dict({k: batch_space(s, n) for k, s in space.items()})
    if isinstance(space, Sequence):
        return Tuple([Sequence(space.feature_space, space.stack) for _ in range(n)])
    raise TypeError(f"batch_space: cannot batch {space!r}")
