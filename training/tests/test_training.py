"""A short training run measurably beats a random policy (marked `training`: about a minute)."""

import logging

import pytest

from tread_training.envs import TaskParams
from tread_training.evaluate import evaluate, random_policy
from tread_training.policies import actor_of, as_policy
from tread_training.robots import load_robot
from tread_training.slc import SlcConfig, train_slc
from tread_training.train import train_rl


@pytest.mark.training
def test_quick_sac_beats_random(tmp_path, monkeypatch, caplog):
    spec = load_robot("first-order")
    task = TaskParams.default_for(spec)
    monkeypatch.setenv("TREAD_PROGRESS_SECS", "2")
    with caplog.at_level(logging.INFO, logger="tread_training"):
        run = train_rl("first-order", "sac", "quick", 0, tmp_path / "run")
    # not a terminal: plain progress lines, never more than 30 s apart, the last one at the end
    lines = [r for r in caplog.records if r.getMessage().startswith("training sac on diff_drive_first_order:")]
    assert len(lines) >= 3, [r.getMessage() for r in caplog.records]
    gaps = [b.created - a.created for a, b in zip(lines, lines[1:])]
    assert max(gaps) <= 30.0, gaps
    assert all("steps/s" in r.getMessage() and "left" in r.getMessage() for r in lines)
    assert "6000/6000 steps (100%)" in lines[-1].getMessage()
    assert "success" in lines[-1].getMessage() and "cost_s" in lines[-1].getMessage()
    from stable_baselines3 import SAC

    from tread_training.envs import GoalReachEnv

    model = SAC.load(run / "model.zip", env=GoalReachEnv(spec), device="cpu")
    trained = evaluate(spec, task, as_policy(actor_of(model, "sac", 2)), trials=2, goals=100, seed=99)
    rnd = evaluate(spec, task, random_policy(2), trials=2, goals=100, seed=99)
    assert trained.success_rate >= rnd.success_rate + 0.5, (trained, rnd)
    assert trained.mean_cost_s <= 0.6 * rnd.mean_cost_s


@pytest.mark.training
def test_quick_slc_beats_random():
    spec = load_robot("first-order")
    task = TaskParams.default_for(spec)
    cfg = SlcConfig.for_robot(spec, quick=True)
    net, info = train_slc(spec, task, cfg)
    assert info["dataset_size"] > 50
    slc = evaluate(spec, task, as_policy(net), trials=2, goals=100, seed=99, plans_max_steps=cfg.max_steps)
    rnd = evaluate(spec, task, random_policy(2), trials=2, goals=100, seed=99)
    assert slc.success_rate >= rnd.success_rate + 0.1, (slc, rnd)
