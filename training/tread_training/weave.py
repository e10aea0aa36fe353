"""How a goal-reaching controller drives down a straight, empty lane: the measurements behind the
second-order drive's weave (its plans swing in S-curves along straight streets).

Two ways of giving the controller its goals, both from rest at the origin, heading along +x:

- `waypoints`: goals every `spacing` metres on the lane's centre line; the controller drives to
  each until it is within the card's tolerance (as a planner edge ends at its local goal), then
  the next is given. This is what the planner's informed rollouts do, one edge per goal.
- `chain`: the same goals, but the next one is given as soon as the robot is within
  `CHAIN_ADVANCE_M` of the current one (a rollout that re-reads φ before it arrives).
- `carrot`: one goal always `spacing` metres ahead of the robot's projection on the centre line
  (pure pursuit): the controller never arrives, so what is left is the policy's own behaviour.

Reported per run: the time to cover the lane, the mean speed over the top speed, the lateral
deviation (RMS and max), the heading error RMS, and reversals per second of the yaw rate and of
the track-speed difference (sign changes beyond a small dead band), which count the swings.

Run: `python -m tread_training weave --card training/policies/diff_drive_second_order/sac.card.json`.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from .dynamics import make_dynamics
from .features import features_of_states
from .plan_check import card_robot
from .robots import MUJOCO, load_robot

#: In `chain` mode, the distance to a goal at which the next one is given (m).
CHAIN_ADVANCE_M = 1.0

#: Yaw rates (rad/s) and track-speed differences (m/s) within this band count as zero.
DEAD_BAND = 0.02


@dataclass
class LaneRun:
    """One drive down the lane."""

    mode: str
    spacing_m: float
    covered: bool
    secs: float
    mean_speed_over_top: float
    lateral_rms_m: float
    lateral_max_m: float
    heading_rms_rad: float
    yaw_rate_reversals_per_s: float
    track_diff_reversals_per_s: float


def reversals(x: np.ndarray) -> int:
    """Sign changes of `x`, ignoring values inside the dead band."""
    s = np.sign(np.where(np.abs(x) < DEAD_BAND, 0.0, x))
    s = s[s != 0]
    return int(np.count_nonzero(s[1:] != s[:-1]))


def drive(card_path: Path, mode: str, spacing: float, lane_m: float = 60.0, max_secs: float = 600.0) -> LaneRun:
    """Drives the card's controller `lane_m` metres down the lane (see the module's text)."""
    card = json.loads(Path(card_path).read_text())
    import onnxruntime as ort

    sess = ort.InferenceSession(str(Path(card_path).parent / card["onnx"]["file"]), providers=["CPUExecutionProvider"])
    spec = load_robot(card_robot(card_path))
    dyn = make_dynamics(spec)
    scale = card["observation"]["goal_scale_m"]
    tol = card["goal"]["tolerance_m"]
    steps = card["decision"]["steps"]
    dt = spec.step_secs * steps
    state = np.zeros((1, dyn.state_dim))
    if hasattr(dyn, "rest_state"):
        state = dyn.rest_state()[None, :]
    goal_x = spacing
    poses, track_diff = [], []
    t = 0.0
    v_top = spec.max_speed_mps()
    while t < max_secs:
        pose = dyn.pose(state)[0]
        if pose[0] >= lane_m:
            break
        if mode == "carrot":
            goal = np.array([[max(pose[0], 0.0) + spacing, 0.0]])
        else:
            advance = CHAIN_ADVANCE_M if mode == "chain" else tol
            while math.hypot(pose[0] - goal_x, pose[1]) <= advance:
                goal_x += spacing
            goal = np.array([[goal_x, 0.0]])
        feats = features_of_states(dyn, state, goal, scale)
        action = sess.run(None, {card["onnx"]["input"]: feats})[0].astype(np.float64)
        state, ok = dyn.step(state, spec.control_of_action(action), steps)
        if not ok[0]:
            break
        t += dt
        poses.append(dyn.pose(state)[0].copy())
        if state.shape[1] >= 5 and spec.kind != MUJOCO:
            track_diff.append(state[0, 4] - state[0, 3])
    p = np.array(poses)
    heading = (p[:, 2] + math.pi) % (2 * math.pi) - math.pi
    yaw_rate = np.diff(np.unwrap(p[:, 2])) / dt
    td = np.array(track_diff) if track_diff else np.zeros(1)
    covered = bool(p[-1, 0] >= lane_m)
    return LaneRun(
        mode=mode,
        spacing_m=spacing,
        covered=covered,
        secs=round(t, 2),
        mean_speed_over_top=round(float(p[-1, 0]) / t / v_top, 3),
        lateral_rms_m=round(float(np.sqrt(np.mean(p[:, 1] ** 2))), 3),
        lateral_max_m=round(float(np.max(np.abs(p[:, 1]))), 3),
        heading_rms_rad=round(float(np.sqrt(np.mean(heading**2))), 3),
        yaw_rate_reversals_per_s=round(reversals(yaw_rate) / t, 3),
        track_diff_reversals_per_s=round(reversals(td) / t, 3),
    )


def report(card_path: Path, spacings: list[float], lane_m: float = 60.0) -> list[LaneRun]:
    """Both modes at every spacing."""
    return [drive(card_path, mode, s, lane_m) for mode in ("waypoints", "chain", "carrot") for s in spacings]


def main(card: str, spacings: list[float], lane_m: float) -> int:
    runs = report(Path(card), spacings, lane_m)
    keys = list(asdict(runs[0]).keys())
    print(",".join(keys))
    for r in runs:
        print(",".join(str(v) for v in asdict(r).values()))
    return 0
