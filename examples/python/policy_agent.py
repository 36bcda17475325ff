"""policy.Policy as a dreamtown agent: for dreamtown.evaluate and for

    build/dreamtown eval --agent python:examples/python/policy_agent.py:PolicyAgent

(the CLI makes the class without arguments: the weights come from
$DREAMTOWN_POLICY, default policy.pt).
"""

import os
import sys

import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from policy import Policy, preprocess  # noqa: E402


class PolicyAgent:
    sensors = {"rig": "front", "privileged": False, "expert": None}

    def __init__(self, path=None):
        path = path or os.environ.get("DREAMTOWN_POLICY", "policy.pt")
        self.model = Policy()
        self.model.load_state_dict(torch.load(path)["model"])
        self.model.eval()
        torch.set_num_threads(max(1, os.cpu_count() or 1))

    def reset(self, info):
        pass

    @torch.no_grad()
    def act(self, obs):
        rgb = torch.from_numpy(np.array(obs["cameras"]["front"]["rgb"]))[None]
        route = torch.from_numpy(np.array(obs["route_map"]))[None]
        speed = torch.tensor([float(obs["ego"]["speed"])])
        out = self.model(*preprocess(rgb, route, speed))[0]
        return out.numpy().astype(np.float32)
