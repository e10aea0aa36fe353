"""The goal-conditioned environments: SB3's checker, the sparse reward, HER's relabelling."""

import numpy as np
import pytest
from stable_baselines3 import SAC, HerReplayBuffer
from stable_baselines3.common.env_checker import check_env

from tread_training.envs import GoalReachEnv, discrete_actions
from tread_training.features import RelativeGoalExtractor


@pytest.mark.parametrize("robot", ["first-order", "second-order", "segway", "unicycle1_v1", "unicycle2_v0"])
@pytest.mark.parametrize("discrete", [False, True])
def test_check_env_passes(robot, discrete):
    check_env(GoalReachEnv(robot, discrete=discrete), warn=True)


def test_reward_by_hand():
    env = GoalReachEnv("first-order")
    tol = env.task.tolerance_m
    achieved = np.array([[0.0, 0.0], [tol - 1e-9, 0.0], [0.0, tol + 1e-9], [3.0, 4.0]])
    desired = np.array([[0.0, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0]])
    np.testing.assert_array_equal(env.compute_reward(achieved, desired, {}), [0.0, 0.0, -1.0, -1.0])
    assert env.compute_reward(np.array([1.0, 1.0]), np.array([1.0, 1.1]), {}) == 0.0


def test_pose_goal_reward_by_hand():
    # dynobench's unicycles: a goal pose is reached when |position error| + 0.5 |heading error|
    # is within the tolerance (the file's tread:goal_weights)
    env = GoalReachEnv("unicycle1_v0")
    tol, w = env.task.tolerance_m, env.task.heading_weight
    assert w == 0.5

    def pose(x, y, th):
        return [x, y, np.cos(th), np.sin(th)]

    achieved = np.array([pose(0.0, 0.0, 0.0), pose(0.0, 0.0, 0.19), pose(0.0, 0.0, 0.21), pose(0.05, 0.0, 0.09), pose(0.05, 0.0, 0.11), pose(0.0, 0.0, 3.1)])
    desired = np.array([pose(0.0, 0.0, 0.0)] * 5 + [pose(0.0, 0.0, -3.1)])
    # the last pair is 0.083 rad apart across the wrap at pi
    np.testing.assert_array_equal(env.compute_reward(achieved, desired, {}), [0.0, 0.0, -1.0, 0.0, -1.0, 0.0])
    assert tol == 0.1


def test_pose_goals_carry_a_heading():
    env = GoalReachEnv("unicycle2_v0")
    headings = []
    for seed in range(50):
        obs, _ = env.reset(seed=seed)
        g = obs["desired_goal"]
        assert g.shape == (4,) and abs(np.hypot(g[2], g[3]) - 1.0) < 1e-12
        headings.append(np.arctan2(g[3], g[2]))
    # uniform over the circle: every quadrant is drawn
    assert len({int((h + np.pi) // (np.pi / 2)) for h in headings}) == 4


def test_start_is_the_origin_and_goal_within_range():
    env = GoalReachEnv("second-order")
    lo, hi = env.task.goal_distance_m
    for seed in range(20):
        obs, _ = env.reset(seed=seed)
        np.testing.assert_array_equal(obs["observation"][:4], [0.0, 0.0, 1.0, 0.0])
        assert lo <= np.linalg.norm(obs["desired_goal"]) <= hi
        assert np.all(np.abs(obs["observation"][4:]) <= 1.0)


def test_episode_does_not_end_on_success():
    env = GoalReachEnv("first-order")
    env.reset(seed=0, options={"goal": [0.5, 0.0]})
    successes, ends = [], []
    for _ in range(env.task.episode_decisions):
        _, r, term, trunc, info = env.step(np.array([0.0, 0.0]) if successes and successes[-1] else np.array([0.3, 0.3]))
        successes.append(info["is_success"])
        ends.append(term or trunc)
    assert any(successes) and not any(ends[:-1]) and ends[-1]


def test_discrete_actions_are_min_mid_max():
    t = discrete_actions(2)
    assert t.shape == (9, 2) and set(np.unique(t)) == {-1.0, 0.0, 1.0}


def test_her_relabels_with_future_achieved_goals_and_recomputes_rewards():
    env = GoalReachEnv("first-order")
    model = SAC(
        "MultiInputPolicy",
        env,
        replay_buffer_class=HerReplayBuffer,
        replay_buffer_kwargs=dict(n_sampled_goal=4, goal_selection_strategy="future"),
        policy_kwargs=dict(net_arch=[16], features_extractor_class=RelativeGoalExtractor, features_extractor_kwargs=dict(goal_scale=3.0)),
        learning_starts=10_000,
        seed=0,
        device="cpu",
    )
    model.learn(300)  # three episodes, no gradient step
    buf = model.replay_buffer
    n = buf.pos
    achieved = buf.next_observations["achieved_goal"][:n, 0]
    original = buf.observations["desired_goal"][:n, 0]
    batch = buf.sample(2000)
    obs, nxt = batch.observations, batch.next_observations
    desired = obs["desired_goal"].numpy()
    want = env.compute_reward(nxt["achieved_goal"].numpy(), desired, {})
    np.testing.assert_array_equal(batch.rewards.numpy().ravel(), want)
    relabelled = ~np.any(np.all(np.isclose(desired[:, None, :], original[None, :, :]), axis=2), axis=1)
    assert 0.6 < relabelled.mean() < 0.95  # 4 of 5 relabelled, by n_sampled_goal = 4
    # every relabelled goal is a later achieved goal of the same run
    for g, a in zip(desired[relabelled], nxt["achieved_goal"].numpy()[relabelled]):
        assert np.any(np.all(np.isclose(achieved, g), axis=1))
    assert (batch.rewards.numpy()[relabelled] == 0).mean() > (batch.rewards.numpy()[~relabelled] == 0).mean()


def test_goals_can_be_points_or_poses_whatever_the_robots_default():
    from tread_training.envs import TaskParams
    from tread_training.robots import load_robot

    u = load_robot("unicycle1_v1")
    assert TaskParams.default_for(u).pose_goals  # its file gives tread:goal_weights
    point = TaskParams.default_for(u, "point")
    assert not point.pose_goals and GoalReachEnv(u, point).observation_space["desired_goal"].shape == (2,)
    f = load_robot("first-order")
    assert not TaskParams.default_for(f).pose_goals
    pose = TaskParams.default_for(f, "pose")
    assert pose.heading_weight == 0.5 and GoalReachEnv(f, pose).observation_space["desired_goal"].shape == (4,)
    with pytest.raises(ValueError, match="goals is 'line'"):
        TaskParams.default_for(f, "line")
