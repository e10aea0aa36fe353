"""The Supervised Learned Controller (SLC): the inverse of a discretised set of forward dynamics.

Paper, Section IV-A, "comparison alternative". The control x duration space is discretised into a
set of plans (one constant control held for a number of planner steps); every plan is propagated
from a set of fixed initial states (the robot at the origin, heading 0, velocities on a grid; for a
MuJoCo robot, moving states from `sample_initial`). For every initial state, a k-d tree over the
reached positions keeps the cheapest plan per neighbourhood (radius `radius_m`): plans are taken
in order of duration and one is kept only if no kept plan reached within the radius.

Two models map a state difference to a plan with those (state difference, plan) pairs:
- `index` (the default): the dataset itself, looked up two plans deep (`SlcIndexNet`). The
  initial state nearest the robot's velocity is found first; each of its kept plans is scored
  by its duration plus what a second plan would still cost from where it ends, and the lowest
  score wins. Several plans reach points close to one δx in different ways (turn left briefly,
  or drive a long arc); a lookup keeps each where it belongs.
- `mse` (the paper's, kept for the record): an MLP regressing the plan with mean squared error,
  which averages such plans into one that reaches neither point.
Both export the same ONNX contract (features -> plan), so the planner runs either through the
same expansion. The lookup is made offline at a lattice of goals per initial state; the graph
finds the nearest initial state and lattice point and reads the decision (ArgMin, Round, Gather),
about as fast as the regression's network.

Input: the same feature vector as the RL policies (the goal in the robot's frame over the goal
scale, then the velocity features). Output: the plan as (action in [-1, 1]^m, duration in [-1, 1]),
duration -1 meaning 1 planner step and +1 meaning `max_steps`.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass

import numpy as np
import torch
from scipy.spatial import cKDTree
from torch import nn

from .dynamics import SecondOrderDrive, make_dynamics
from .envs import TaskParams
from .features import features_of_states
from .robots import MUJOCO, RobotSpec


@dataclass(frozen=True)
class SlcConfig:
    """The discretisation and the network."""

    #: Control levels per control dimension, from the lower to the upper bound.
    levels: int = 15
    #: Longest plan, in planner steps (the robot's `tread:hold_steps` maximum by default).
    max_steps: int = 50
    #: Initial velocity states: grid points per velocity dimension (analytic), or sampled states (MuJoCo).
    initial_states: int = 9
    #: Second order: propagate the plans as the planner and the evaluation run them, the track
    #: accelerations saturated at the speed bound every step. Off (the recipe before), a plan
    #: that would cross the bound is dropped there, and no plan reaches beyond top speed.
    saturate: bool = True
    #: `index`: seconds added per metre a single plan stays short of the goal in the lookahead's
    #: table (about 7 times the time a metre takes at the drives' top speeds).
    residual_s_per_m: float = 10.0
    #: `index`: the lookahead table's lattice points per goal-feature axis (41: 0.15 m at a 3 m
    #: goal scale).
    lookahead_grid: int = 41
    #: `index`: the decision table's lattice points per goal-feature axis: the lookup is made
    #: offline at these goals, and the planner reads the nearest (121: 5 cm at a 3 m goal scale).
    decision_grid: int = 121
    #: `index`: plans whose score is within this many planner steps of the best count as equal,
    #: and the longest of them is given out (the planner keeps only the first plan; 0: the best
    #: score alone, the lookup of before; at most `max_steps`).
    commit_steps: int = 5
    #: Neighbourhood radius for "best plan per neighbourhood" (m).
    radius_m: float = 0.1
    #: `index` (the lookup) or `mse` (the paper's regression); see the module's text.
    model: str = "index"
    #: The `mse` network's hidden layers.
    net_arch: tuple[int, ...] = (64, 64)
    epochs: int = 300
    batch_size: int = 512
    learning_rate: float = 1e-3

    @staticmethod
    def for_robot(spec: RobotSpec, quick: bool = False, model: str = "index") -> "SlcConfig":
        """Defaults per robot; `quick` shrinks the dataset and the training for the test suite."""
        if model not in MODELS:
            raise ValueError(f"SLC model {model!r}: one of {', '.join(MODELS)}")
        paper = model == "mse"  # the recipe as the paper's SLC had it, for the record
        # decision tables at a third to a half of the goal tolerance per cell (0.3 m and 0.2 m)
        if spec.kind == MUJOCO:
            c = SlcConfig(levels=7, max_steps=spec.hold_steps[1], initial_states=24, epochs=300, model=model, decision_grid=81)
        elif spec.kind == "diff_drive_first_order":
            c = SlcConfig(max_steps=spec.hold_steps[1], initial_states=1, model=model)
        else:
            # a lookup wants initial speeds closer together than a regression could use; 225
            # initial states: a 10 cm table keeps the file under 2 MB
            c = SlcConfig(
                max_steps=spec.hold_steps[1], initial_states=9 if paper else 15, model=model, saturate=not paper, decision_grid=61
            )
        if quick:
            c = SlcConfig(**{**asdict(c), "epochs": 150, "initial_states": min(c.initial_states, 3)})
        return c


#: The SLC's models (see the module's text).
MODELS = ("index", "mse")


class SlcNet(nn.Module):
    """The paper's SLC: features -> (action, duration), all in [-1, 1], by regression."""

    def __init__(self, n_in: int, n_out: int, arch: tuple[int, ...]):
        super().__init__()
        layers: list[nn.Module] = []
        last = n_in
        for h in arch:
            layers += [nn.Linear(last, h), nn.ReLU()]
            last = h
        self.n_in = n_in
        self.net = nn.Sequential(*layers, nn.Linear(last, n_out), nn.Tanh())

    def forward(self, features: torch.Tensor) -> torch.Tensor:
        return self.net(features)


