"""Training goal-reaching controllers with Stable-Baselines3 and Hindsight Experience Replay.

`train_rl` trains SAC, TD3 or DQN (+HER) on a robot's MJCF file, scoring the deterministic policy
every `eval_every` steps on the same 100 goals (the learning curve), and saves the SB3 model, the
curve and the run's metadata in a run folder. `export` (in `export.py`) turns a run into an ONNX
file and its policy card.
"""

from __future__ import annotations

import csv
import json
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch
from stable_baselines3 import DQN, SAC, TD3, HerReplayBuffer
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.noise import NormalActionNoise

from .envs import GoalReachEnv, TaskParams
from .evaluate import evaluate
from .features import RelativeGoalExtractor
from .policies import actor_of, as_policy
from .progress import Progress
from .robots import RobotSpec, load_robot
from .terrain import Curriculum

ALGORITHMS = ("sac", "td3", "dqn")


@dataclass(frozen=True)
class Config:
    """A training configuration: how long, how often the learning curve is scored, the networks."""

    name: str
    #: Environment steps (decisions); one decision is `decision_steps` planner steps.
    steps: int
    eval_every: int
    #: Trials of 100 goals for each point of the learning curve.
    eval_trials: int
    net_arch: tuple[int, ...] = (64, 64)
    learning_starts: int = 1000
    batch_size: int = 256
    gamma: float = 0.98
    tau: float = 0.05
    learning_rate: float = 1e-3
    her_goals: int = 4


CONFIGS = {
    # The paper's budget: 200 thousand steps per algorithm.
    "full": Config("full", steps=200_000, eval_every=10_000, eval_trials=1),
    # Half the paper's budget, for robots whose learning curve has levelled off by then (the
    # cards' curves show it: dynobench's unicycles with a minimum forward speed).
    "half": Config("half", steps=100_000, eval_every=10_000, eval_trials=1),
    # Short enough for the test suite, long enough to beat a random policy.
    "quick": Config("quick", steps=6_000, eval_every=3_000, eval_trials=1),
}


def make_model(algo: str, env: GoalReachEnv, cfg: Config, seed: int):
    """An SB3 model with HER and the relative-goal feature extractor."""
    policy_kwargs = dict(
        net_arch=list(cfg.net_arch),
        features_extractor_class=RelativeGoalExtractor,
        features_extractor_kwargs=dict(goal_scale=env.task.goal_scale),
    )
    common = dict(
        replay_buffer_class=HerReplayBuffer,
        replay_buffer_kwargs=dict(n_sampled_goal=cfg.her_goals, goal_selection_strategy="future"),
        learning_starts=cfg.learning_starts,
        batch_size=cfg.batch_size,
        gamma=cfg.gamma,
        learning_rate=cfg.learning_rate,
        buffer_size=max(cfg.steps, 10_000),
        seed=seed,
        verbose=0,
        device="cpu",
    )
    if algo == "sac":
        return SAC("MultiInputPolicy", env, tau=cfg.tau, policy_kwargs=policy_kwargs, **common)
    if algo == "td3":
        m = env.spec_robot.control_dim
        noise = NormalActionNoise(np.zeros(m), 0.2 * np.ones(m))
        return TD3("MultiInputPolicy", env, tau=cfg.tau, action_noise=noise, policy_kwargs=policy_kwargs, **common)
    if algo == "dqn":
        return DQN(
            "MultiInputPolicy",
            env,
            exploration_fraction=0.3,
            exploration_final_eps=0.05,
            target_update_interval=1000,
            policy_kwargs=policy_kwargs,
            **common,
        )
    raise ValueError(f"unknown algorithm {algo!r}; expected one of {ALGORITHMS}")


class CurveCallback(BaseCallback):
    """Scores the deterministic policy every `every` steps on fixed goals, and reports progress
    (steps, steps/s, time left, the latest score) to `progress`."""

    def __init__(self, spec: RobotSpec, task: TaskParams, algo: str, every: int, trials: int, progress: Progress | None = None):
        super().__init__()
        self.spec, self.task, self.algo, self.every, self.trials = spec, task, algo, every, trials
        self.progress = progress
        self.rows: list[dict[str, float]] = []
        self.t0 = time.time()
        self.eval_secs = 0.0

    def score(self, step: int) -> None:
        t = time.time()
        actor = actor_of(self.model, self.algo, self.spec.control_dim)
        s = evaluate(self.spec, self.task, as_policy(actor), trials=self.trials, goals=100, seed=7)
        self.eval_secs += time.time() - t
        self.rows.append({"step": step, "wall_s": time.time() - self.t0 - self.eval_secs, **s.to_dict()})
        if self.progress is not None:
            self.progress.note(success=s.success_rate, cost_s=s.mean_cost_s)

    def _on_training_start(self) -> None:
        self.t0 = time.time()
        self.score(0)

    def _on_step(self) -> bool:
        if self.num_timesteps % self.every == 0:
            self.score(self.num_timesteps)
        if self.progress is not None:
            self.progress.update(self.num_timesteps)
        return True


class CurriculumCallback(BaseCallback):
    """Terrain training: sets the environment's roughness from the step count (`Curriculum`)."""

    def __init__(self, total: int, curriculum: Curriculum):
        super().__init__()
        self.total, self.curriculum = total, curriculum

    def _on_step(self) -> bool:
        r = self.curriculum.roughness(self.num_timesteps, self.total)
        self.training_env.env_method("set_roughness", r)
        return True


def train_rl(
    robot: str | Path | RobotSpec, algo: str, config: str, seed: int, out: Path, goals: str = "auto", terrain: bool = False
) -> Path:
    """Train one controller; writes `model.zip`, `curve.csv` and `run.json` into `out`. `goals`:
    as `TaskParams.default_for` takes it; `terrain`: on generated terrain, its roughness raised by
    the curriculum (`terrain.Curriculum`), the learning curve scored on full-roughness ground."""
    torch.set_num_threads(1)
    cfg = CONFIGS[config]
    spec = load_robot(robot)
    task = TaskParams.default_for(spec, goals)
    if terrain:
        task = task.on_terrain()
    env = GoalReachEnv(spec, task, discrete=(algo == "dqn"))
    model = make_model(algo, env, cfg, seed)
    curriculum = Curriculum()
    if terrain:
        env.set_roughness(0.0)
    t = time.time()
    with Progress(f"training {algo} on {spec.name}" + (" on terrain" if terrain else ""), cfg.steps, "steps") as progress:
        cb = CurveCallback(spec, env.task, algo, cfg.eval_every, cfg.eval_trials, progress)
        callbacks = CallbackList([cb, CurriculumCallback(cfg.steps, curriculum)]) if terrain else cb
        model.learn(total_timesteps=cfg.steps, callback=callbacks)
    wall = time.time() - t - cb.eval_secs
    out.mkdir(parents=True, exist_ok=True)
    model.save(out / "model.zip")
    with open(out / "curve.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(cb.rows[0]))
        w.writeheader()
        w.writerows(cb.rows)
    meta = {
        "robot": str(spec.path),
        "algorithm": algo,
        "config": asdict(cfg),
        "seed": seed,
        "task": env.task.to_dict(),
        "train_wall_s": wall,
        "steps_per_s": cfg.steps / wall,
        "planner_steps": cfg.steps * env.task.decision_steps,
    }
    if terrain:
        meta["curriculum"] = asdict(curriculum)
    (out / "run.json").write_text(json.dumps(meta, indent=2))
    return out
