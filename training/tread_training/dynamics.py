"""Forward dynamics of the robots, one per kind, all stepping whole planner steps.

The analytic drives are vectorised over a batch of states (shape `(n, dim)`) and follow the Rust
propagators operation for operation (`crates/tread-systems/src/diff_drive.rs`): exact arcs for the
first order, RK4 for the second, explicit Euler for dynobench's unicycles
(`crates/tread-systems/src/unicycle.rs`). The parity fixtures check the two agree to 1e-9. MuJoCo robots
step through the `mujoco` package on the same MJCF file the Rust side loads with Debian's 2.2.2.
"""

from __future__ import annotations

import math
from typing import Protocol

import mujoco
import numpy as np

from .robots import FIRST_ORDER, MUJOCO, SECOND_ORDER, UNICYCLE1, UNICYCLE2, RobotSpec, load_model

TAU = 2.0 * math.pi


def wrap_angle(a: np.ndarray) -> np.ndarray:
    """Angle in (-pi, pi], as `tread_core::wrap_angle` computes it (Euclidean remainder)."""
    r = np.mod(a, TAU)
    return np.where(r > math.pi, r - TAU, r)


class Dynamics(Protocol):
    """A robot's dynamics as training sees it: batches of states, whole planner steps."""

    spec: RobotSpec
    #: Length of a state vector.
    state_dim: int
    #: Number of velocity features (the part of the state that is not transformation-invariant).
    velocity_dim: int

    def sample_initial(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """`n` initial states: pose at the origin, velocities sampled within their bounds."""

    def step(self, states: np.ndarray, controls: np.ndarray, steps: int) -> tuple[np.ndarray, np.ndarray]:
        """Hold `controls` for `steps` planner steps from `states`; the new states and a validity mask."""

    def pose(self, states: np.ndarray) -> np.ndarray:
        """Poses (x, y, theta), shape `(n, 3)`."""

    def velocity_features(self, states: np.ndarray) -> np.ndarray:
        """Scaled velocity features, shape `(n, velocity_dim)`, each roughly in [-1, 1]."""

    def velocity_feature_names(self) -> list[dict[str, object]]:
        """Name, unit and scale of each velocity feature, for the policy card."""


def arc(x: np.ndarray, y: np.ndarray, th: np.ndarray, v: np.ndarray, w: np.ndarray, dt: float):
    """One exact arc of a unicycle at speed v and turn rate w (as the Rust `arc`)."""
    th1 = th + w * dt
    straight = np.abs(w) < 1e-9
    thm = th + 0.5 * w * dt
    safe_w = np.where(straight, 1.0, w)
    r = v / safe_w
    xs = np.where(straight, x + v * dt * np.cos(thm), x + r * (np.sin(th1) - np.sin(th)))
    ys = np.where(straight, y + v * dt * np.sin(thm), y - r * (np.cos(th1) - np.cos(th)))
    return xs, ys, th1


class PoseOnly:
    """The part of a robot whose state is only its pose (x, y, theta): no velocity features."""

    state_dim = 3
    velocity_dim = 0

    def pose(self, states: np.ndarray) -> np.ndarray:
        return states[:, :3]

    def velocity_features(self, states: np.ndarray) -> np.ndarray:
        return np.zeros((len(states), 0))

    def velocity_feature_names(self) -> list[dict[str, object]]:
        return []


class FirstOrderDrive(PoseOnly):
    """First-order differential drive: state (x, y, theta), controls (v_left, v_right) in m/s."""

    def __init__(self, spec: RobotSpec):
        assert spec.kind == FIRST_ORDER
        self.spec = spec
        self.b = float(spec.track_width_m)  # type: ignore[arg-type]
        self.dt = spec.step_secs

    def sample_initial(self, rng: np.random.Generator, n: int) -> np.ndarray:
        return np.zeros((n, 3))

    def step(self, states: np.ndarray, controls: np.ndarray, steps: int) -> tuple[np.ndarray, np.ndarray]:
        controls = np.clip(controls, self.spec.ctrl_lo, self.spec.ctrl_hi)
        v = 0.5 * (controls[:, 0] + controls[:, 1])
        w = (controls[:, 1] - controls[:, 0]) / self.b
        x, y, th = states[:, 0], states[:, 1], states[:, 2]
        for _ in range(steps):
            x, y, th = arc(x, y, th, v, w, self.dt)
            th = wrap_angle(th)
        out = np.stack([x, y, th], axis=1)
        return out, np.all(np.isfinite(out), axis=1)


class SecondOrderDrive:
    """Second-order differential drive: state (x, y, theta, v_left, v_right), controls the track
    accelerations (m/s^2). RK4 at the planner step, as the Rust propagator.

    The track speeds must stay within the speed limit (a state bound the planner enforces). The
    action-to-control mapping therefore saturates each acceleration so that one planner step
    cannot leave the bound (`saturate`); the Rust expansion applies the same rule."""

    state_dim = 5
    velocity_dim = 2
    #: Fraction of the speed limit the saturation aims for (rounding must not cross the bound).
    margin = 1.0 - 1e-9

    def __init__(self, spec: RobotSpec):
        assert spec.kind == SECOND_ORDER
        self.spec = spec
        self.b = float(spec.track_width_m)  # type: ignore[arg-type]
        self.lim = float(spec.track_speed_limit)  # type: ignore[arg-type]
        self.dt = spec.step_secs

    def sample_initial(self, rng: np.random.Generator, n: int) -> np.ndarray:
        s = np.zeros((n, 5))
        s[:, 3:] = rng.uniform(-self.lim, self.lim, size=(n, 2))
        return s

    def saturate(self, states: np.ndarray, controls: np.ndarray) -> np.ndarray:
        """Clamp accelerations so the speeds after one planner step stay within the limit."""
        lim = self.lim * self.margin
        v = states[:, 3:5]
        lo = np.maximum(self.spec.ctrl_lo, (-lim - v) / self.dt)
        hi = np.minimum(self.spec.ctrl_hi, (lim - v) / self.dt)
        return np.clip(controls, lo, np.maximum(lo, hi))

    def deriv(self, s: np.ndarray, a: np.ndarray) -> np.ndarray:
        v = 0.5 * (s[:, 3] + s[:, 4])
        sn, cs = np.sin(s[:, 2]), np.cos(s[:, 2])
        return np.stack([v * cs, v * sn, (s[:, 4] - s[:, 3]) / self.b, a[:, 0], a[:, 1]], axis=1)

    def rk4(self, s: np.ndarray, a: np.ndarray, h: float) -> np.ndarray:
        k1 = self.deriv(s, a)
        k2 = self.deriv(s + 0.5 * h * k1, a)
        k3 = self.deriv(s + 0.5 * h * k2, a)
        k4 = self.deriv(s + h * k3, a)
        return s + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)

    def step(self, states: np.ndarray, controls: np.ndarray, steps: int) -> tuple[np.ndarray, np.ndarray]:
        """Hold the controls, re-saturated at every planner step (the saturation depends on speed)."""
        s = states.copy()
        for _ in range(steps):
            a = self.saturate(s, controls)
            s = self.step_raw(s, a, 1)
        ok = np.all(np.isfinite(s), axis=1) & np.all(np.abs(s[:, 3:5]) <= self.lim, axis=1)
        return s, ok

    def step_raw(self, states: np.ndarray, controls: np.ndarray, steps: int) -> np.ndarray:
        """Exactly the Rust propagator: given controls held, one substep of RK4 per planner step."""
        s = states.copy()
        for _ in range(steps):
            s = self.rk4(s, controls, self.dt)
            s[:, 2] = wrap_angle(s[:, 2])
        return s

    def pose(self, states: np.ndarray) -> np.ndarray:
        return states[:, :3]

    def velocity_features(self, states: np.ndarray) -> np.ndarray:
        return states[:, 3:5] / self.lim

    def velocity_feature_names(self) -> list[dict[str, object]]:
        return [
            {"name": "v_left", "unit": "m/s", "scale": self.lim, "source": "state[3]"},
            {"name": "v_right", "unit": "m/s", "scale": self.lim, "source": "state[4]"},
        ]