#: The most cells (initial states x lattice points) a lookup table may have: its keys are
#: float32 sums of cell indices, exact below 2^24.
KEY_LIMIT = 2**24


class SlcIndexNet(nn.Module):
    """The SLC as a lookup in its dataset, two plans deep, tabulated.

    For features (goal, velocity): the initial state nearest in velocity features is found, and
    each of its kept plans is scored by its duration plus what the rest would cost from where it
    ends: a table, per initial state, of the best single plan toward a goal (its duration plus
    `residual_s_per_m` per metre it stays short), read at the goal seen from the plan's end
    state, from the initial state nearest that end's velocity (a goal beyond the goal scale is
    read at the scale, and the metres beyond it count as short). A plan that ends within half
    the tolerance of the goal scores its duration plus its own residual instead, when that is
    lower. Of the plans within `commit_steps` planner steps of the lowest score, the longest is
    given out: the planner keeps only the first plan, and two splits of one motion score alike
    (before, the first plan toward a goal 2 m ahead went 0.9 m of it). So where one plan reaches the goal, the
    fastest such plan wins; where none does (a goal behind a robot moving forward fast), a plan
    that sets up a second one wins instead of the plan ending nearest the goal, which may be one
    that barely moves.

    That lookup (`choose`) is made offline for every initial state at the goals of a D x D
    lattice over the goal features [-1, 1]^2 (`decision_grid`), and the graph reads the
    decision at the lattice point nearest the goal: a few small operations per query, not a
    scan of the state's plans. Tables: `starts` (S, velocity features, float32; with
    `starts_t2` and `starts_sq` for the nearest one); `decision`
    (S * D * D, int16), the winning plan's slot in its state's block of P; `plans`
    (S * P, action + duration, float32), padded per state to the most plans any state kept."""

    #: A score no real plan reaches (padding slots).
    NEVER = 1.0e9

    def __init__(self, n_in: int, data: "SlcDataset", spec: RobotSpec, task: TaskParams, cfg: "SlcConfig"):
        super().__init__()
        self.n_in = n_in
        self.scale = float(task.goal_scale)
        self.grid = int(cfg.lookahead_grid)
        self.d = int(cfg.decision_grid)
        n_starts = len(data.starts)
        # table keys are float32 sums of cell indices: exact below 2^24 (and tables that size
        # are already 33 MB of int16), so both lattices are checked before anything is built
        for name, g in (("lookahead_grid", self.grid), ("decision_grid", self.d)):
            if not 2 <= g or n_starts * g * g > KEY_LIMIT:
                raise ValueError(
                    f"SLC {name} {g}: at least 2, and {n_starts} initial states x {name}^2 at most {KEY_LIMIT} cells"
                )
        steps = cfg.commit_steps
        if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or not 0 <= steps <= cfg.max_steps:
            raise ValueError(f"SLC commit_steps {steps!r}: a whole number of planner steps in [0, max_steps = {cfg.max_steps}]")
        counts = np.bincount(data.start, minlength=n_starts)
        if counts.min() == 0:
            raise ValueError("an initial state kept no plan")
        order = np.argsort(data.start, kind="stable")
        if not np.array_equal(order, np.arange(len(order))):
            raise ValueError("the dataset's pairs must be grouped by initial state")
        p = int(counts.max())
        if p > np.iinfo(np.int16).max:
            raise ValueError(f"an initial state kept {p} plans; the decision table holds at most {np.iinfo(np.int16).max}")
        secs = duration_of(data.y[:, -1], cfg.max_steps) * spec.step_secs
        if n_starts > 1:
            nxt = cKDTree(data.starts).query(data.end_velocity)[1]
        else:
            nxt = np.zeros(len(data.y), dtype=int)
        # slot of each pair in its state's padded block
        slot = np.arange(len(data.y)) - np.concatenate([[0], np.cumsum(counts)[:-1]])[data.start]
        ex, ey, th = (np.asarray(data.end_pose[:, k], dtype=np.float64) for k in range(3))
        c, s = np.cos(th), np.sin(th)
        # the goal seen from each end pose, affine in the goal features (g = scale * f):
        # gx = c (g0 - ex) + s (g1 - ey), gy = c (g1 - ey) - s (g0 - ex); x in the first P columns
        frame = np.zeros((n_starts, 2, 2 * p))
        origin = np.zeros((n_starts, 2 * p))
        frame[data.start, 0, slot], frame[data.start, 1, slot] = self.scale * c, self.scale * s
        frame[data.start, 0, p + slot], frame[data.start, 1, p + slot] = -self.scale * s, self.scale * c
        origin[data.start, slot] = -(c * ex + s * ey)
        origin[data.start, p + slot] = s * ex - c * ey
        secs_t = np.full((n_starts, p), self.NEVER)
        secs_t[data.start, slot] = secs
        base = np.zeros((n_starts, p))
        base[data.start, slot] = nxt * (self.grid * self.grid)
        plans = np.zeros((n_starts * p, data.y.shape[1]))
        plans[data.start * p + slot] = data.y
        f32 = lambda a: torch.tensor(np.asarray(a, dtype=np.float32))  # noqa: E731
        # the scorer's tables, for `choose` (not exported)
        self.p = p
        self.frame, self.origin, self.secs = f32(frame), f32(origin), f32(secs_t)
        self.base = f32(base)  # integers below 2^24: exact in float32
        self.rest = f32(rest_table(data, secs, task, self.grid, cfg.residual_s_per_m).reshape(-1))
        self.residual = float(cfg.residual_s_per_m)
        self.hit = 0.5 * float(task.tolerance_m)
        self.window = float(cfg.commit_steps) * spec.step_secs
        lattice = np.linspace(-1.0, 1.0, self.d)
        gx, gy = np.meshgrid(lattice, lattice, indexing="ij")
        goals = torch.tensor(np.stack([gx.ravel(), gy.ravel()], axis=1), dtype=torch.float32)
        decision = np.stack([self.choose(i, goals).numpy() for i in range(n_starts)]).astype(np.int16)
        self.register_buffer("starts", f32(data.starts))
        self.register_buffer("decision", torch.tensor(decision.reshape(-1)))
        self.register_buffer("plans", f32(plans))
        self.register_buffer("cell_weight", f32([[self.d], [1.0]]))
        self.register_buffer("starts_t2", 2.0 * self.starts.T.contiguous())
        self.register_buffer("starts_sq", torch.sum(self.starts * self.starts, dim=1)[None, :])

    @torch.no_grad()
    def choose(self, state: int, goals: torch.Tensor, batch: int = 4096) -> torch.Tensor:
        """The lookup itself: for initial state `state` and goal features `goals` (n, 2), the slot
        of the winning plan in the state's block (n,), by the score of the class text."""
        half = 0.5 * (self.grid - 1)
        frame, origin, secs, base = self.frame[state], self.origin[state], self.secs[state], self.base[state]
        out = []
        for b in range(0, len(goals), batch):
            xy = (goals[b : b + batch] @ frame + origin).reshape(-1, 2, self.p)
            dist = torch.sqrt(torch.sum(xy * xy, dim=1) + 1e-12)  # (n, P): the rotation keeps lengths
            # the goal read at the scale when beyond it, on the lattice over [-scale, scale]^2
            cells = torch.round(xy * (half / torch.clamp(dist, min=self.scale))[:, None, :] + half)
            flat = base + cells[:, 0, :] * self.grid + cells[:, 1, :]
            # a goal beyond the goal scale: the metres beyond it are short too
            score = secs + self.rest[flat.long()] + torch.clamp(dist - self.scale, min=0.0) * self.residual
            # a plan that ends at the goal (within half the tolerance) needs no second one
            score = torch.where(dist <= self.hit, torch.minimum(score, secs + self.residual * dist), score)
            # the planner keeps only the first plan, so of the plans within the window of the best
            # score, the longest: splits of one motion into two plans score alike (the tables'
            # lattices decide between them), and the first plan should carry most of it
            near = score <= torch.min(score, dim=1, keepdim=True).values + self.window
            out.append(torch.argmax(torch.where(near, secs, torch.full_like(secs, -1.0)), dim=1))
        return torch.cat(out)

    def forward(self, features: torch.Tensor) -> torch.Tensor:
        d, half = self.d, 0.5 * (self.d - 1)
        # the nearest lattice point's cell, as a float key (below 2^24: exact)
        cells = torch.clamp(torch.round(features[:, :2] * half + half), 0, d - 1)
        key = (cells @ self.cell_weight)[:, 0]
        if self.starts.shape[0] == 1:
            return self.plans[self.decision[key.long()].long()]
        # the nearest initial state: argmin of |s|^2 - 2 v.s, one matrix product
        i = torch.argmin(self.starts_sq - features[:, 2:] @ self.starts_t2, dim=1)
        slot = self.decision[(key + i * (d * d)).long()]
        return self.plans[i * self.p + slot.long()]


