"""Train-and-export pipeline behind the command line: one command from an MJCF file and an
algorithm to `<algo>.onnx` and `<algo>.card.json`."""

from __future__ import annotations

import json
import logging
import shlex
import time
from pathlib import Path

import torch

from .card import validate_card_file
from .envs import GoalReachEnv, TaskParams
from .evaluate import evaluate, fit_input, random_policy
from .export import check_onnx_matches, export_onnx, write_card
from .features import POSE_DIM
from .policies import actor_of, as_policy
from .robots import RobotSpec, load_robot
from .slc import SlcConfig, train_slc
from .train import CONFIGS, train_rl

log = logging.getLogger("tread_training")


def default_out(robot: str | Path | RobotSpec) -> Path:
    """`training/policies/<model name>`."""
    from .robots import REPO_ROOT

    return REPO_ROOT / "training" / "policies" / load_robot(robot).name


def command_line(argv: list[str]) -> str:
    """The command that reruns this training (`scripts/train` sets up the venv, then runs
    `python -m tread_training train` with the same arguments)."""
    args = argv[1:] if argv and argv[0] == "train" else argv
    return "scripts/train " + " ".join(shlex.quote(a) for a in args)


def train_and_export(
    robot,
    algo: str,
    config: str,
    seed: int,
    runs: Path,
    out: Path | None,
    trials: int,
    argv: list[str],
    slc_model: str = "index",
    goals: str = "auto",
    terrain: bool = False,
) -> Path:
    """Train `algo` on `robot`, evaluate it with the paper's protocol, write ONNX + card. An SLC
    is `slc_model` (`index`, the default, written as `slc.*`; `mse`, the paper's, as `slc_mse.*`).
    `goals`: `point`, `pose` or `auto` (see `TaskParams.default_for`). `terrain`: trained and
    evaluated on generated terrain (`terrain.py`), written as `<algo>_terrain.*`."""
    # the robot's file is read once, here, and passed on to every stage
    spec = load_robot(robot)
    out = out or default_out(spec)
    if algo == "slc":
        if terrain:
            raise ValueError("the SLC is trained on the flat only; train sac, td3 or dqn on terrain")
        stem = slc_stem(slc_model)
        return _train_export_slc(spec, config, seed, runs / spec.name / stem, out, trials, argv, slc_model, stem)
    run = runs / spec.name / (f"{algo}_terrain" if terrain else algo)
    log.info("training %s on %s (%s configuration, %d steps%s)", algo, spec.name, config, CONFIGS[config].steps, ", terrain" if terrain else "")
    train_rl(spec, algo, config, seed, run, goals, terrain)
    meta = json.loads((run / "run.json").read_text())
    meta["command"] = command_line(argv)
    (run / "run.json").write_text(json.dumps(meta, indent=2))
    return export_run(run, out, trials, spec)


