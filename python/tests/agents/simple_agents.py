"""Agents for the tests of evaluate() and `eval --agent python:...`."""

import numpy as np


class Constant:
    """Half throttle, straight on, no cameras."""
    sensors = {"rig": None}

    def reset(self, info):
        self.info = info

    def act(self, obs):
        assert "route_map" in obs and "cameras" not in obs
        return np.array([0.5, 0.0], np.float32)


class ExpertCopy:
    """Drives with the privileged expert's control, fed back."""
    sensors = {"rig": None, "expert": "rrtconnect"}

    def act(self, obs):
        c = obs["expert"]["control"]
        return {"throttle": c[0], "brake": c[1], "steer": c[2]}


class Camera:
    """Looks at the front camera: brakes when the image is dark."""

    def act(self, obs):
        rgb = obs["cameras"]["front"]["rgb"]
        return np.array([0.3 if rgb.mean() > 20 else -1.0, 0.0], np.float32)


class Raises:
    sensors = {"rig": None}

    def reset(self, info):
        self.n = 0

    def act(self, obs):
        self.n += 1
        if self.n > 5:
            raise RuntimeError("my model broke")
        return np.array([0.5, 0.0], np.float32)


class ReturnsNaN:
    sensors = {"rig": None}

    def act(self, obs):
        return np.array([np.nan, 0.0], np.float32)


class WrongShape:
    sensors = {"rig": None}

    def act(self, obs):
        return np.zeros(3, np.float32)


class BadSensors:
    sensors = {"rig": None, "lidar": True}

    def act(self, obs):
        return np.zeros(2, np.float32)
