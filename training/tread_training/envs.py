"""Goal-conditioned environments: reach a local goal in an empty world, sparse reward -1/0.

Re-parameterised as the paper says (Section IV-A): every episode starts with the robot at the
origin with heading 0, its velocities sampled within their bounds; the goal is a point at a random
bearing and a distance sized for local goals. A pose task (`TaskParams.heading_weight` set: the
robots whose file gives `tread:goal_weights`, dynobench's unicycles) adds a random heading to the
goal, reached when |position error| + heading_weight |heading error| is within the tolerance.
Episodes end only at the time limit (or when the robot leaves its valid states: tipped,
non-finite, beyond a state bound), never on success: SB3's Hindsight Experience Replay relabels
rewards, not done flags, so a success-termination would be wrong for relabelled goals. `info["is_success"]` reports reaching the goal.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import asdict, dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from .dynamics import make_dynamics
from .features import POSE_DIM
from .robots import MUJOCO, SECOND_ORDER, UNICYCLE1, UNICYCLE2, RobotSpec, load_robot


@dataclass(frozen=True)
class TaskParams:
    """The goal-reaching task a policy is trained on; recorded in its card."""

    #: A goal counts as reached within this distance (m).
    tolerance_m: float
    #: Goals are drawn at distances uniform in this range (m); also the feature scale (max).
    goal_distance_m: tuple[float, float]
    #: Planner steps per decision (the control is held that long).
    decision_steps: int
    #: Decisions per episode.
    episode_decisions: int
    #: Pose goals: metres per radian of heading error in the goal distance (`None`: the goal is
    #: a point, reached at any heading).
    heading_weight: float | None = None
    #: Episodes on generated terrain (`terrain.py`; MuJoCo robots only): a new ground every
    #: episode, its roughness raised by the curriculum in training, full in the evaluation.
    terrain: bool = False

    @staticmethod
    def default_for(spec: RobotSpec, goals: str = "auto") -> "TaskParams":
        """Defaults sized for the planner's local goals (a few metres) and each robot's speed.
        `goals`: `point`, `pose`, or `auto` (poses for the robots whose file gives
        `tread:goal_weights`, points for the others)."""
        if goals not in ("auto", "point", "pose"):
            raise ValueError(f"goals is {goals!r}; expected auto, point or pose")
        task = TaskParams._default_for(spec)
        if goals == "point" and task.pose_goals:
            return TaskParams(task.tolerance_m, task.goal_distance_m, task.decision_steps, task.episode_decisions)
        if goals == "pose" and not task.pose_goals:
            w = spec.goal_weights[1] if spec.goal_weights is not None else 0.5
            return TaskParams(task.tolerance_m, task.goal_distance_m, task.decision_steps, task.episode_decisions, heading_weight=w)
        return task

    def on_terrain(self) -> "TaskParams":
        """The same task on generated terrain."""
        return TaskParams(self.tolerance_m, self.goal_distance_m, self.decision_steps, self.episode_decisions, self.heading_weight, terrain=True)

    @staticmethod
    def _default_for(spec: RobotSpec) -> "TaskParams":
        if spec.kind == MUJOCO:
            # 0.1 s decisions on the 0.05 s planner step; a 10 s episode
            return TaskParams(0.3, (0.4, 4.0), 2, 100)
        if spec.kind == SECOND_ORDER:
            # accelerations of 0.2 m/s^2 need longer to turn around: a 15 s episode
            return TaskParams(0.2, (0.3, 3.0), 1, 150)
        if spec.kind in (UNICYCLE1, UNICYCLE2):
            # dynobench's unicycles: 0.5 m/s, 0.5 rad/s (a half turn takes 6.3 s), goals that are
            # poses in the file's weighted distance, to 0.1 (the planner's finisher takes them
            # the rest of the way, to dynobench's 0.03); a 20 s episode, 30 s with accelerations
            w = spec.goal_weights[1] if spec.goal_weights is not None else None
            return TaskParams(0.1, (0.3, 3.0), 1, 200 if spec.kind == UNICYCLE1 else 300, heading_weight=w)
        return TaskParams(0.2, (0.3, 3.0), 1, 100)

    @property
    def pose_goals(self) -> bool:
        """Whether goals carry a heading."""
        return self.heading_weight is not None

    def goal_distance(self, poses: np.ndarray, goals: np.ndarray) -> np.ndarray:
        """Distance of poses (n, >=2: x, y, theta) from goals ((n, 2) points, (n, 3) poses for a
        pose task): Euclidean, plus heading_weight |heading error| for a pose task."""
        poses, goals = np.atleast_2d(poses), np.atleast_2d(goals)
        d = np.linalg.norm(poses[:, :2] - goals[:, :2], axis=1)
        if self.heading_weight is not None:
            e = np.mod(poses[:, 2] - goals[:, 2] + math.pi, 2.0 * math.pi) - math.pi
            d = d + self.heading_weight * np.abs(e)
        return d

    @property
    def goal_scale(self) -> float:
        """The feature scale: goals farther than this are clipped to it."""
        return self.goal_distance_m[1]

    def to_dict(self) -> dict[str, Any]:
        """For the card."""
        d = asdict(self)
        d["goal_distance_m"] = list(self.goal_distance_m)
        return d


def discrete_actions(dim: int) -> np.ndarray:
    """The 3^dim controls of DQN: each dimension at its minimum, middle or maximum, as actions."""
    return np.array(list(itertools.product([-1.0, 0.0, 1.0], repeat=dim)), dtype=np.float32)


def sample_goals(rng: np.random.Generator, n: int, task: TaskParams) -> np.ndarray:
    """Goals around the origin: distance uniform in the range, bearing uniform; for a pose task
    a heading uniform in [-pi, pi) as a third column."""
    r = rng.uniform(task.goal_distance_m[0], task.goal_distance_m[1], size=n)
    a = rng.uniform(-math.pi, math.pi, size=n)
    g = np.stack([r * np.cos(a), r * np.sin(a)], axis=1)
    if task.pose_goals:
        g = np.concatenate([g, rng.uniform(-math.pi, math.pi, size=(n, 1))], axis=1)
    return g


def place_goals(dyn, initial: np.ndarray, goals: np.ndarray) -> np.ndarray:
    """Goals drawn around the origin (`sample_goals`), moved to the start states they belong to:
    on terrain the robot starts where it stands (a flat start is at the origin: unchanged)."""
    if not getattr(dyn, "terrain", False):
        return goals
    goals = goals.copy()
    goals[:, :2] += dyn.pose(initial)[:, :2]
    return goals


def goal_distance(achieved: np.ndarray, desired: np.ndarray, heading_weight: float | None = None) -> np.ndarray:
    """Distance between goals over the last axis: points (x, y), or with `heading_weight`, poses
    as (x, y, cos theta, sin theta) (how the environment writes them, so that HER can relabel)."""
    achieved, desired = np.asarray(achieved), np.asarray(desired)
    d = np.linalg.norm(achieved[..., :2] - desired[..., :2], axis=-1)
    if heading_weight is not None:
        c = achieved[..., 2] * desired[..., 2] + achieved[..., 3] * desired[..., 3]
        s = achieved[..., 2] * desired[..., 3] - achieved[..., 3] * desired[..., 2]
        d = d + heading_weight * np.abs(np.arctan2(s, c))
    return d


def goal_vector(goal: np.ndarray, pose_goals: bool) -> np.ndarray:
    """A goal as the environment writes it: (x, y), or (x, y, cos theta, sin theta) for a pose."""
    goal = np.asarray(goal, dtype=np.float64)
    if not pose_goals:
        return goal[:2].copy()
    return np.array([goal[0], goal[1], math.cos(goal[2]), math.sin(goal[2])])


class GoalReachEnv(gym.Env):
    """Reach a goal point from a re-parameterised start. Actions in [-1, 1]^m map affinely to the
    robot's control bounds (DQN: one of 3^m discrete actions). One step = one decision."""

    metadata = {"render_modes": []}

    def __init__(self, robot: RobotSpec | str, task: TaskParams | None = None, discrete: bool = False):
        super().__init__()
        self.spec_robot = robot if isinstance(robot, RobotSpec) else load_robot(robot)
        self.task = task or TaskParams.default_for(self.spec_robot)
        self.dyn = make_dynamics(self.spec_robot, terrain=self.task.terrain)
        #: Terrain episodes: the roughness of the next episode's ground (the curriculum sets it).
        self.roughness = 1.0
        m = self.spec_robot.control_dim
        self.discrete = discrete
        self.table = discrete_actions(m)
        if discrete:
            self.action_space: gym.Space = gym.spaces.Discrete(len(self.table))
        else:
            self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(m,), dtype=np.float32)
        obs_dim = POSE_DIM + self.dyn.velocity_dim
        goal_dim = 4 if self.task.pose_goals else 2
        big = 1e6  # finite: SB3 compares spaces when loading a model
        self.observation_space = gym.spaces.Dict(
            {
                "observation": gym.spaces.Box(-big, big, shape=(obs_dim,), dtype=np.float64),
                "achieved_goal": gym.spaces.Box(-big, big, shape=(goal_dim,), dtype=np.float64),
                "desired_goal": gym.spaces.Box(-big, big, shape=(goal_dim,), dtype=np.float64),
            }
        )
        self._state = np.zeros((1, self.dyn.state_dim))
        self._goal = np.zeros(3 if self.task.pose_goals else 2)
        self._t = 0

    # -- gymnasium API -------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        if self.task.terrain:
            from . import terrain

            self.dyn.set_ground(terrain.generate(self.np_random, self.roughness))
        self._state = self.dyn.sample_initial(self.np_random, 1)
        self._goal = place_goals(self.dyn, self._state, sample_goals(self.np_random, 1, self.task))[0]
        if options and "goal" in options:
            self._goal = np.asarray(options["goal"], dtype=np.float64)
        self._t = 0
        return self._obs(), {"is_success": self._success()}

    def step(self, action):
        control = self.control_of(action)
        self._state, ok = self.dyn.step(self._state, control[None, :], self.task.decision_steps)
        self._t += 1
        obs = self._obs()
        reward = float(self.compute_reward(obs["achieved_goal"], obs["desired_goal"], {}))
        terminated = not bool(ok[0])
        if terminated:
            reward = -1.0
        truncated = self._t >= self.task.episode_decisions
        return obs, reward, terminated, truncated, {"is_success": self._success() and not terminated}

    def compute_reward(self, achieved_goal, desired_goal, info) -> np.ndarray | float:
        """0 within the tolerance, -1 otherwise; vectorised over leading axes (HER calls it on batches)."""
        d = goal_distance(achieved_goal, desired_goal, self.task.heading_weight)
        r = -(d > self.task.tolerance_m).astype(np.float64)
        return r if np.ndim(r) else float(r)

    def set_roughness(self, roughness: float) -> None:
        """Terrain episodes: the roughness of the grounds drawn from the next reset on."""
        self.roughness = float(roughness)

    # -- helpers ---------------------------------------------------------------------------------
    def control_of(self, action) -> np.ndarray:
        """The control an action stands for, after the robot's own saturation rules."""
        if self.discrete:
            a = self.table[int(np.asarray(action).reshape(-1)[0])]
        else:
            a = np.asarray(action, dtype=np.float64).reshape(-1)
        return self.spec_robot.control_of_action(a)

    def _obs(self) -> dict[str, np.ndarray]:
        pose = self.dyn.pose(self._state)[0]
        vel = self.dyn.velocity_features(self._state)[0]
        o = np.concatenate([[pose[0], pose[1], math.cos(pose[2]), math.sin(pose[2])], vel])
        pg = self.task.pose_goals
        return {"observation": o, "achieved_goal": goal_vector(pose, pg), "desired_goal": goal_vector(self._goal, pg)}

    def _success(self) -> bool:
        return bool(self.task.goal_distance(self.dyn.pose(self._state), self._goal[None, :])[0] <= self.task.tolerance_m)