def rest_table(data: "SlcDataset", secs: np.ndarray, task: TaskParams, grid: int, residual_s_per_m: float) -> np.ndarray:
    """Per initial state, on a `grid` x `grid` lattice over the goal features [-1, 1]^2: the best
    single plan's duration plus `residual_s_per_m` per metre its end stays from the goal. Shape
    (S, grid * grid), float32."""
    lattice = np.linspace(-1.0, 1.0, grid)
    gx, gy = np.meshgrid(lattice, lattice, indexing="ij")
    goals = np.stack([gx.ravel(), gy.ravel()], axis=1) * task.goal_scale  # metres, (G*G, 2)
    out = np.zeros((len(data.starts), len(goals)), dtype=np.float32)
    for i in range(len(data.starts)):
        rows = np.flatnonzero(data.start == i)
        ends = data.end_pose[rows, :2]
        best = np.full(len(goals), np.inf)
        for b in range(0, len(rows), 256):
            d = np.linalg.norm(goals[:, None, :] - ends[None, b : b + 256, :], axis=2)
            best = np.minimum(best, np.min(secs[rows[b : b + 256]][None, :] + residual_s_per_m * d, axis=1))
        out[i] = best
    return out


@dataclass
class SlcDataset:
    """Inputs (features) and targets (plans) of the SLC, with how they were made."""

    x: np.ndarray
    y: np.ndarray
    #: The initial state (row of `starts`) each pair was propagated from.
    start: np.ndarray
    #: The initial states' velocity features, one row per initial state.
    starts: np.ndarray
    #: Where each plan ends: pose (x, y, theta) in its initial state's frame, and velocity features.
    end_pose: np.ndarray
    end_velocity: np.ndarray
    #: Plans propagated, and how many were valid.
    propagated: int
    valid: int


