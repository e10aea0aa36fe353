"""The policy input: invariant to the robot's pose, clipped, the same in numpy and torch."""

import math

import numpy as np
import torch

from tread_training.envs import GoalReachEnv
from tread_training.features import RelativeGoalExtractor, features_np, robot_frame_features


def test_goal_in_the_robot_frame_by_hand():
    # robot at (1, 1) facing +y; goal at (1, 2): one metre straight ahead
    obs = np.array([[1.0, 1.0, 0.0, 1.0]])
    np.testing.assert_allclose(features_np(obs, np.array([[1.0, 2.0]]), 3.0), [[1 / 3, 0.0]], atol=1e-7)
    # goal at (0, 1): one metre to the right, i.e. y = -1 in the robot frame
    np.testing.assert_allclose(features_np(obs, np.array([[2.0, 1.0]]), 3.0), [[0.0, -1 / 3]], atol=1e-7)
    # far goal: clipped to the scale, direction kept
    np.testing.assert_allclose(features_np(obs, np.array([[1.0, 31.0]]), 3.0), [[1.0, 0.0]], atol=1e-7)


def test_features_are_invariant_to_moving_robot_and_goal_together():
    rng = np.random.default_rng(1)
    for _ in range(100):
        x, y, th = rng.uniform(-10, 10), rng.uniform(-10, 10), rng.uniform(-math.pi, math.pi)
        g = rng.uniform(-3, 3, size=2)
        obs = np.array([[x, y, math.cos(th), math.sin(th), 0.2, -0.1]])
        world_goal = np.array([[x + math.cos(th) * g[0] - math.sin(th) * g[1], y + math.sin(th) * g[0] + math.cos(th) * g[1]]])
        np.testing.assert_allclose(features_np(obs, world_goal, 4.0), robot_frame_features(g, [0.2, -0.1], 4.0), atol=1e-6)


def test_torch_extractor_equals_numpy():
    env = GoalReachEnv("second-order")
    ext = RelativeGoalExtractor(env.observation_space, goal_scale=env.task.goal_scale)
    rng = np.random.default_rng(2)
    th = rng.uniform(-math.pi, math.pi, 200)
    obs = np.stack([rng.uniform(-5, 5, 200), rng.uniform(-5, 5, 200), np.cos(th), np.sin(th), rng.uniform(-1, 1, 200), rng.uniform(-1, 1, 200)], axis=1)
    goal = rng.uniform(-8, 8, size=(200, 2))
    got = ext({"observation": torch.tensor(obs), "desired_goal": torch.tensor(goal), "achieved_goal": torch.tensor(obs[:, :2])})
    np.testing.assert_allclose(got.numpy(), features_np(obs, goal, env.task.goal_scale), atol=1e-6)


def test_pose_goal_heading_by_hand():
    # robot at the origin facing +y; goal 1 m ahead facing -x: a quarter turn left of the robot
    obs = np.array([[0.0, 0.0, 0.0, 1.0]])
    goal = np.array([[0.0, 1.0, math.pi]])
    np.testing.assert_allclose(features_np(obs, goal, 3.0), [[1 / 3, 0.0, 0.0, 1.0]], atol=1e-7)


def test_pose_goal_features_are_invariant_to_moving_robot_and_goal_together():
    rng = np.random.default_rng(4)
    for _ in range(100):
        x, y, th = rng.uniform(-10, 10), rng.uniform(-10, 10), rng.uniform(-math.pi, math.pi)
        g = np.array([rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-math.pi, math.pi)])  # in the robot frame
        obs = np.array([[x, y, math.cos(th), math.sin(th), 0.3, 0.1]])
        world = np.array([[x + math.cos(th) * g[0] - math.sin(th) * g[1], y + math.sin(th) * g[0] + math.cos(th) * g[1], th + g[2]]])
        got = features_np(obs, world, 3.0)
        np.testing.assert_allclose(got, robot_frame_features(g, [0.3, 0.1], 3.0), atol=1e-6)
        np.testing.assert_allclose(got[0, 2:4], [math.cos(g[2]), math.sin(g[2])], atol=1e-6)


def test_torch_extractor_equals_numpy_for_pose_goals():
    env = GoalReachEnv("unicycle2_v0")
    assert env.task.pose_goals
    ext = RelativeGoalExtractor(env.observation_space, goal_scale=env.task.goal_scale)
    rng = np.random.default_rng(5)
    th, gth = rng.uniform(-math.pi, math.pi, 200), rng.uniform(-math.pi, math.pi, 200)
    obs = np.stack([rng.uniform(-5, 5, 200), rng.uniform(-5, 5, 200), np.cos(th), np.sin(th), rng.uniform(-1, 1, 200), rng.uniform(-1, 1, 200)], axis=1)
    xy = rng.uniform(-8, 8, size=(200, 2))
    desired = np.concatenate([xy, np.cos(gth)[:, None], np.sin(gth)[:, None]], axis=1)
    got = ext({"observation": torch.tensor(obs), "desired_goal": torch.tensor(desired), "achieved_goal": torch.tensor(desired)})
    want = features_np(obs, np.concatenate([xy, gth[:, None]], axis=1), env.task.goal_scale)
    np.testing.assert_allclose(got.numpy(), want, atol=1e-6)