def wrap_step(th: np.ndarray) -> np.ndarray:
    """theta brought back into (-pi, pi] by one turn when a step left it (as the Rust
    `wrap_step`: exact for angles already inside, where a general wrap would round them)."""
    return np.where(th > math.pi, th - TAU, np.where(th <= -math.pi, th + TAU, th))


class Unicycle1(PoseOnly):
    """dynobench's first-order unicycle: state (x, y, theta), controls (v, omega), explicit Euler
    at the planner step (`unicycle1_v0`, `_v1`, `_v2`: the bounds are the file's)."""

    def __init__(self, spec: RobotSpec):
        assert spec.kind == UNICYCLE1
        self.spec = spec
        self.dt = spec.step_secs

    def sample_initial(self, rng: np.random.Generator, n: int) -> np.ndarray:
        return np.zeros((n, 3))

    def step(self, states: np.ndarray, controls: np.ndarray, steps: int) -> tuple[np.ndarray, np.ndarray]:
        controls = np.clip(controls, self.spec.ctrl_lo, self.spec.ctrl_hi)
        v, w = controls[:, 0], controls[:, 1]
        x, y, th = states[:, 0].copy(), states[:, 1].copy(), states[:, 2].copy()
        for _ in range(steps):
            x = x + self.dt * v * np.cos(th)
            y = y + self.dt * v * np.sin(th)
            th = wrap_step(th + self.dt * w)
        out = np.stack([x, y, th], axis=1)
        return out, np.all(np.isfinite(out), axis=1)