def duration_of(norm: np.ndarray, max_steps: int) -> np.ndarray:
    """Planner steps from the normalised duration (rounded, at least 1)."""
    return np.clip(np.rint(1.0 + (np.asarray(norm) + 1.0) * 0.5 * (max_steps - 1)), 1, max_steps).astype(int)


def initial_states(spec: RobotSpec, cfg: SlcConfig, rng: np.random.Generator, dyn) -> np.ndarray:
    """The fixed initial states: origin, heading 0; velocities on a grid (analytic) or sampled."""
    if spec.kind == MUJOCO:
        return np.concatenate([dyn.rest_state()[None, :], dyn.sample_initial(rng, cfg.initial_states - 1)])
    if isinstance(dyn, SecondOrderDrive):
        g = np.linspace(-dyn.lim, dyn.lim, cfg.initial_states)
        vl, vr = np.meshgrid(g, g, indexing="ij")
        s = np.zeros((vl.size, 5))
        s[:, 3], s[:, 4] = vl.ravel(), vr.ravel()
        return s
    return np.zeros((1, dyn.state_dim))


def build_dataset(spec: RobotSpec, task: TaskParams, cfg: SlcConfig, seed: int = 0) -> SlcDataset:
    """Propagate every plan from every initial state and keep the best plan per neighbourhood."""
    dyn = make_dynamics(spec)
    rng = np.random.default_rng(seed)
    x0 = initial_states(spec, cfg, rng, dyn)
    m = spec.control_dim
    grids = np.meshgrid(*[np.linspace(-1.0, 1.0, cfg.levels)] * m, indexing="ij")
    actions = np.stack([g.ravel() for g in grids], axis=1)
    controls = spec.control_of_action(actions)
    xs, ys, start, end_pose, end_velocity = [], [], [], [], []
    propagated = valid_count = 0
    for n0, s0 in enumerate(x0):
        states = np.repeat(s0[None, :], len(controls), axis=0)
        alive = np.ones(len(controls), dtype=bool)
        ends, vels, plans = [], [], []
        for k in range(1, cfg.max_steps + 1):
            if isinstance(dyn, SecondOrderDrive) and not cfg.saturate:
                nxt = dyn.step_raw(states, controls, 1)  # the raw control; a plan ends at the speed bound
                ok = np.all(np.isfinite(nxt), axis=1) & np.all(np.abs(nxt[:, 3:5]) <= dyn.lim, axis=1)
            else:
                nxt, ok = dyn.step(states, controls, 1)
            alive &= ok
            states = nxt
            propagated += len(controls)
            idx = np.flatnonzero(alive)
            valid_count += len(idx)
            pose = dyn.pose(states[idx])
            ends.append(pose)
            vels.append(dyn.velocity_features(states[idx]))
            dur = np.full(len(idx), 2.0 * (k - 1) / max(cfg.max_steps - 1, 1) - 1.0)
            plans.append(np.concatenate([actions[idx], dur[:, None]], axis=1))
        poses_a, vels_a, plans_a = np.concatenate(ends), np.concatenate(vels), np.concatenate(plans)
        ends_a = poses_a[:, :2]
        # the initial state's frame is the world frame (origin, heading 0): reached points are δx
        near = np.linalg.norm(ends_a, axis=1) >= task.tolerance_m
        ends_a, poses_a, vels_a, plans_a = ends_a[near], poses_a[near], vels_a[near], plans_a[near]
        order = np.argsort(plans_a[:, -1], kind="stable")
        tree = cKDTree(ends_a)
        covered = np.zeros(len(ends_a), dtype=bool)
        keep = []
        for i in order:
            if covered[i]:
                continue
            keep.append(i)
            covered[tree.query_ball_point(ends_a[i], cfg.radius_m)] = True
        keep_a = np.array(keep)
        feats = features_of_states(dyn, np.repeat(s0[None, :], len(keep_a), axis=0), ends_a[keep_a], task.goal_scale)
        end_pose.append(poses_a[keep_a])
        end_velocity.append(vels_a[keep_a])
        xs.append(feats)
        ys.append(plans_a[keep_a])
        start.append(np.full(len(keep_a), n0))
    starts = dyn.velocity_features(x0).astype(np.float32)
    return SlcDataset(
        np.concatenate(xs).astype(np.float32),
        np.concatenate(ys).astype(np.float32),
        np.concatenate(start),
        starts,
        np.concatenate(end_pose),
        np.concatenate(end_velocity).astype(np.float32),
        propagated,
        valid_count,
    )


