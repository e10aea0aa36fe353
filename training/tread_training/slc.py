"""The Supervised Learned Controller (SLC): the inverse of a discretised set of forward dynamics.

Paper, Section IV-A, "comparison alternative". The control x duration space is discretised into a
set of plans (one constant control held for a number of planner steps); every plan is propagated
from a set of fixed initial states (the robot at the origin, heading 0, velocities on a grid; for a
MuJoCo robot, moving states from `sample_initial`). For every initial state, a k-d tree over the
reached positions keeps the cheapest plan per neighbourhood (radius `radius_m`): plans are taken
in order of duration and one is kept only if no kept plan reached within the radius. An MLP is then
trained with mean squared error from the state difference to the plan.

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
from .evaluate import features_of_states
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
    #: Neighbourhood radius for "best plan per neighbourhood" (m).
    radius_m: float = 0.1
    net_arch: tuple[int, ...] = (64, 64)
    epochs: int = 300
    batch_size: int = 512
    learning_rate: float = 1e-3

    @staticmethod
    def for_robot(spec: RobotSpec, quick: bool = False) -> "SlcConfig":
        """Defaults per robot; `quick` shrinks the dataset and the training for the test suite."""
        if spec.kind == MUJOCO:
            c = SlcConfig(levels=7, max_steps=spec.hold_steps[1], initial_states=24, epochs=300)
        else:
            c = SlcConfig(max_steps=spec.hold_steps[1], initial_states=1 if spec.kind == "diff_drive_first_order" else 9)
        if quick:
            c = SlcConfig(**{**asdict(c), "epochs": 150, "initial_states": min(c.initial_states, 3)})
        return c


class SlcNet(nn.Module):
    """features -> (action, duration), all in [-1, 1]."""

    def __init__(self, n_in: int, n_out: int, arch: tuple[int, ...]):
        super().__init__()
        layers: list[nn.Module] = []
        last = n_in
        for h in arch:
            layers += [nn.Linear(last, h), nn.ReLU()]
            last = h
        layers += [nn.Linear(last, n_out), nn.Tanh()]
        self.net = nn.Sequential(*layers)

    def forward(self, features: torch.Tensor) -> torch.Tensor:
        return self.net(features)


@dataclass
class SlcDataset:
    """Inputs (features) and targets (plans) of the SLC, with how they were made."""

    x: np.ndarray
    y: np.ndarray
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
    xs, ys = [], []
    propagated = valid_count = 0
    for s0 in x0:
        states = np.repeat(s0[None, :], len(controls), axis=0)
        alive = np.ones(len(controls), dtype=bool)
        ends, plans = [], []
        for k in range(1, cfg.max_steps + 1):
            if isinstance(dyn, SecondOrderDrive):
                nxt = dyn.step_raw(states, controls, 1)  # the plan's raw control, as the planner applies it
                ok = np.all(np.isfinite(nxt), axis=1) & np.all(np.abs(nxt[:, 3:5]) <= dyn.lim, axis=1)
            else:
                nxt, ok = dyn.step(states, controls, 1)
            alive &= ok
            states = nxt
            propagated += len(controls)
            idx = np.flatnonzero(alive)
            valid_count += len(idx)
            pos = dyn.pose(states[idx])[:, :2]
            ends.append(pos)
            dur = np.full(len(idx), 2.0 * (k - 1) / max(cfg.max_steps - 1, 1) - 1.0)
            plans.append(np.concatenate([actions[idx], dur[:, None]], axis=1))
        ends_a, plans_a = np.concatenate(ends), np.concatenate(plans)
        # the initial state's frame is the world frame (origin, heading 0): reached points are δx
        near = np.linalg.norm(ends_a, axis=1) >= task.tolerance_m
        ends_a, plans_a = ends_a[near], plans_a[near]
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
        xs.append(feats)
        ys.append(plans_a[keep_a])
    return SlcDataset(np.concatenate(xs).astype(np.float32), np.concatenate(ys).astype(np.float32), propagated, valid_count)


def train_slc(spec: RobotSpec, task: TaskParams, cfg: SlcConfig, seed: int = 0) -> tuple[SlcNet, dict[str, float]]:
    """Build the dataset and fit the network; returns it and training figures."""
    torch.manual_seed(seed)
    t0 = time.time()
    data = build_dataset(spec, task, cfg, seed)
    t_data = time.time() - t0
    net = SlcNet(data.x.shape[1], data.y.shape[1], cfg.net_arch)
    opt = torch.optim.Adam(net.parameters(), lr=cfg.learning_rate)
    x, y = torch.tensor(data.x), torch.tensor(data.y)
    gen = torch.Generator().manual_seed(seed)
    loss_v = float("nan")
    for _ in range(cfg.epochs):
        perm = torch.randperm(len(x), generator=gen)
        for b in range(0, len(x), cfg.batch_size):
            i = perm[b : b + cfg.batch_size]
            opt.zero_grad()
            loss = torch.mean((net(x[i]) - y[i]) ** 2)
            loss.backward()
            opt.step()
    with torch.no_grad():
        loss_v = float(torch.mean((net(x) - y) ** 2))
    net.eval()
    return net, {
        "dataset_size": int(len(x)),
        "plans_propagated": int(data.propagated),
        "plans_valid": int(data.valid),
        "dataset_secs": t_data,
        "train_secs": time.time() - t0 - t_data,
        "final_mse": loss_v,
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
