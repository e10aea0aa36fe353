"""ONNX export and the policy card of a trained controller."""

from __future__ import annotations

import hashlib
import json
import platform
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import onnxruntime as ort
import torch
from torch import nn

from .dynamics import make_dynamics
from .envs import TaskParams
from .robots import SECOND_ORDER, UNICYCLE2, RobotSpec, relative_to_repo

INPUT = "features"
OUTPUT = {"controller": "action", "plan": "plan"}
OPSET = 17


def versions() -> dict[str, str]:
    """Versions of everything that shaped the policy."""
    import gymnasium
    import mujoco
    import onnx
    import scipy
    import stable_baselines3

    return {
        "python": platform.python_version(),
        "numpy": np.__version__,
        "torch": torch.__version__,
        "stable_baselines3": stable_baselines3.__version__,
        "gymnasium": gymnasium.__version__,
        "mujoco": mujoco.__version__,
        "onnx": onnx.__version__,
        "onnxruntime": ort.__version__,
        "scipy": scipy.__version__,
    }


def export_onnx(module: nn.Module, n_in: int, path: Path, kind: str) -> None:
    """Write `module` (features -> output) as ONNX with a dynamic batch dimension."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        torch.onnx.export(
            module.eval(),
            (torch.zeros(1, n_in),),
            str(path),
            input_names=[INPUT],
            output_names=[OUTPUT[kind]],
            dynamic_axes={INPUT: {0: "batch"}, OUTPUT[kind]: {0: "batch"}},
            opset_version=OPSET,
            dynamo=False,
        )


def check_onnx_matches(module: nn.Module, path: Path, n_in: int, seed: int = 0, tol: float = 1e-5) -> float:
    """Largest |ONNX Runtime - torch| over 100 random inputs; raises beyond `tol`."""
    x = np.random.default_rng(seed).uniform(-1.2, 1.2, size=(100, n_in)).astype(np.float32)
    sess = ort.InferenceSession(str(path), providers=["CPUExecutionProvider"])
    got = sess.run(None, {INPUT: x})[0]
    with torch.no_grad():
        want = module(torch.tensor(x)).numpy()
    err = float(np.max(np.abs(got - want)))
    if err > tol:
        raise RuntimeError(f"{path}: ONNX Runtime differs from torch by {err} (> {tol})")
    return err


def observation_layout(spec: RobotSpec, task: TaskParams) -> list[dict[str, Any]]:
    """The input vector, entry by entry."""
    dyn = make_dynamics(spec, terrain=task.terrain)
    s = task.goal_scale
    goal = "the local goal relative to the robot, in the robot's frame; (goal_x, goal_y) clipped to length goal_scale_m (direction kept), then divided by it"
    layout: list[dict[str, Any]] = [
        {"name": "goal_x", "unit": "m", "scale": s, "source": goal + "; x forward"},
        {"name": "goal_y", "unit": "m", "scale": s, "source": goal + "; y to the left"},
    ]
    if task.pose_goals:
        heading = "the local goal's heading minus the robot's"
        layout += [
            {"name": "goal_cos", "unit": "1", "scale": 1.0, "source": f"cos of {heading}"},
            {"name": "goal_sin", "unit": "1", "scale": 1.0, "source": f"sin of {heading}"},
        ]
    return layout + dyn.velocity_feature_names()


def goal_section(task: TaskParams) -> dict[str, Any]:
    """The goals the policy was trained to reach."""
    g: dict[str, Any] = {"tolerance_m": task.tolerance_m, "distance_m": list(task.goal_distance_m), "position_only": not task.pose_goals}
    if task.pose_goals:
        g["heading_weight"] = task.heading_weight
        g["text"] = "a goal pose is reached when |position error| + heading_weight |heading error| <= tolerance_m"
    return g


def action_section(spec: RobotSpec) -> dict[str, Any]:
    """How an output maps to controls."""
    a: dict[str, Any] = {
        "range": [-1.0, 1.0],
        "to_control": "control[i] = lo[i] + (clip(a[i], -1, 1) + 1) / 2 * (hi[i] - lo[i]), lo/hi = robot.control_lo/hi",
        "saturation": None,
    }
    if spec.kind == UNICYCLE2:
        b = spec.speed_bounds
        assert b is not None
        a["saturation"] = {
            "rule": "speed_bounds",
            "limit": float(max(abs(v) for v in b)),
            "bounds": [[b[0], b[1]], [b[2], b[3]]],
            "margin": 1.0 - 1e-9,
            "text": "at every planner step, control i is clamped to [(bounds[i][0]*margin - s)/dt, (bounds[i][1]*margin - s)/dt] "
            "(s: state[3 + i], the speed it accelerates; dt: robot.step_secs), so the speeds never leave their bounds",
        }
    if spec.kind == SECOND_ORDER:
        a["saturation"] = {
            "rule": "track_speed_limit",
            "limit": spec.track_speed_limit,
            "margin": 1.0 - 1e-9,
            "text": "at every planner step, each acceleration is clamped to [(-limit*margin - v)/dt, (limit*margin - v)/dt] "
            "(v: that track's speed, dt: robot.step_secs), so the track speeds never leave their bound",
        }
    return a


def write_card(
    out_dir: Path,
    stem: str,
    algo: str,
    kind: str,
    spec: RobotSpec,
    task: TaskParams,
    onnx_path: Path,
    n_in: int,
    training: dict[str, Any],
    evaluation: dict[str, Any],
    plan_steps: int | None = None,
) -> Path:
    """Write `<stem>.card.json` beside the ONNX file."""
    card: dict[str, Any] = {
        "format": "tread-policy-card/1",
        "kind": kind,
        "algorithm": algo,
        "robot": {
            "model": relative_to_repo(spec.path),
            "sha256": spec.sha256,
            "system": spec.kind,
            "name": spec.name,
            "step_secs": spec.step_secs,
            "control_lo": [float(v) for v in spec.ctrl_lo],
            "control_hi": [float(v) for v in spec.ctrl_hi],
        },
        "onnx": {
            "file": onnx_path.name,
            "sha256": hashlib.sha256(onnx_path.read_bytes()).hexdigest(),
            "opset": OPSET,
            "input": INPUT,
            "output": OUTPUT[kind],
            "input_dim": n_in,
            "output_dim": spec.control_dim + (1 if kind == "plan" else 0),
            "dtype": "float32",
            "batch": "dynamic first dimension",
        },
        "observation": {
            "frame": "robot frame: origin at the base, x forward along the heading, y to the left",
            "goal_scale_m": task.goal_scale,
            "layout": observation_layout(spec, task),
        },
        "action": action_section(spec),
        "decision": {
            "steps": task.decision_steps,
            "secs": task.decision_steps * spec.step_secs,
            "text": "one output per decision; the control is held for decision.steps planner steps (controller)"
            if kind == "controller"
            else "one output per plan: the control is held for the plan's duration",
        },
        "goal": goal_section(task),
        "episode": {"decisions": task.episode_decisions, "secs": task.episode_decisions * task.decision_steps * spec.step_secs},
        "training": training,
        "versions": versions(),
        "evaluation": evaluation,
    }
    if task.terrain:
        from . import terrain

        card["terrain"] = {
            "text": "trained on generated height fields (training/tread_training/terrain.py), a new ground every episode; roll and pitch in the input",
            "side_m": terrain.SIDE_M,
            "samples": terrain.SAMPLES,
            "friction": list(terrain.FRICTION),
        }
    if kind == "plan":
        assert plan_steps is not None
        card["plan"] = {
            "duration_steps": [1, plan_steps],
            "to_steps": "steps = clamp(round(1 + (d + 1) / 2 * (max - 1)), 1, max), d = the last output",
        }
    path = out_dir / f"{stem}.card.json"
    # planner settings measured with an earlier policy of this robot (a sweep wrote them, not
    # the training) stay with the card
    if path.is_file():
        try:
            planner = json.loads(path.read_text()).get("planner")
        except (OSError, ValueError):
            planner = None
        if planner is not None:
            card["planner"] = planner
    # strict JSON: a NaN would make the card unreadable to the planner
    path.write_text(json.dumps(card, indent=2, allow_nan=False) + "\n")
    return path
