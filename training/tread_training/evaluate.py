"""The paper's evaluation protocol for goal-reaching controllers (Section V-A).

A controller is scored by the time it takes to reach goals in an empty world: `trials` trials of
`goals` random goals each (30 x 100 in the paper), the same goals and initial states for every
controller of one robot (seeded). A goal not reached within the episode counts at the episode's
length (its cost is then the episode time), and the success rate is reported beside it.

Two reference lines come with every evaluation, on the same goals:
- `baseline`: a hand-written turn-then-drive controller (turn toward the goal, on a braking curve
  for the second order, while driving at full speed times cos^2 of the bearing). It is a goal-reaching
  trajectory any learned controller should match or beat; the paper plots such a baseline.
- `lower_bound`: distance minus tolerance over the top speed, which no controller can beat.
"""

from __future__ import annotations

import logging
import math
from dataclasses import asdict, dataclass
from typing import Callable

import numpy as np

from .dynamics import make_dynamics
from .envs import TaskParams, place_goals, sample_goals
from .features import features_of_states
from .robots import FIRST_ORDER, MUJOCO, SECOND_ORDER, UNICYCLE1, UNICYCLE2, RobotSpec

log = logging.getLogger("tread_training")

#: A controller: features (n, f) float32 -> actions (n, m) in [-1, 1].
Policy = Callable[[np.ndarray], np.ndarray]


@dataclass
class Score:
    """One evaluation's figures."""

    trials: int
    goals: int
    #: Fraction of goals reached within the episode.
    success_rate: float
    #: Mean time to the goal (s), a failure counted at the episode length.
    mean_cost_s: float
    #: Mean time to the goal (s) over the goals reached only.
    mean_time_reached_s: float
    #: The turn-then-drive baseline's mean cost (s) on the same goals.
    baseline_cost_s: float
    #: Its success rate.
    baseline_success_rate: float
    #: Mean of distance-minus-tolerance over top speed (s): no controller does better.
    lower_bound_s: float

    def to_dict(self) -> dict[str, float | int | None]:
        """For the card and CSVs: a figure with nothing to average (no goal reached) is `None`
        (JSON's null; JSON has no NaN)."""
        return {k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in asdict(self).items()}


def rollout(spec: RobotSpec, task: TaskParams, policy: Policy, initial: np.ndarray, goals: np.ndarray, dyn=None,
            progress=None) -> np.ndarray:
    """Run a controller closed-loop, one decision per period, from each initial state (at the
    origin, heading 0) toward its goal; the time (s) each reaches its goal, inf if it does not.
    `progress` (a `Progress` over `task.episode_decisions`) is told each decision."""
    dyn = dyn or make_dynamics(spec)
    n = len(initial)
    states = initial.copy()
    times = np.full(n, np.inf)
    active = np.ones(n, dtype=bool)
    period = task.decision_steps * spec.step_secs
    for k in range(task.episode_decisions):
        if progress is not None:
            progress.update(k)
        idx = np.flatnonzero(active)
        if len(idx) == 0:
            break
        s = states[idx]
        feats = features_of_states(dyn, s, goals[idx], task.goal_scale)
        actions = np.asarray(policy(feats), dtype=np.float64).reshape(len(idx), -1)
        controls = spec.control_of_action(actions)
        s2, ok = dyn.step(s, controls, task.decision_steps)
        states[idx] = s2
        reached = ok & (task.goal_distance(dyn.pose(s2), goals[idx]) <= task.tolerance_m)
        times[idx[reached]] = (k + 1) * period
        active[idx[reached | ~ok]] = False
    return times


