"""Robots as the MJCF files define them, read through MuJoCo itself.

The Rust planner reads the same files (`crates/tread-systems/src/robot.rs`): the kind from the
`tread:system` text, control bounds from the actuators' `ctrlrange`, the planner step from
`<option timestep>` (times `tread:substeps` for a MuJoCo-simulated robot) and the `tread:*`
numerics. Nothing here restates a parameter that the file holds.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

REPO_ROOT = Path(__file__).resolve().parents[2]
MJCF_DIR = REPO_ROOT / "mjcf"

#: The built-in robots by the names `tread robots` prints, and their model files.
BUILTIN = {
    "first-order": MJCF_DIR / "diff_drive_first_order.xml",
    "second-order": MJCF_DIR / "diff_drive_second_order.xml",
    "segway": MJCF_DIR / "segway_rmp440le.xml",
    "unicycle1_v0": MJCF_DIR / "unicycle1_v0.xml",
    "unicycle1_v1": MJCF_DIR / "unicycle1_v1.xml",
    "unicycle1_v2": MJCF_DIR / "unicycle1_v2.xml",
    "unicycle2_v0": MJCF_DIR / "unicycle2_v0.xml",
}

FIRST_ORDER = "diff_drive_first_order"
SECOND_ORDER = "diff_drive_second_order"
#: dynobench's unicycles (explicit Euler): state (x, y, theta), controls (v, omega) ...
UNICYCLE1 = "unicycle1"
#: ... and state (x, y, theta, v, omega), controls (a, omega_dot)
UNICYCLE2 = "unicycle2"
MUJOCO = "mujoco"
KINDS = (FIRST_ORDER, SECOND_ORDER, UNICYCLE1, UNICYCLE2, MUJOCO)


class RobotError(ValueError):
    """A model file that does not describe a robot tread can use."""


def sha256_of(path: Path) -> str:
    """Hex SHA-256 of a file's bytes (the policy card pins the model file with it)."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def _numeric(model: mujoco.MjModel, name: str) -> np.ndarray | None:
    i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_NUMERIC, name)
    if i < 0:
        return None
    adr, size = model.numeric_adr[i], model.numeric_size[i]
    return np.array(model.numeric_data[adr : adr + size], dtype=np.float64)


def _text(model: mujoco.MjModel, name: str) -> str | None:
    i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TEXT, name)
    if i < 0:
        return None
    adr, size = model.text_adr[i], model.text_size[i]
    return bytes(model.text_data[adr : adr + size - 1]).decode()


@dataclass(frozen=True)
class RobotSpec:
    """What training needs to know about a robot, all of it read from its MJCF file."""

    #: The model file.
    path: Path
    #: SHA-256 of the model file's bytes.
    sha256: str
    #: `tread:system`: diff_drive_first_order, diff_drive_second_order or mujoco.
    kind: str
    #: MuJoCo's model name.
    name: str
    #: Lower and upper control bounds, one entry per actuator, in actuator order.
    ctrl_lo: np.ndarray
    ctrl_hi: np.ndarray
    #: Seconds per planner step (the step the Rust planner records states at).
    step_secs: float
    #: Physics steps per planner step (1 for the analytic drives).
    substeps: int
    #: Inclusive range of planner steps a random control is held for.
    hold_steps: tuple[int, int]
    #: Radius of the planner's goal region (m).
    goal_radius_m: float
    #: Analytic drives: the distance between the track centre lines (m).
    track_width_m: float | None = None
    #: Second-order drive: the bound on each track speed (m/s), a state bound.
    track_speed_limit: float | None = None
    #: MuJoCo robots: wheel radius (m), if the file gives one.
    wheel_radius_m: float | None = None
    #: MuJoCo robots: tilt from vertical beyond which a state is invalid (rad).
    max_tilt: float | None = None
    #: `tread:goal_weights`: a goal pose's distance is w0 |position| + w1 |heading| (+ further
    #: weights of state numbers); `None` where the file gives none.
    goal_weights: tuple[float, ...] | None = None
    #: dynobench's second-order unicycle: bounds of (v, omega), `tread:speed_bounds` as
    #: (v_lo, v_hi, omega_lo, omega_hi).
    speed_bounds: tuple[float, float, float, float] | None = None
    #: Every `tread:*` numeric, for the card.
    numerics: dict[str, list[float]] = field(default_factory=dict)

    @property
    def control_dim(self) -> int:
        """Number of controls."""
        return len(self.ctrl_lo)

    def control_of_action(self, action: np.ndarray) -> np.ndarray:
        """The affine map from an action in [-1, 1]^m to the control bounds (clipped first)."""
        a = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        return self.ctrl_lo + (a + 1.0) * 0.5 * (self.ctrl_hi - self.ctrl_lo)

    def action_of_control(self, control: np.ndarray) -> np.ndarray:
        """Inverse of [`control_of_action`]."""
        c = np.asarray(control, dtype=np.float64)
        return 2.0 * (c - self.ctrl_lo) / (self.ctrl_hi - self.ctrl_lo) - 1.0

    def max_speed_mps(self) -> float:
        """A bound on the robot's forward speed, as the Rust side computes it."""
        if self.kind == FIRST_ORDER:
            return float(np.max(np.abs(np.concatenate([self.ctrl_lo, self.ctrl_hi]))))
        if self.kind == SECOND_ORDER:
            assert self.track_speed_limit is not None
            return self.track_speed_limit
        if self.kind == UNICYCLE1:
            return float(max(abs(self.ctrl_lo[0]), abs(self.ctrl_hi[0])))
        if self.kind == UNICYCLE2:
            assert self.speed_bounds is not None
            return float(max(abs(self.speed_bounds[0]), abs(self.speed_bounds[1])))
        if self.wheel_radius_m is not None:
            return float(np.max(np.abs(np.concatenate([self.ctrl_lo, self.ctrl_hi])))) * self.wheel_radius_m
        return 1.0


