"""A small action-conditioned BEV predictor, and its adapter for
``dreamtown.evaluate_world_model`` (docs/python.md, "Your world model").

The predictor sees the current BEV label (privileged: the Env's
``obs["bev"]["label"]``, its 8 class bits max-pooled to 48 x 48) and the
action the car holds over the next step, and predicts the next step's class
probabilities; it imagines T steps by feeding its own prediction back.
Train it with train_world_model.py, score it with score_world_model.py.
"""

import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F

CLASSES, SIZE, GRID = 8, 192, 48  # label classes, label side, the model's side


def planes(bits):
    """(..., 192, 192) uint8 class bits -> (..., 8, 48, 48) float in {0, 1}."""
    x = torch.from_numpy(np.array(bits, dtype=np.int32))  # a copy: observations are read-only
    p = torch.stack([(x >> k) & 1 for k in range(CLASSES)], dim=-3).float()
    lead = p.shape[:-3]
    p = F.max_pool2d(p.reshape(-1, CLASSES, SIZE, SIZE), SIZE // GRID)
    return p.reshape(*lead, CLASSES, GRID, GRID)


class Predictor(nn.Module):
    """Next-step class logits (B, 8, 48, 48) from the current class
    probabilities (B, 8, 48, 48) and the action (B, 2) held over the step."""

    def __init__(self, width=32):
        super().__init__()
        self.net = nn.Sequential(
            nn.Conv2d(CLASSES + 2, width, 5, padding=2), nn.ReLU(),
            nn.Conv2d(width, width, 5, padding=2), nn.ReLU(),
            nn.Conv2d(width, CLASSES, 3, padding=1))

    def forward(self, probs, action):
        a = action[:, :, None, None].expand(-1, -1, GRID, GRID)
        # A residual on the current picture's logits: standing still is easy.
        return torch.logit(probs.clamp(0.02, 0.98)) + self.net(torch.cat([probs, a], 1))

    def roll(self, probs, actions):
        """(B, 8, G, G), (B, T, 2) -> probabilities (B, T, 8, G, G), each step fed back."""
        out = []
        for t in range(actions.shape[1]):
            probs = torch.sigmoid(self(probs, actions[:, t]))
            out.append(probs)
        return torch.stack(out, 1)


class ConvWorldModel:
    """The trained Predictor as a world model: it watches (the expert drives)
    and imagines each branch from the BEV it last observed."""

    sensors = {"rig": None, "privileged": True}
    hz = 5.0  # the dataset's model rate (sequences at 5 Hz)

    def __init__(self, path):
        saved = torch.load(path, map_location="cpu")
        self.model = Predictor(saved["args"]["width"])
        self.model.load_state_dict(saved["model"])
        self.model.eval()
        self.now = None

    def reset(self, info):
        self.now = None

    def observe(self, obs):
        self.now = planes(obs["bev"]["label"])[None]

    def imagine(self, actions):
        # Rolls a copy: self.now, the model's only state, stays as it was.
        with torch.no_grad():
            a = torch.as_tensor(actions, dtype=torch.float32)[None]
            probs = self.model.roll(self.now.clone(), a)[0]  # (T, 8, G, G)
            up = F.interpolate(probs, scale_factor=SIZE // GRID, mode="nearest")
        return up.numpy().astype(np.float32)
