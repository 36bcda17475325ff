"""The smallest agents: a constant one and a random one.

    build/dreamtown eval --agent python:examples/python/simple_agents.py:Constant,expert:rrtconnect \\
        --suite test-short --repetitions 1
"""

import numpy as np


class Constant:
    """Gentle throttle, wheel straight; no cameras needed."""
    sensors = {"rig": None}

    def act(self, obs):
        return np.array([0.4, 0.0], np.float32)


class Random:
    """Uniform [acceleration, steering], seeded per episode."""
    sensors = {"rig": None}

    def reset(self, info):
        self.rng = np.random.default_rng(int(info["route_length_m"] * 1000))

    def act(self, obs):
        return self.rng.uniform(-1, 1, 2).astype(np.float32)
