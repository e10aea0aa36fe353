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


def test_a_new_card_keeps_the_planner_settings_a_sweep_wrote_into_the_old_one(tmp_path):
    import json

    from tread_training.export import write_card

    env = GoalReachEnv("first-order")
    onnx = tmp_path / "sac.onnx"
    onnx.write_bytes(b"not a model; only its hash is read here")
    args = (tmp_path, "sac", "sac", "controller", env.spec_robot, env.task, onnx, 2 + env.dyn.velocity_dim, {}, {})
    path = write_card(*args)
    assert "planner" not in json.loads(path.read_text())
    card = json.loads(path.read_text())
    card["planner"] = {"blossom": 2, "measured_in": "docs/results/x"}
    path.write_text(json.dumps(card))
    again = json.loads(write_card(*args).read_text())
    assert again["planner"] == {"blossom": 2, "measured_in": "docs/results/x"}
