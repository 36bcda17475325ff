"""A small behaviour-cloning policy for dreamtown, in PyTorch.

It reads what MILE reads, the front camera, the route map and the speed, as
``dreamtown.Env`` observes them and as ``dreamtown.data.Sequences`` reads them
from a collected dataset (the same fields, shapes and dtypes), and outputs
the expert's [acceleration, steering].
"""

import torch
from torch import nn
import torch.nn.functional as F

IMAGE = (80, 208)  # the camera (320 x 832) area-resized, as the C++ tiny preset


def preprocess(rgb, route_map, speed):
    """Batched tensors from uint8 rgb (B, H, W, 3), route map (B, 64, 64), speed (B,)."""
    x = rgb.permute(0, 3, 1, 2).float() / 255.0
    x = F.interpolate(x, size=IMAGE, mode="area")
    r = route_map.float().unsqueeze(1) / 255.0
    s = speed.float().reshape(-1, 1) / 10.0
    return x, r, s


class Policy(nn.Module):
    def __init__(self):
        super().__init__()
        self.camera = nn.Sequential(
            nn.Conv2d(3, 24, 5, stride=2, padding=2), nn.ReLU(),
            nn.Conv2d(24, 32, 3, stride=2, padding=1), nn.ReLU(),
            nn.Conv2d(32, 48, 3, stride=2, padding=1), nn.ReLU(),
            nn.Conv2d(48, 128, 3, stride=2, padding=1), nn.ReLU(),
            nn.AdaptiveAvgPool2d((2, 6)), nn.Flatten())
        self.route = nn.Sequential(
            nn.Conv2d(1, 16, 5, stride=2, padding=2), nn.ReLU(),
            nn.Conv2d(16, 32, 3, stride=2, padding=1), nn.ReLU(),
            nn.AdaptiveAvgPool2d((4, 4)), nn.Flatten())
        self.head = nn.Sequential(
            nn.Linear(128 * 12 + 32 * 16 + 1, 256), nn.ReLU(),
            nn.Linear(256, 2), nn.Tanh())

    def forward(self, image, route, speed):
        return self.head(torch.cat([self.camera(image), self.route(route), speed], dim=1))
