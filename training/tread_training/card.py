"""Policy cards: everything needed to use an exported policy without reading this package.

A card is a JSON file beside its ONNX file (`<algo>.card.json` next to `<algo>.onnx`). The Rust
planner reads it to build the policy's input from a tree node and a local goal, to map the output
back to controls, and to refuse a policy whose file, shapes or robot do not match. `validate_card`
is the same check on the Python side; every problem it finds is named, all at once.
"""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path
from typing import Any

import onnx

from .robots import REPO_ROOT, RobotError, load_robot, sha256_of

FORMAT = "tread-policy-card/1"
KINDS = ("controller", "plan")


class CardError(ValueError):
    """A card that does not describe its ONNX file and robot; `problems` lists every finding."""

    def __init__(self, path: str, problems: list[str]):
        self.problems = problems
        super().__init__(f"{path}: invalid policy card:\n  - " + "\n  - ".join(problems))


def onnx_io(path: Path) -> tuple[tuple[str, list[int | str]], tuple[str, list[int | str]]]:
    """(name, shape) of an ONNX model's single input and single output; symbolic dims as strings."""
    model = onnx.load(str(path))

    def shape(v) -> list[int | str]:
        return [d.dim_param if d.dim_param else d.dim_value for d in v.type.tensor_type.shape.dim]

    ins = [i for i in model.graph.input if i.name not in {t.name for t in model.graph.initializer}]
    if len(ins) != 1 or len(model.graph.output) != 1:
        raise ValueError(f"{path}: expected one input and one output, found {len(ins)} and {len(model.graph.output)}")
    return (ins[0].name, shape(ins[0])), (model.graph.output[0].name, shape(model.graph.output[0]))


def _get(card: dict[str, Any], dotted: str, problems: list[str]) -> Any:
    cur: Any = card
    for part in dotted.split("."):
        if not isinstance(cur, dict) or part not in cur:
            problems.append(f"missing field `{dotted}`")
            return None
        cur = cur[part]
    return cur