def train_slc(spec: RobotSpec, task: TaskParams, cfg: SlcConfig, seed: int = 0) -> tuple[nn.Module, dict[str, float]]:
    """Build the dataset and fit the model (`cfg.model`); returns it and training figures."""
    if cfg.model not in MODELS:
        raise ValueError(f"SLC model {cfg.model!r}: one of {', '.join(MODELS)}")
    torch.manual_seed(seed)
    t0 = time.time()
    data = build_dataset(spec, task, cfg, seed)
    t_data = time.time() - t0
    x, y = torch.tensor(data.x), torch.tensor(data.y)
    net: nn.Module
    if cfg.model == "index":
        net = SlcIndexNet(data.x.shape[1], data, spec, task, cfg)
    else:
        net = SlcNet(data.x.shape[1], data.y.shape[1], cfg.net_arch)
        opt = torch.optim.Adam(net.parameters(), lr=cfg.learning_rate)
        gen = torch.Generator().manual_seed(seed)
        for _ in range(cfg.epochs):
            perm = torch.randperm(len(x), generator=gen)
            for b in range(0, len(x), cfg.batch_size):
                i = perm[b : b + cfg.batch_size]
                opt.zero_grad()
                loss = torch.mean((net(x[i]) - y[i]) ** 2)
                loss.backward()
                opt.step()
    net.eval()
    with torch.no_grad():
        # how far the plan given out is from each pair's own plan: the regression averages
        # plans, the two-plan lookup may prefer another plan where it is faster
        mse = float(torch.mean((net(x) - y) ** 2))
    return net, {
        "dataset_size": int(len(x)),
        "plans_propagated": int(data.propagated),
        "plans_valid": int(data.valid),
        "dataset_secs": t_data,
        "train_secs": time.time() - t0 - t_data,
        "final_mse": mse,
    }