def turn_then_drive(spec: RobotSpec, task: TaskParams) -> Policy:
    """The baseline controller, on the same features a learned policy sees (it steers to the
    goal's position; a pose goal's heading it reaches only by chance)."""
    scale = task.goal_scale
    if spec.kind in (UNICYCLE1, UNICYCLE2):
        return _unicycle_turn_then_drive(spec, task)
    if spec.kind in (FIRST_ORDER, SECOND_ORDER):
        b = float(spec.track_width_m)  # type: ignore[arg-type]
        vmax = spec.max_speed_mps()
    else:
        b = 1.0
        vmax = spec.max_speed_mps()
    wmax = 2.0 * vmax / b
    # angular acceleration limit: a second-order drive must brake its turn (a braking curve)
    alpha = 2.0 * float(np.max(np.abs(spec.ctrl_hi))) / b if spec.kind == SECOND_ORDER else math.inf

    def track_speeds(feats: np.ndarray) -> np.ndarray:
        gx, gy = feats[:, 0] * scale, feats[:, 1] * scale
        bearing = np.arctan2(gy, gx)
        w = np.sign(bearing) * np.minimum(np.minimum(wmax, 4.0 * np.abs(bearing)), 0.8 * np.sqrt(2.0 * alpha * np.abs(bearing)))
        v = vmax * np.maximum(np.cos(bearing), 0.0) ** 2
        vl, vr = v - 0.5 * w * b, v + 0.5 * w * b
        over = np.maximum(1.0, np.maximum(np.abs(vl), np.abs(vr)) / vmax)
        return np.stack([vl / over, vr / over], axis=1)

    if spec.kind == FIRST_ORDER:
        return lambda f: spec.action_of_control(track_speeds(f))
    if spec.kind == SECOND_ORDER:
        lim = float(spec.track_speed_limit)  # type: ignore[arg-type]

        def second(f: np.ndarray) -> np.ndarray:
            want = track_speeds(f)
            have = f[:, 2:4] * lim
            acc = np.clip((want - have) / spec.step_secs, spec.ctrl_lo, spec.ctrl_hi)
            return spec.action_of_control(acc)

        return second
    r = spec.wheel_radius_m or 1.0

    def wheels(f: np.ndarray) -> np.ndarray:
        ctrl = track_speeds(f) / r
        return spec.action_of_control(np.clip(ctrl, spec.ctrl_lo, spec.ctrl_hi))

    return wheels


def _unicycle_turn_then_drive(spec: RobotSpec, task: TaskParams) -> Policy:
    """Turn-then-drive for dynobench's unicycles: v = v_max cos^2(bearing) within the speed
    bounds, omega toward the bearing; accelerations toward those speeds for the second order."""
    scale = task.goal_scale
    vel = 4 if task.pose_goals else 2  # the velocity features follow the goal's numbers
    if spec.kind == UNICYCLE1:
        v_lo, v_hi, w_lo, w_hi = spec.ctrl_lo[0], spec.ctrl_hi[0], spec.ctrl_lo[1], spec.ctrl_hi[1]
    else:
        v_lo, v_hi, w_lo, w_hi = spec.speed_bounds  # type: ignore[misc]

    def speeds(f: np.ndarray) -> np.ndarray:
        bearing = np.arctan2(f[:, 1] * scale, f[:, 0] * scale)
        v = np.clip(v_hi * np.maximum(np.cos(bearing), 0.0) ** 2, v_lo, v_hi)
        w = np.clip(4.0 * bearing, w_lo, w_hi)
        return np.stack([v, w], axis=1)

    if spec.kind == UNICYCLE1:
        return lambda f: spec.action_of_control(speeds(f))
    scales = np.maximum(np.abs([v_lo, w_lo]), np.abs([v_hi, w_hi]))

    def second(f: np.ndarray) -> np.ndarray:
        have = f[:, vel : vel + 2] * scales
        acc = np.clip((speeds(f) - have) / spec.step_secs, spec.ctrl_lo, spec.ctrl_hi)
        return spec.action_of_control(acc)

    return second


def protocol_goals(spec: RobotSpec, task: TaskParams, trials: int, goals: int, seed: int, dyn=None):
    """The initial states and goals of every trial, the same for every controller of a robot."""
    dyn = dyn or make_dynamics(spec)
    rng = np.random.default_rng(seed)
    initial = dyn.sample_initial(rng, trials * goals)
    g = sample_goals(rng, trials * goals, task)
    return initial, g


def evaluate(
    spec: RobotSpec,
    task: TaskParams,
    policy: Policy,
    trials: int = 30,
    goals: int = 100,
    seed: int = 2024,
    plans_max_steps: int | None = None,
    report: str | None = None,
) -> Score:
    """The protocol: `trials` x `goals` goal-reaching episodes, with the two reference lines.
    With `plans_max_steps`, `policy` is an SLC (features -> plans) run as the planner runs it.
    With `report` (a label), the controller's rollout shows its progress (see `progress`)."""
    if task.terrain:
        return _evaluate_terrain(spec, task, policy, trials, goals, seed, plans_max_steps, report)
    dyn = make_dynamics(spec)
    initial, g = protocol_goals(spec, task, trials, goals, seed, dyn)
    episode = task.episode_decisions * task.decision_steps * spec.step_secs
    if plans_max_steps is None and report is not None:
        from .progress import Progress

        with Progress(f"{report} ({trials} x {goals} goals)", task.episode_decisions, "decisions") as progress:
            times = rollout(spec, task, policy, initial, g, dyn, progress)
    elif plans_max_steps is None:
        times = rollout(spec, task, policy, initial, g, dyn)
    else:
        from .slc import rollout_plans

        times = rollout_plans(spec, task, policy, initial, g, plans_max_steps)
    base = rollout(spec, task, turn_then_drive(spec, task), initial, g, dyn)
    return _score(spec, task, trials, goals, g[:, :2], times, base)


