"""The policy's input: the goal relative to the robot, and the robot's own velocities.

The environment's observations are in the episode's frame (`observation` = x, y, cos theta,
sin theta, velocity features; `achieved_goal` = x, y; `desired_goal` = the goal's x, y), which is
what Hindsight Experience Replay relabels. The networks never see that frame: a parameter-free
feature extractor turns the dictionary into the transformation-invariant vector

    [g_x / s, g_y / s, velocity features...]

where (g_x, g_y) is the goal in the robot's frame (x forward, y left), its length clipped to the
goal scale `s` (the largest training goal distance) with the direction kept. A pose goal (a task
with `heading_weight`: `achieved_goal`/`desired_goal` = x, y, cos theta, sin theta) adds the goal's
heading relative to the robot's, as (cos, sin), after the goal's position:

    [g_x / s, g_y / s, cos(theta_g - theta), sin(theta_g - theta), velocity features...]

That vector is the exported ONNX model's input, and what the Rust planner computes from a tree
node and a local goal.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

#: Number of leading entries of `observation` that hold the pose (x, y, cos theta, sin theta).
POSE_DIM = 4


def relative_goal_np(observation: np.ndarray, goal: np.ndarray, scale: float) -> np.ndarray:
    """Goal in the robot's frame, clipped to length `scale`, divided by `scale`; shape (n, 2)."""
    observation = np.atleast_2d(observation)
    goal = np.atleast_2d(goal)
    dx = goal[:, 0] - observation[:, 0]
    dy = goal[:, 1] - observation[:, 1]
    c, s = observation[:, 2], observation[:, 3]
    gx = c * dx + s * dy
    gy = -s * dx + c * dy
    norm = np.hypot(gx, gy)
    shrink = np.where(norm > scale, scale / np.maximum(norm, 1e-300), 1.0)
    return np.stack([gx * shrink / scale, gy * shrink / scale], axis=1)


def relative_heading_np(observation: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """(cos, sin) of the goal's heading minus the robot's, from goals (n, 3) = (x, y, theta);
    shape (n, 2)."""
    observation, goal = np.atleast_2d(observation), np.atleast_2d(goal)
    cg, sg = np.cos(goal[:, 2]), np.sin(goal[:, 2])
    c, s = observation[:, 2], observation[:, 3]
    return np.stack([cg * c + sg * s, sg * c - cg * s], axis=1)


def features_np(observation: np.ndarray, goal: np.ndarray, scale: float) -> np.ndarray:
    """The policy input for a batch of (observation, goal) pairs: goals (n, 2) are points, (n, 3)
    poses (x, y, theta); float32, shape (n, 2 [+ 2] + nv)."""
    observation, goal = np.atleast_2d(observation), np.atleast_2d(goal)
    parts = [relative_goal_np(observation, goal, scale)]
    if goal.shape[1] >= 3:
        parts.append(relative_heading_np(observation, goal))
    parts.append(observation[:, POSE_DIM:])
    return np.concatenate(parts, axis=1).astype(np.float32)


def robot_frame_features(goal_in_robot_frame: np.ndarray, velocity_features: np.ndarray, scale: float) -> np.ndarray:
    """The same vector from a goal already in the robot's frame (what the planner has): points
    (n, 2), or poses (n, 3) with the heading relative to the robot's."""
    g = np.atleast_2d(goal_in_robot_frame).astype(np.float64)
    n = len(g)
    obs = np.concatenate([np.zeros((n, 2)), np.ones((n, 1)), np.zeros((n, 1)), np.atleast_2d(velocity_features).reshape(n, -1)], axis=1)
    return features_np(obs, g, scale)


class RelativeGoalExtractor(BaseFeaturesExtractor):
    """SB3 feature extractor computing `features_np` in torch (no parameters)."""

    def __init__(self, observation_space: gym.spaces.Dict, goal_scale: float):
        obs_dim = observation_space["observation"].shape[0]
        #: goals are poses (x, y, cos theta, sin theta) rather than points (x, y)
        self.pose_goals = observation_space["desired_goal"].shape[0] == 4
        super().__init__(observation_space, features_dim=(4 if self.pose_goals else 2) + obs_dim - POSE_DIM)
        self.goal_scale = float(goal_scale)

    def forward(self, observations: dict[str, torch.Tensor]) -> torch.Tensor:
        o = observations["observation"]
        g = observations["desired_goal"]
        dx = g[:, 0] - o[:, 0]
        dy = g[:, 1] - o[:, 1]
        c, s = o[:, 2], o[:, 3]
        gx = c * dx + s * dy
        gy = -s * dx + c * dy
        norm = torch.sqrt(gx * gx + gy * gy)
        shrink = torch.where(norm > self.goal_scale, self.goal_scale / norm.clamp_min(1e-30), torch.ones_like(norm))
        rel = torch.stack([gx * shrink, gy * shrink], dim=1) / self.goal_scale
        if not self.pose_goals:
            return torch.cat([rel, o[:, POSE_DIM:]], dim=1)
        cg, sg = g[:, 2], g[:, 3]
        heading = torch.stack([cg * c + sg * s, sg * c - cg * s], dim=1)
        return torch.cat([rel, heading, o[:, POSE_DIM:]], dim=1)


def features_of_states(dyn, states: np.ndarray, goals: np.ndarray, scale: float) -> np.ndarray:
    """Policy features of world-frame states and goals (points (n, 2) or poses (n, 3))."""
    pose = dyn.pose(states)
    c, s = np.cos(pose[:, 2]), np.sin(pose[:, 2])
    dx, dy = goals[:, 0] - pose[:, 0], goals[:, 1] - pose[:, 1]
    rel = [c * dx + s * dy, -s * dx + c * dy]
    if goals.shape[1] >= 3:
        rel.append(goals[:, 2] - pose[:, 2])
    return robot_frame_features(np.stack(rel, axis=1), dyn.velocity_features(states), scale)