def validate_card(card: dict[str, Any], card_dir: Path, label: str = "card") -> None:
    """Check a card against its ONNX file and its robot's model file; raise `CardError` naming
    every mismatch (shapes, hashes, bounds, decision period, observation layout)."""
    problems: list[str] = []
    if card.get("format") != FORMAT:
        problems.append(f"`format` is {card.get('format')!r}, expected {FORMAT!r}")
    kind = _get(card, "kind", problems)
    if kind is not None and kind not in KINDS:
        problems.append(f"`kind` is {kind!r}, expected one of {KINDS}")
    for key in (
        "algorithm",
        "robot.model",
        "robot.sha256",
        "robot.control_lo",
        "robot.control_hi",
        "robot.step_secs",
        "onnx.file",
        "onnx.input",
        "onnx.output",
        "onnx.input_dim",
        "onnx.output_dim",
        "observation.layout",
        "observation.goal_scale_m",
        "action.to_control",
        "decision.steps",
        "decision.secs",
        "goal.tolerance_m",
        "goal.distance_m",
        "training.command",
        "training.seed",
        "versions",
        "evaluation.success_rate",
    ):
        _get(card, key, problems)
    if problems:
        raise CardError(label, problems)

    robot_path = Path(card["robot"]["model"])
    if not robot_path.is_absolute():
        robot_path = REPO_ROOT / robot_path
    spec = None
    if not robot_path.is_file():
        problems.append(f"robot model {robot_path} does not exist")
    else:
        digest = sha256_of(robot_path)
        if digest != card["robot"]["sha256"]:
            problems.append(f"robot model {robot_path} has SHA-256 {digest[:12]}…, the card says {str(card['robot']['sha256'])[:12]}…")
        try:
            spec = load_robot(robot_path)
        except RobotError as e:
            problems.append(str(e))
    if spec is not None:
        if list(spec.ctrl_lo) != list(card["robot"]["control_lo"]) or list(spec.ctrl_hi) != list(card["robot"]["control_hi"]):
            problems.append(
                f"control bounds {card['robot']['control_lo']}..{card['robot']['control_hi']} differ from the model's "
                f"{list(spec.ctrl_lo)}..{list(spec.ctrl_hi)}"
            )
        if not math.isclose(spec.step_secs, float(card["robot"]["step_secs"]), rel_tol=1e-12):
            problems.append(f"planner step {card['robot']['step_secs']} s differs from the model's {spec.step_secs} s")
        steps = card["decision"]["steps"]
        if not isinstance(steps, int) or steps < 1:
            problems.append(f"`decision.steps` must be a positive integer, not {steps!r}")
        elif not math.isclose(steps * spec.step_secs, float(card["decision"]["secs"]), rel_tol=1e-9):
            problems.append(f"`decision.secs` {card['decision']['secs']} is not decision.steps x the planner step ({steps * spec.step_secs})")
        want_out = spec.control_dim + (1 if kind == "plan" else 0)
        if card["onnx"]["output_dim"] != want_out:
            problems.append(f"`onnx.output_dim` is {card['onnx']['output_dim']}; a {kind} for {spec.control_dim} controls has {want_out}")
    layout = card["observation"]["layout"]
    if not isinstance(layout, list) or len(layout) != card["onnx"]["input_dim"]:
        problems.append(f"the observation layout has {len(layout) if isinstance(layout, list) else '?'} entries, `onnx.input_dim` is {card['onnx']['input_dim']}")
    tol, dist = card["goal"]["tolerance_m"], card["goal"]["distance_m"]
    if not (isinstance(tol, (int, float)) and tol > 0):
        problems.append(f"`goal.tolerance_m` must be positive, not {tol!r}")
    if not (isinstance(dist, list) and len(dist) == 2 and 0 <= dist[0] < dist[1]):
        problems.append(f"`goal.distance_m` must be [min, max] with 0 <= min < max, not {dist!r}")
    elif not math.isclose(dist[1], float(card["observation"]["goal_scale_m"])):
        problems.append("`observation.goal_scale_m` must equal the largest training goal distance")
    if kind == "plan":
        d = _get(card, "plan.duration_steps", problems)
        if d is not None and not (isinstance(d, list) and len(d) == 2 and 1 <= d[0] <= d[1]):
            problems.append(f"`plan.duration_steps` must be [1, max], not {d!r}")

    onnx_path = card_dir / card["onnx"]["file"]
    if not onnx_path.is_file():
        problems.append(f"ONNX file {onnx_path} does not exist")
    else:
        digest = hashlib.sha256(onnx_path.read_bytes()).hexdigest()
        if card["onnx"].get("sha256") not in (None, digest):
            problems.append(f"ONNX file {onnx_path.name} has SHA-256 {digest[:12]}…, the card says {str(card['onnx']['sha256'])[:12]}…")
        try:
            (iname, ishape), (oname, oshape) = onnx_io(onnx_path)
        except Exception as e:  # noqa: BLE001 - any load failure is the finding
            problems.append(f"ONNX file {onnx_path.name} does not load: {e}")
        else:
            if iname != card["onnx"]["input"] or oname != card["onnx"]["output"]:
                problems.append(f"ONNX names are {iname!r} -> {oname!r}, the card says {card['onnx']['input']!r} -> {card['onnx']['output']!r}")
            if len(ishape) != 2 or ishape[1] != card["onnx"]["input_dim"]:
                problems.append(f"ONNX input shape is {ishape}, the card says [batch, {card['onnx']['input_dim']}]")
            if len(oshape) != 2 or oshape[1] != card["onnx"]["output_dim"]:
                problems.append(f"ONNX output shape is {oshape}, the card says [batch, {card['onnx']['output_dim']}]")
    if problems:
        raise CardError(label, problems)


def validate_card_file(path: Path) -> dict[str, Any]:
    """Read and validate a card file; returns the card."""
    path = Path(path)
    try:
        card = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as e:
        raise CardError(str(path), [f"not readable as JSON: {e}"]) from e
    validate_card(card, path.parent, str(path))
    return card