class Unicycle2:
    """dynobench's second-order unicycle: state (x, y, theta, v, omega), controls (a, omega_dot),
    explicit Euler; (v, omega) are state bounds (`tread:speed_bounds`). As for the second-order
    drive, an action's accelerations are clamped at every planner step so that the speeds stay
    within their bounds (`saturate`; the card records the rule, the Rust expansion applies it)."""

    state_dim = 5
    velocity_dim = 2
    #: Fraction of each speed bound the saturation aims for (rounding must not cross it).
    margin = 1.0 - 1e-9

    def __init__(self, spec: RobotSpec):
        assert spec.kind == UNICYCLE2 and spec.speed_bounds is not None
        self.spec = spec
        b = spec.speed_bounds
        self.lo = np.array([b[0], b[2]], dtype=np.float64)
        self.hi = np.array([b[1], b[3]], dtype=np.float64)
        self.scale = np.maximum(np.abs(self.lo), np.abs(self.hi))
        self.dt = spec.step_secs

    def sample_initial(self, rng: np.random.Generator, n: int) -> np.ndarray:
        s = np.zeros((n, 5))
        s[:, 3:] = rng.uniform(self.lo, self.hi, size=(n, 2))
        return s

    def saturate(self, states: np.ndarray, controls: np.ndarray) -> np.ndarray:
        """Clamp the accelerations so that (v, omega) after one planner step stay in bounds."""
        v = states[:, 3:5]
        lo = np.maximum(self.spec.ctrl_lo, (self.lo * self.margin - v) / self.dt)
        hi = np.minimum(self.spec.ctrl_hi, (self.hi * self.margin - v) / self.dt)
        return np.clip(controls, lo, np.maximum(lo, hi))

    def step_raw(self, states: np.ndarray, controls: np.ndarray, steps: int) -> np.ndarray:
        """Exactly the Rust propagator: explicit Euler, the controls held."""
        s = states.copy()
        dt = self.dt
        for _ in range(steps):
            x, y, th, v, w = (s[:, i] for i in range(5))
            s = np.stack(
                [x + dt * v * np.cos(th), y + dt * v * np.sin(th), wrap_step(th + dt * w), v + dt * controls[:, 0], w + dt * controls[:, 1]],
                axis=1,
            )
        return s

    def step(self, states: np.ndarray, controls: np.ndarray, steps: int) -> tuple[np.ndarray, np.ndarray]:
        controls = np.clip(controls, self.spec.ctrl_lo, self.spec.ctrl_hi)
        s = states.copy()
        for _ in range(steps):
            s = self.step_raw(s, self.saturate(s, controls), 1)
        slack = 1e-9
        ok = np.all(np.isfinite(s), axis=1) & np.all((s[:, 3:5] >= self.lo - slack) & (s[:, 3:5] <= self.hi + slack), axis=1)
        return s, ok

    def pose(self, states: np.ndarray) -> np.ndarray:
        return states[:, :3]

    def velocity_features(self, states: np.ndarray) -> np.ndarray:
        return states[:, 3:5] / self.scale

    def velocity_feature_names(self) -> list[dict[str, object]]:
        return [
            {"name": "v", "unit": "m/s", "scale": float(self.scale[0]), "source": "state[3]"},
            {"name": "omega", "unit": "rad/s", "scale": float(self.scale[1]), "source": "state[4]"},
        ]


def quat_yaw(q: np.ndarray) -> float:
    """Yaw of a unit quaternion (w, x, y, z), as the Rust `yaw_of`."""
    w, x, y, z = q
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def quat_tilt(q: np.ndarray) -> float:
    """Angle between the body's z axis and the world's z axis."""
    w, x, y, z = q
    zz = 1.0 - 2.0 * (x * x + y * y)
    return math.acos(max(-1.0, min(1.0, zz)))


