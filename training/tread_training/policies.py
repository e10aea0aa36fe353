"""The deterministic part of a trained SB3 model as a plain torch module: features -> action.

This is exactly what the ONNX file holds, and what the evaluation runs. SB3's `predict` on the
environment's dictionary observation gives the same actions (a test checks it to 1e-5 through
ONNX Runtime), because the feature extractor has no parameters and the action space is [-1, 1]^m.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from .envs import discrete_actions


class SacActor(nn.Module):
    """SAC's deterministic action: tanh of the Gaussian mean."""

    def __init__(self, model):
        super().__init__()
        actor = model.policy.actor
        self.latent = actor.latent_pi
        self.mu = actor.mu

    def forward(self, features: torch.Tensor) -> torch.Tensor:
        return torch.tanh(self.mu(self.latent(features)))


class Td3Actor(nn.Module):
    """TD3's actor (its last layer is already a tanh)."""

    def __init__(self, model):
        super().__init__()
        self.mu = model.policy.actor.mu

    def forward(self, features: torch.Tensor) -> torch.Tensor:
        return self.mu(features)


class DqnActor(nn.Module):
    """DQN's greedy action, looked up in the 3^m table of min/mid/max actions."""

    def __init__(self, model, control_dim: int):
        super().__init__()
        self.q = model.policy.q_net.q_net
        self.register_buffer("table", torch.tensor(discrete_actions(control_dim)))

    def forward(self, features: torch.Tensor) -> torch.Tensor:
        index = torch.argmax(self.q(features), dim=1)
        return self.table[index]


def actor_of(model, algo: str, control_dim: int) -> nn.Module:
    """The deterministic actor of a trained model of algorithm `algo` (sac, td3, dqn)."""
    if algo == "sac":
        m: nn.Module = SacActor(model)
    elif algo == "td3":
        m = Td3Actor(model)
    elif algo == "dqn":
        m = DqnActor(model, control_dim)
    else:
        raise ValueError(f"unknown algorithm {algo!r}")
    return m.eval()


def as_policy(module: nn.Module):
    """A numpy callable (features -> actions) around a torch module."""

    @torch.no_grad()
    def run(features: np.ndarray) -> np.ndarray:
        x = torch.as_tensor(np.asarray(features, dtype=np.float32))
        return module(x).numpy().astype(np.float64)

    return run
