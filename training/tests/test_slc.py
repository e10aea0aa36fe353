"""The SLC's dataset: each kept plan reaches the point its input names, cheapest per neighbourhood."""

import numpy as np

from tread_training.dynamics import make_dynamics
from tread_training.envs import TaskParams
from tread_training.robots import load_robot
from tread_training.slc import SlcConfig, build_dataset, duration_of


def test_dataset_plans_reach_their_goals_and_are_the_cheapest_nearby():
    spec = load_robot("first-order")
    task = TaskParams.default_for(spec)
    cfg = SlcConfig(levels=7, max_steps=30, initial_states=1, radius_m=0.15)
    data = build_dataset(spec, task, cfg)
    dyn = make_dynamics(spec)
    # replay every kept plan from the origin: it ends where its input says the goal is
    controls = spec.control_of_action(data.y[:, :2].astype(np.float64))
    steps = duration_of(data.y[:, 2], cfg.max_steps)
    ends = np.array([dyn.step(np.zeros((1, 3)), c[None, :], int(k))[0][0, :2] for c, k in zip(controls, steps)])
    goals = data.x[:, :2].astype(np.float64) * task.goal_scale
    inside = np.linalg.norm(goals, axis=1) < task.goal_scale - 1e-6  # farther ones were clipped
    np.testing.assert_allclose(ends[inside], goals[inside], atol=1e-5)
    # kept points are at least a radius apart (one per neighbourhood)
    d = np.linalg.norm(ends[:, None, :] - ends[None, :, :], axis=2) + np.eye(len(ends)) * 1e9
    assert d.min() > cfg.radius_m - 1e-9
    assert data.propagated == 7 * 7 * 30


def test_the_lookup_reaches_goals_the_regression_averages_away():
    """First order, the same 200 protocol goals: the lookup (index) reaches nearly all of them,
    the paper's MSE regression misses some (it averages plans that reach nearby points in
    different ways), and the lookup is no slower where both reach."""
    import torch

    from tread_training.evaluate import evaluate
    from tread_training.policies import as_policy
    from tread_training.slc import train_slc

    torch.set_num_threads(1)
    spec = load_robot("first-order")
    task = TaskParams.default_for(spec)
    scores = {}
    for model in ("index", "mse"):
        cfg = SlcConfig.for_robot(spec, quick=True, model=model)
        net, _ = train_slc(spec, task, cfg)
        scores[model] = evaluate(spec, task, as_policy(net), trials=2, goals=100, seed=99, plans_max_steps=cfg.max_steps)
    assert scores["index"].success_rate >= 0.97, scores
    assert scores["index"].success_rate > scores["mse"].success_rate, scores
    assert scores["index"].mean_cost_s < scores["mse"].mean_cost_s, scores


def test_the_lookahead_turns_back_for_a_goal_behind_its_motion(tmp_path):
    """Second order reversing at top speed, goal 1 m ahead: no single constant-acceleration plan
    of at most 5 s gets there (braking from -0.7 m/s at 0.2 m/s^2 alone takes 3.5 s and 1.2 m
    backwards). Chaining the plan whose end is nearest the goal (a plain nearest-neighbour lookup
    in the same dataset) never gets there; the two-plan lookahead does, in the episode. Its ONNX
    export gives the same plans as torch."""
    import onnxruntime as ort
    import torch
    from scipy.spatial import cKDTree

    from tread_training.export import INPUT, export_onnx
    from tread_training.slc import rollout_plans, train_slc

    torch.set_num_threads(1)
    spec = load_robot("second-order")
    task = TaskParams.default_for(spec)
    cfg = SlcConfig(levels=7, max_steps=50, initial_states=5)
    net, _ = train_slc(spec, task, cfg)
    dyn = make_dynamics(spec)
    start = np.array([[0.0, 0.0, 0.0, -dyn.lim, -dyn.lim]])
    goal = np.array([[1.0, 0.0]])

    def lookahead(f):
        with torch.no_grad():
            return net(torch.tensor(np.asarray(f, dtype=np.float32))).numpy()

    data = build_dataset(spec, task, cfg)
    starts, reached = cKDTree(data.starts), [cKDTree(data.x[data.start == i, :2]) for i in range(len(data.starts))]

    def nearest(f):
        f = np.asarray(f)
        out = []
        for row in f:
            i = starts.query(row[2:])[1]
            out.append(data.y[data.start == i][reached[i].query(row[:2])[1]])
        return np.array(out)

    assert np.isinf(rollout_plans(spec, task, nearest, start, goal, cfg.max_steps)[0])
    t = rollout_plans(spec, task, lookahead, start, goal, cfg.max_steps)[0]
    assert np.isfinite(t), "the lookahead reaches the goal within the episode"
    # the exported graph picks the same plans (the same table cells and initial states)
    path = tmp_path / "slc.onnx"
    export_onnx(net, net.n_in, path, "plan")
    x = np.random.default_rng(5).uniform(-1.0, 1.0, size=(300, net.n_in)).astype(np.float32)
    got = ort.InferenceSession(str(path), providers=["CPUExecutionProvider"]).run(None, {INPUT: x})[0]
    np.testing.assert_array_equal(got, lookahead(x))