def export_run(run: Path, out: Path, trials: int, spec: RobotSpec | None = None) -> Path:
    """ONNX + card from a finished SB3 run folder (`model.zip`, `run.json`); `spec`, the run's
    robot when the caller has read it already (else it is read from the run's record)."""
    from stable_baselines3 import DQN, SAC, TD3

    torch.set_num_threads(1)
    meta = json.loads((run / "run.json").read_text())
    algo = meta["algorithm"]
    spec = spec if spec is not None else load_robot(meta["robot"])
    task = TaskParams(**{**meta["task"], "goal_distance_m": tuple(meta["task"]["goal_distance_m"])})
    env = GoalReachEnv(spec, task, discrete=(algo == "dqn"))
    model = {"sac": SAC, "td3": TD3, "dqn": DQN}[algo].load(run / "model.zip", env=env, device="cpu")
    actor = actor_of(model, algo, spec.control_dim)
    goal_inputs = 4 if task.pose_goals else 2  # (x, y) [+ (cos, sin) of the heading]
    n_in = goal_inputs + model.observation_space["observation"].shape[0] - POSE_DIM
    stem = f"{algo}_terrain" if task.terrain else algo
    onnx_path = out / f"{stem}.onnx"
    export_onnx(actor, n_in, onnx_path, "controller")
    err = check_onnx_matches(actor, onnx_path, n_in)
    log.info("exported %s (ONNX Runtime vs torch: %.2e)", onnx_path, err)
    t = time.time()
    score = evaluate(spec, task, as_policy(actor), trials=trials, goals=100, report=f"evaluating {algo}")
    rnd = evaluate(spec, task, random_policy(spec.control_dim), trials=min(trials, 3), goals=100)
    log.info("evaluated in %.0f s: success %.3f, cost %.2f s (baseline %.2f s)", time.time() - t, score.success_rate, score.mean_cost_s, score.baseline_cost_s)
    training = {
        "config": meta["config"]["name"],
        "steps": meta["config"]["steps"],
        "planner_steps": meta["planner_steps"],
        "seed": meta["seed"],
        "hyperparameters": meta["config"],
        "her": {"n_sampled_goal": meta["config"]["her_goals"], "goal_selection_strategy": "future"},
        "wall_s": round(meta["train_wall_s"], 1),
        "steps_per_s": round(meta["steps_per_s"], 1),
        "threads": 1,
        "command": meta.get("command", f"python -m tread_training train --robot {meta['robot']} --algo {algo} --config {meta['config']['name']} --seed {meta['seed']}"),
    }
    protocol = "paper, Section V-A" + (", every trial on its own generated terrain at full roughness" if task.terrain else "")
    evaluation = {**score.to_dict(), "protocol": protocol, "random_policy": rnd.to_dict(), "onnx_vs_torch_max_abs": err}
    if task.terrain:
        # the same controller's figures on the flat, beside the flat card's
        flat = TaskParams(task.tolerance_m, task.goal_distance_m, task.decision_steps, task.episode_decisions, task.heading_weight)
        flat_actor = actor_of(model, algo, spec.control_dim)
        evaluation["flat"] = evaluate(spec, flat, _drop_tilt(as_policy(flat_actor), n_in), trials=trials, goals=100).to_dict()
        training["curriculum"] = meta.get("curriculum")
    card = write_card(out, stem, f"{algo}+her", "controller", spec, task, onnx_path, n_in, training, evaluation)
    validate_card_file(card)
    return card


def _drop_tilt(policy, n_in: int):
    """A terrain controller scored by the flat protocol, whose features have no roll and pitch
    (the last two inputs): they are given as 0, the level chassis (the planner computes them)."""
    def run(features):
        return policy(fit_input(features, n_in))

    return run


def slc_stem(model: str) -> str:
    """The file stem of an SLC card: `slc` for the default model, `slc_<model>` for another."""
    return "slc" if model == "index" else f"slc_{model}"


def _train_export_slc(robot, config: str, seed: int, run: Path, out: Path, trials: int, argv: list[str], model: str, stem: str) -> Path:
    torch.set_num_threads(1)
    spec = load_robot(robot)
    task = TaskParams.default_for(spec)
    if task.pose_goals:
        raise ValueError(f"{spec.path}: the SLC is trained for point goals only; this robot's goals are poses (tread:goal_weights): train sac, td3 or dqn")
    cfg = SlcConfig.for_robot(spec, quick=(config == "quick"), model=model)
    log.info("training the SLC on %s (%s)", spec.name, cfg)
    net, info = train_slc(spec, task, cfg, seed)
    n_in = net.n_in
    onnx_path = out / f"{stem}.onnx"
    export_onnx(net, n_in, onnx_path, "plan")
    err = check_onnx_matches(net, onnx_path, n_in)
    score = evaluate(spec, task, as_policy(net), trials=trials, goals=100, plans_max_steps=cfg.max_steps)
    log.info("SLC: success %.3f, cost %.2f s (baseline %.2f s)", score.success_rate, score.mean_cost_s, score.baseline_cost_s)
    from dataclasses import asdict

    training = {
        "config": config,
        "seed": seed,
        "hyperparameters": {**asdict(cfg), "net_arch": list(cfg.net_arch)},
        **{k: (round(v, 4) if isinstance(v, float) else v) for k, v in info.items()},
        "threads": 1,
        "command": command_line(argv),
    }
    evaluation = {**score.to_dict(), "protocol": "paper, Section V-A; plans chained open-loop", "onnx_vs_torch_max_abs": err}
    run.mkdir(parents=True, exist_ok=True)
    torch.save(net.state_dict(), run / f"{stem}.pt")
    card = write_card(out, stem, "slc", "plan", spec, task, onnx_path, n_in, training, evaluation, plan_steps=cfg.max_steps)
    validate_card_file(card)
    return card