def quat_roll_pitch(q: np.ndarray) -> tuple[float, float]:
    """Roll and pitch (rad) of a unit quaternion (w, x, y, z): its Z-Y-X Euler angles after the
    yaw, as the Rust `roll_pitch_of_quat`. Pitch is about the body's y axis (to the left),
    positive with the nose down; roll about x (forward), positive with the left side up."""
    w, x, y, z = q
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    return roll, pitch


class MujocoDrive:
    """A MuJoCo-simulated vehicle with a free-joint base. State = (qpos, qvel, act, ctrl,
    qacc_warmstart) flattened; stepping restores it into one `mjData`, so a batch is stepped state
    by state. Invalid: non-finite state, MuJoCo warnings, or tilt beyond `tread:max_tilt`.

    With `terrain`, the robot drives on a height field (`terrain.py`) whose ground
    `set_ground` changes; a state is then also invalid when the chassis touches the ground, as
    the planner rules, and the velocity features gain the base's roll and pitch."""

    def __init__(self, spec: RobotSpec, warmup_secs: tuple[float, float] = (0.0, 1.5), terrain: bool = False):
        assert spec.kind == MUJOCO
        self.spec = spec
        self.terrain = terrain
        if terrain:
            from . import terrain as tr

            assets = {spec.path.name: spec.path.read_bytes()}
            try:
                self.model = mujoco.MjModel.from_xml_string(tr.scene_xml(spec.path.name), assets)
            except ValueError as e:
                raise ValueError(f"{spec.path}: MuJoCo does not load the terrain scene around it: {e}") from e
            self.hfield = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_HFIELD, tr.NAME)
            self.ground_geom = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, tr.NAME)
        else:
            self.model = load_model(spec.path)
        self.data = mujoco.MjData(self.model)
        m = self.model
        free = [j for j in range(m.njnt) if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE]
        if not free:
            raise ValueError(f"{spec.path}: training needs a free-joint base (the vehicle's chassis)")
        self.qadr = int(m.jnt_qposadr[free[0]])
        self.vadr = int(m.jnt_dofadr[free[0]])
        self.base_body = int(m.jnt_bodyid[free[0]])
        self.nq, self.nv, self.na, self.nu = m.nq, m.nv, m.na, m.nu
        self.state_dim = self.nq + self.nv + self.na + self.nu + self.nv
        self.velocity_dim = 3 + self.nu + (2 if terrain else 0)
        # ground (planes and height fields of the world body) and chassis (the base body's geoms)
        world_ground = [g for g in range(m.ngeom) if m.geom_bodyid[g] == 0 and m.geom_type[g] in (mujoco.mjtGeom.mjGEOM_PLANE, mujoco.mjtGeom.mjGEOM_HFIELD)]
        self.ground_geoms = np.array(world_ground, dtype=int)
        self.chassis_geoms = np.array([g for g in range(m.ngeom) if m.geom_bodyid[g] == self.base_body], dtype=int)
        self.ground = None
        if terrain:
            from . import terrain as tr

            self.set_ground(tr.flat())
        self.warmup_secs = warmup_secs
        ranges = np.abs(np.concatenate([spec.ctrl_lo, spec.ctrl_hi]))
        self.actuator_scale = float(np.max(ranges))
        self.max_speed = max(spec.max_speed_mps(), 0.1)
        self.max_tilt = spec.max_tilt if spec.max_tilt is not None else math.pi / 2

    # -- state as one flat vector -------------------------------------------------------------
    def save(self) -> np.ndarray:
        d = self.data
        return np.concatenate([d.qpos, d.qvel, d.act, d.ctrl, d.qacc_warmstart])

    def restore(self, s: np.ndarray) -> None:
        d = self.data
        i = 0
        for arr, n in ((d.qpos, self.nq), (d.qvel, self.nv), (d.act, self.na), (d.ctrl, self.nu)):
            arr[:] = s[i : i + n]
            i += n
        d.qacc_warmstart[:] = s[i : i + self.nv]
        d.time = 0.0

    def set_ground(self, ground) -> None:
        """Terrain only: the heights and friction of the following episodes (`terrain.Ground`)."""
        from . import terrain as tr

        assert self.terrain, "set_ground needs a terrain drive"
        m = self.model
        adr = m.hfield_adr[self.hfield]
        m.hfield_data[adr : adr + tr.SAMPLES * tr.SAMPLES] = (ground.heights / tr.MAX_HEIGHT_M).astype(np.float32).ravel()
        m.geom_friction[self.ground_geom, 0] = ground.friction
        self.ground = ground

    def rest_state(self, x: float = 0.0, y: float = 0.0, yaw: float = 0.0) -> np.ndarray:
        """The robot at rest; on terrain at (x, y) heading `yaw`, lowered onto the ground under it
        (dropped from just above its highest point under the footprint, then settled 0.5 s with
        the wheels held)."""
        mujoco.mj_resetData(self.model, self.data)
        if not self.terrain:
            mujoco.mj_forward(self.model, self.data)
            return self.save()
        d, a = self.data, self.qadr
        z0 = float(d.qpos[a + 2])
        c, s = math.cos(yaw), math.sin(yaw)
        # the footprint: the wheels' span (1.2 m x 1.2 m) sampled every 0.1 m
        u, v = np.meshgrid(np.linspace(-0.6, 0.6, 13), np.linspace(-0.6, 0.6, 13))
        top = float(self.ground.height_at(x + c * u - s * v, y + s * u + c * v).max())
        d.qpos[a : a + 3] = [x, y, z0 + top + 0.02]
        d.qpos[a + 3 : a + 7] = [math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)]
        mujoco.mj_forward(self.model, self.data)
        s0 = self.save()
        settled, _ = self.step(s0[None, :], np.zeros((1, self.nu)), int(round(0.5 / self.spec.step_secs)), check=False)
        return settled[0]

    def sample_initial(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """From rest, a random constant control for a random time, then the pose moved back to
        the origin with heading 0 (velocities rotated with it): a physically consistent moving
        state, as the paper samples velocities. On terrain the ground under the robot matters, so
        the robot starts at rest at a random point within 1.5 m of the field's centre, heading
        random, and the state is not moved (goals are placed relative to it: `start_points`)."""
        out = np.zeros((n, self.state_dim))
        for k in range(n):
            if self.terrain:
                x, y = rng.uniform(-1.5, 1.5, size=2)
                start = (float(x), float(y), float(rng.uniform(-math.pi, math.pi)))
            else:
                start = (0.0, 0.0, 0.0)
            s = self.rest_state(*start)
            secs = rng.uniform(*self.warmup_secs)
            steps = int(round(secs / self.spec.step_secs))
            if steps > 0:
                ctrl = rng.uniform(self.spec.ctrl_lo, self.spec.ctrl_hi)
                s2, ok = self.step(s[None, :], ctrl[None, :], steps)
                s = s2[0] if ok[0] else self.rest_state(*start)
            out[k] = s if self.terrain else self.recentre(s)
        return out

    def recentre(self, s: np.ndarray) -> np.ndarray:
        """The same motion with the base at (0, 0) and heading 0."""
        s = s.copy()
        q = s[self.qadr + 3 : self.qadr + 7]
        yaw = quat_yaw(q)
        c, sn = math.cos(-yaw / 2), math.sin(-yaw / 2)
        rot = np.array([c, 0.0, 0.0, sn])
        q2 = np.zeros(4)
        mujoco.mju_mulQuat(q2, rot, q)
        s[self.qadr + 3 : self.qadr + 7] = q2 / np.linalg.norm(q2)
        s[self.qadr : self.qadr + 2] = 0.0
        # free joint: linear velocity in the world frame, angular velocity in the body frame
        vo = self.nq + self.vadr
        cy, sy = math.cos(-yaw), math.sin(-yaw)
        vx, vy = s[vo], s[vo + 1]
        s[vo], s[vo + 1] = cy * vx - sy * vy, sy * vx + cy * vy
        return s

    def chassis_grounded(self) -> bool:
        """Whether a chassis geom touches a ground geom in the current contacts."""
        con = self.data.contact
        if self.data.ncon == 0:
            return False
        g1, g2 = np.asarray(con.geom1), np.asarray(con.geom2)
        c1, c2 = np.isin(g1, self.chassis_geoms), np.isin(g2, self.chassis_geoms)
        e1, e2 = np.isin(g1, self.ground_geoms), np.isin(g2, self.ground_geoms)
        return bool(np.any((c1 & e2) | (c2 & e1)))

    def step(self, states: np.ndarray, controls: np.ndarray, steps: int, check: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """`steps` planner steps of each state under its control; whether each stayed valid (on
        terrain the chassis is checked after every planner step, as the planner does; `check`
        False: tilt and chassis are not checked, only finiteness and MuJoCo's warnings)."""
        out = np.empty_like(states)
        ok = np.ones(len(states), dtype=bool)
        controls = np.clip(controls, self.spec.ctrl_lo, self.spec.ctrl_hi)
        m, d = self.model, self.data
        for k in range(len(states)):
            self.restore(states[k])
            d.ctrl[:] = controls[k]
            d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number = 0
            grounded = False
            for _ in range(steps):
                for _ in range(self.spec.substeps):
                    mujoco.mj_step(m, d)
                if self.terrain and check and self.chassis_grounded():
                    grounded = True
                    break
            s = self.save()
            bad = grounded or not np.all(np.isfinite(s)) or d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number > 0
            if not bad and check:
                bad = quat_tilt(d.qpos[self.qadr + 3 : self.qadr + 7]) > self.max_tilt
            ok[k] = not bad
            out[k] = s
        return out, ok

    def pose(self, states: np.ndarray) -> np.ndarray:
        q = states[:, self.qadr : self.qadr + 7]
        yaw = np.array([quat_yaw(r[3:7]) for r in q])
        return np.stack([q[:, 0], q[:, 1], yaw], axis=1)

    def velocity_features(self, states: np.ndarray) -> np.ndarray:
        """Base velocity in the base's heading frame (forward, lateral), yaw rate, and the
        actuators' velocities (`actuator_velocity`: here the wheel pairs' mean speeds)."""
        out = np.zeros((len(states), self.velocity_dim))
        vo = self.nq + self.vadr
        for k, s in enumerate(states):
            yaw = quat_yaw(s[self.qadr + 3 : self.qadr + 7])
            c, sn = math.cos(yaw), math.sin(yaw)
            vx, vy = s[vo], s[vo + 1]
            fwd, lat = c * vx + sn * vy, -sn * vx + c * vy
            # angular velocity is in the body frame; its z component is the yaw rate when level
            wz = s[vo + 5]
            self.restore(s)
            mujoco.mj_forward(self.model, self.data)
            act_v = np.array(self.data.actuator_velocity)
            out[k, :3] = [fwd / self.max_speed, lat / self.max_speed, wz / math.pi]
            out[k, 3 : 3 + self.nu] = act_v / self.actuator_scale
            if self.terrain:
                out[k, 3 + self.nu :] = np.array(quat_roll_pitch(s[self.qadr + 3 : self.qadr + 7])) / self.max_tilt
        return out

    def velocity_feature_names(self) -> list[dict[str, object]]:
        names: list[dict[str, object]] = [
            {"name": "v_forward", "unit": "m/s", "scale": self.max_speed, "source": "base linear velocity in the heading frame, x"},
            {"name": "v_lateral", "unit": "m/s", "scale": self.max_speed, "source": "base linear velocity in the heading frame, y"},
            {"name": "yaw_rate", "unit": "rad/s", "scale": math.pi, "source": "base angular velocity (body frame), z"},
        ]
        for i in range(self.nu):
            nm = mujoco.mj_id2name(self.model, mujoco.mjtObj.mjOBJ_ACTUATOR, i) or f"actuator{i}"
            names.append({"name": f"{nm}_velocity", "unit": "actuator", "scale": self.actuator_scale, "source": f"actuator_velocity[{i}]"})
        if self.terrain:
            names += [
                {"name": "roll", "unit": "rad", "scale": self.max_tilt, "source": "base roll: Z-Y-X Euler angle about x (forward), left side up positive"},
                {"name": "pitch", "unit": "rad", "scale": self.max_tilt, "source": "base pitch: Z-Y-X Euler angle about y (left), nose down positive"},
            ]
        return names


def make_dynamics(spec: RobotSpec, terrain: bool = False):
    """The dynamics of a robot of any kind (`terrain`: a MuJoCo robot on a height field)."""
    if terrain and spec.kind != MUJOCO:
        raise ValueError(f"{spec.path}: terrain training needs a MuJoCo-simulated robot, not {spec.kind}")
    if spec.kind == FIRST_ORDER:
        return FirstOrderDrive(spec)
    if spec.kind == SECOND_ORDER:
        return SecondOrderDrive(spec)
    if spec.kind == UNICYCLE1:
        return Unicycle1(spec)
    if spec.kind == UNICYCLE2:
        return Unicycle2(spec)
    return MujocoDrive(spec, terrain=terrain)