def test_the_decision_table_gives_the_lookup_at_the_nearest_lattice_goal():
    """The graph reads the decision the offline lookup (`choose`) makes at the lattice goal
    nearest the query, from the initial state nearest its velocity: checked against `choose`
    run afresh at those goals, and against a brute-force nearest initial state."""
    import torch

    from tread_training.slc import train_slc

    torch.set_num_threads(1)
    spec = load_robot("second-order")
    task = TaskParams.default_for(spec)
    cfg = SlcConfig(levels=7, max_steps=50, initial_states=3, decision_grid=31)
    net, _ = train_slc(spec, task, cfg)
    data = build_dataset(spec, task, cfg)
    rng = np.random.default_rng(11)
    x = np.concatenate([rng.uniform(-1.0, 1.0, (400, 2)), rng.uniform(-1.2, 1.2, (400, net.n_in - 2))], axis=1).astype(np.float32)
    with torch.no_grad():
        got = net(torch.tensor(x)).numpy()
    lattice = np.linspace(-1.0, 1.0, 31)
    for row, plan in zip(x, got):
        i = int(np.argmin(np.sum((data.starts - row[2:]) ** 2, axis=1)))
        snapped = lattice[np.argmin(np.abs(lattice[None, :] - row[:2, None]), axis=1)]
        slot = int(net.choose(i, torch.tensor(snapped[None, :], dtype=torch.float32))[0])
        np.testing.assert_array_equal(plan, data.y[data.start == i][slot])


def test_lattices_outside_their_limits_are_refused_before_the_tables_are_built():
    """A lattice of fewer than 2 points, or one whose keys would pass float32's exact integers,
    is an error naming the setting, its value and the limit."""
    import pytest

    from tread_training.slc import KEY_LIMIT, SlcIndexNet

    spec = load_robot("first-order")
    task = TaskParams.default_for(spec)
    cfg = SlcConfig(levels=5, max_steps=10, initial_states=1)
    data = build_dataset(spec, task, cfg)
    for field, value in (("decision_grid", 1), ("lookahead_grid", 0), ("decision_grid", 4097)):
        bad = SlcConfig(**{**cfg.__dict__, field: value})
        with pytest.raises(ValueError, match=rf"{field} {value}: at least 2, and 1 initial states x {field}\^2 at most {KEY_LIMIT}"):
            SlcIndexNet(data.x.shape[1], data, spec, task, bad)
    for value in (-1, 11, 2.5, float("nan")):
        bad = SlcConfig(**{**cfg.__dict__, "commit_steps": value})
        with pytest.raises(ValueError, match=rf"commit_steps {value!r}: a whole number of planner steps in \[0, max_steps = 10\]"):
            SlcIndexNet(data.x.shape[1], data, spec, task, bad)