def rollout_plans(spec: RobotSpec, task: TaskParams, slc, initial: np.ndarray, goals: np.ndarray, max_steps: int) -> np.ndarray:
    """Run the SLC as the planner uses it: query a plan, execute it open-loop (stopping early if
    the goal is reached on the way), query again from where it ended, until the episode time.
    Returns the time (s) each goal is reached, inf if not. `slc`: features -> plans (n, m + 1)."""
    dyn = make_dynamics(spec)
    n = len(initial)
    states = initial.copy()
    times = np.full(n, np.inf)
    active = np.ones(n, dtype=bool)
    remaining = np.zeros(n, dtype=int)
    controls = np.zeros((n, spec.control_dim))
    horizon = task.episode_decisions * task.decision_steps
    for k in range(horizon):
        need = active & (remaining == 0)
        if need.any():
            idx = np.flatnonzero(need)
            plans = np.asarray(slc(features_of_states(dyn, states[idx], goals[idx], task.goal_scale)), dtype=np.float64)
            controls[idx] = spec.control_of_action(plans[:, :-1])
            remaining[idx] = duration_of(plans[:, -1], max_steps)
        idx = np.flatnonzero(active)
        if len(idx) == 0:
            break
        # the second-order drive saturates accelerations at its speed bound, as for the RL policies
        s2, ok = dyn.step(states[idx], controls[idx], 1)
        states[idx] = s2
        remaining[idx] -= 1
        reached = ok & (np.linalg.norm(dyn.pose(s2)[:, :2] - goals[idx], axis=1) <= task.tolerance_m)
        times[idx[reached]] = (k + 1) * spec.step_secs
        active[idx[reached | ~ok]] = False
    return times