def load_model(path: Path | str) -> mujoco.MjModel:
    """Compile a model file with MuJoCo, naming the file in the error."""
    path = Path(path)
    if not path.is_file():
        raise RobotError(f"{path}: no such model file")
    try:
        return mujoco.MjModel.from_xml_path(str(path))
    except ValueError as e:
        raise RobotError(f"{path}: MuJoCo does not load it: {e}") from e


def load_robot(path: Path | str | RobotSpec) -> RobotSpec:
    """Read a robot from its MJCF file (a built-in name such as `first-order` also works). A
    robot already read is returned as it is, so the pipeline's stages read the file once."""
    if isinstance(path, RobotSpec):
        return path
    if str(path) in BUILTIN:
        path = BUILTIN[str(path)]
    path = Path(path).resolve()
    model = load_model(path)
    kind = _text(model, "tread:system") or MUJOCO
    if kind not in KINDS:
        raise RobotError(f"{path}: tread:system is {kind!r}; expected one of {', '.join(KINDS)}")
    if model.nu == 0:
        raise RobotError(f"{path}: the model has no actuators, so nothing to control")
    if not np.all(model.actuator_ctrllimited):
        raise RobotError(f"{path}: every actuator needs a ctrlrange (the control bounds)")
    lo = np.array(model.actuator_ctrlrange[:, 0], dtype=np.float64)
    hi = np.array(model.actuator_ctrlrange[:, 1], dtype=np.float64)
    if np.any(hi <= lo):
        raise RobotError(f"{path}: an actuator's ctrlrange is empty")
    numerics = {}
    for i in range(model.nnumeric):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_NUMERIC, i)
        if name and name.startswith("tread:"):
            numerics[name] = [float(v) for v in _numeric(model, name)]  # type: ignore[union-attr]

    def num(name: str, default: float | None = None) -> float | None:
        v = numerics.get(name)
        return v[0] if v else default

    substeps = int(num("tread:substeps", 1) or 1) if kind == MUJOCO else 1
    hold = numerics.get("tread:hold_steps", [1.0, 50.0])
    spec = RobotSpec(
        path=path,
        sha256=sha256_of(path),
        kind=kind,
        name=bytes(model.names).split(b"\0")[0].decode() or path.stem,
        ctrl_lo=lo,
        ctrl_hi=hi,
        step_secs=float(model.opt.timestep) * substeps,
        substeps=substeps,
        hold_steps=(int(hold[0]), int(hold[1])),
        goal_radius_m=float(num("tread:goal_radius", 0.5) or 0.5),
        track_width_m=num("tread:track_width"),
        track_speed_limit=num("tread:track_speed_limit"),
        wheel_radius_m=num("tread:wheel_radius"),
        max_tilt=num("tread:max_tilt"),
        goal_weights=tuple(numerics["tread:goal_weights"]) if "tread:goal_weights" in numerics else None,
        speed_bounds=tuple(numerics["tread:speed_bounds"]) if "tread:speed_bounds" in numerics else None,  # type: ignore[arg-type]
        numerics=numerics,
    )
    if kind in (FIRST_ORDER, SECOND_ORDER):
        if spec.track_width_m is None or spec.track_width_m <= 0:
            raise RobotError(f"{path}: an analytic drive needs tread:track_width > 0")
        if spec.control_dim != 2:
            raise RobotError(f"{path}: an analytic drive has two controls, not {spec.control_dim}")
    if kind == SECOND_ORDER and (spec.track_speed_limit is None or spec.track_speed_limit <= 0):
        raise RobotError(f"{path}: the second-order drive needs tread:track_speed_limit > 0")
    if kind in (UNICYCLE1, UNICYCLE2) and spec.control_dim != 2:
        raise RobotError(f"{path}: a unicycle has two controls, not {spec.control_dim}")
    if kind == UNICYCLE2:
        b = spec.speed_bounds
        if b is None or len(b) != 4 or not (b[0] < b[1] and b[2] < b[3]):
            raise RobotError(f"{path}: the second-order unicycle needs tread:speed_bounds = v_lo v_hi omega_lo omega_hi, each lo < hi, not {b}")
    if spec.goal_weights is not None and (len(spec.goal_weights) < 2 or any(not (w >= 0) for w in spec.goal_weights)):
        raise RobotError(f"{path}: tread:goal_weights must be at least two weights >= 0, not {list(spec.goal_weights)}")
    return spec


def relative_to_repo(path: Path) -> str:
    """A path as the card records it: relative to the repository when inside it."""
    try:
        return str(Path(path).resolve().relative_to(REPO_ROOT))
    except ValueError:
        return str(path)
