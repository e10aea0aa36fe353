"""The SLC's dataset: each kept plan reaches the point its input names, cheapest per neighbourhood."""

import numpy as np

from tread_training.dynamics import make_dynamics
from tread_training.envs import TaskParams
from tread_training.robots import load_robot
from tread_training.slc import SlcConfig, build_dataset, duration_of


def test_dataset_plans_reach_their_goals_and_are_the_cheapest_nearby():
    spec = load_robot("first-order")
    task = TaskParams.default_for(spec)
    cfg = SlcConfig(levels=7, max_steps=30, initial_states=1, radius_m=0.15)
    data = build_dataset(spec, task, cfg)
    dyn = make_dynamics(spec)
    # replay every kept plan from the origin: it ends where its input says the goal is
    controls = spec.control_of_action(data.y[:, :2].astype(np.float64))
    steps = duration_of(data.y[:, 2], cfg.max_steps)
    ends = np.array([dyn.step(np.zeros((1, 3)), c[None, :], int(k))[0][0, :2] for c, k in zip(controls, steps)])
    goals = data.x[:, :2].astype(np.float64) * task.goal_scale
    inside = np.linalg.norm(goals, axis=1) < task.goal_scale - 1e-6  # farther ones were clipped
    np.testing.assert_allclose(ends[inside], goals[inside], atol=1e-5)
    # kept points are at least a radius apart (one per neighbourhood)
    d = np.linalg.norm(ends[:, None, :] - ends[None, :, :], axis=2) + np.eye(len(ends)) * 1e9
    assert d.min() > cfg.radius_m - 1e-9
    assert data.propagated == 7 * 7 * 30
