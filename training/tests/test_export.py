"""ONNX export: the ONNX file gives SB3's deterministic `predict`, through ONNX Runtime."""

import numpy as np
import onnxruntime as ort
import pytest

from tread_training.envs import GoalReachEnv
from tread_training.export import export_onnx
from tread_training.features import features_np
from tread_training.policies import actor_of
from tread_training.train import Config, make_model


def random_observations(env, n, rng):
    th = rng.uniform(-np.pi, np.pi, n)
    vel = rng.uniform(-1, 1, size=(n, env.dyn.velocity_dim))
    obs = np.concatenate([rng.uniform(-5, 5, (n, 2)), np.cos(th)[:, None], np.sin(th)[:, None], vel], axis=1)
    goal = obs[:, :2] + rng.uniform(-4, 4, (n, 2))
    return obs, goal


@pytest.mark.parametrize("algo", ["sac", "td3", "dqn"])
@pytest.mark.parametrize("robot", ["first-order", "second-order"])
def test_onnx_matches_sb3_predict(tmp_path, algo, robot):
    env = GoalReachEnv(robot, discrete=(algo == "dqn"))
    cfg = Config("test", steps=400, eval_every=400, eval_trials=1, net_arch=(32, 32), learning_starts=200)
    model = make_model(algo, env, cfg, seed=0)
    model.learn(400)  # some gradient steps, so the weights are not the initial ones
    actor = actor_of(model, algo, env.spec_robot.control_dim)
    n_in = 2 + env.dyn.velocity_dim
    path = tmp_path / f"{algo}.onnx"
    export_onnx(actor, n_in, path, "controller")
    sess = ort.InferenceSession(str(path), providers=["CPUExecutionProvider"])
    obs, goal = random_observations(env, 100, np.random.default_rng(0))
    got = sess.run(None, {"features": features_np(obs, goal, env.task.goal_scale)})[0]
    pred, _ = model.predict({"observation": obs, "achieved_goal": obs[:, :2], "desired_goal": goal}, deterministic=True)
    want = env.table[pred] if algo == "dqn" else pred
    assert np.max(np.abs(got - want)) <= 1e-5
    assert np.std(got) > 0  # not a constant network