def _evaluate_terrain(spec, task, policy, trials, goals, seed, plans_max_steps, report) -> Score:
    """The protocol on terrain: every trial on its own ground at full roughness (seeded by the
    trial), its `goals` episodes starting on it; the baseline on the same grounds and goals."""
    from . import terrain

    if plans_max_steps is not None:
        raise ValueError("terrain evaluation runs controllers (SAC, TD3, DQN), not SLC plans")
    dyn = make_dynamics(spec, terrain=True)
    times, base, rel = [], [], []
    for t in range(trials):
        rng = np.random.default_rng([seed, t])
        dyn.set_ground(terrain.generate(rng, 1.0))
        initial = dyn.sample_initial(rng, goals)
        g0 = sample_goals(rng, goals, task)
        g = place_goals(dyn, initial, g0)
        times.append(rollout(spec, task, policy, initial, g, dyn))
        base.append(rollout(spec, task, turn_then_drive(spec, task), initial, g, dyn))
        rel.append(g0[:, :2])
        if report is not None:
            log.info("%s: trial %d of %d on terrain", report, t + 1, trials)
    return _score(spec, task, trials, goals, np.concatenate(rel), np.concatenate(times), np.concatenate(base))


def _score(spec, task, trials: int, goals: int, rel_goals: np.ndarray, times: np.ndarray, base: np.ndarray) -> Score:
    episode = task.episode_decisions * task.decision_steps * spec.step_secs
    dist = np.linalg.norm(rel_goals, axis=1)
    lb = np.maximum(dist - task.tolerance_m, 0.0) / spec.max_speed_mps()
    ok = np.isfinite(times)
    return Score(
        trials=trials,
        goals=goals,
        success_rate=float(ok.mean()),
        mean_cost_s=float(np.where(ok, times, episode).mean()),
        mean_time_reached_s=float(times[ok].mean()) if ok.any() else math.nan,
        baseline_cost_s=float(np.where(np.isfinite(base), base, episode).mean()),
        baseline_success_rate=float(np.isfinite(base).mean()),
        lower_bound_s=float(lb.mean()),
    )


def random_policy(dim: int, seed: int = 0) -> Policy:
    """Uniform random actions: the floor a trained controller must clear."""
    rng = np.random.default_rng(seed)
    return lambda f: rng.uniform(-1.0, 1.0, size=(len(f), dim))


__all__ = ["Score", "evaluate", "rollout", "turn_then_drive", "random_policy", "protocol_goals", "MUJOCO"]


def fit_input(features, n_in: int) -> np.ndarray:
    """`features` (n, k) as float32 inputs of a policy of `n_in` inputs: the last columns cut
    (roll and pitch, for a flat card on terrain) or zeros appended (a level chassis, for a terrain
    card on the flat)."""
    f = np.asarray(features, dtype=np.float32)
    if f.shape[1] >= n_in:
        return f[:, :n_in]
    return np.concatenate([f, np.zeros((len(f), n_in - f.shape[1]), dtype=np.float32)], axis=1)


def evaluate_card(card_path, terrain: bool, trials: int = 30, goals: int = 100, seed: int = 2024) -> Score:
    """A shipped or trained card's controller (its ONNX file, through ONNX Runtime) under the
    protocol, on the flat or (`terrain`) on generated terrain. A card without roll and pitch in
    its input is fed the terrain features without them (what a flat-ground card sees when the
    planner drives it over terrain); a terrain card on the flat gets them as 0."""
    import json
    from pathlib import Path

    import onnxruntime as ort

    from .plan_check import card_robot
    from .robots import load_robot

    card = json.loads(Path(card_path).read_text())
    if card["kind"] != "controller":
        raise ValueError(f"{card_path}: a {card['kind']} card; only controllers run under this protocol")
    sess = ort.InferenceSession(str(Path(card_path).parent / card["onnx"]["file"]), providers=["CPUExecutionProvider"])
    name, n_in = card["onnx"]["input"], card["onnx"]["input_dim"]
    spec = load_robot(card_robot(card_path))
    task = TaskParams.default_for(spec)
    if terrain:
        task = task.on_terrain()

    def policy(features):
        return sess.run(None, {name: fit_input(features, n_in)})[0]

    return evaluate(spec, task, policy, trials=trials, goals=goals, seed=seed)
