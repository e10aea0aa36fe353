"""The Python API against independent truth: the command line's own output for the same run
(bit for bit), the propagator replayed, the geometry of the world, and the exceptions with the
command line's messages."""

from __future__ import annotations

import json
import math
import subprocess
from pathlib import Path

import numpy as np
import pytest

import tread

CITY = "city:1:96"
START, GOAL = (8.0, 8.0, 0.0), (80.0, 80.0)


def cli_plan(tread_bin: Path, out: Path, *args: str) -> dict:
    """`tread plan ... --out out --json`: the solution file and the summary."""
    run = subprocess.run(
        [str(tread_bin), "plan", *args, "--out", str(out), "--json"],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=Path(__file__).resolve().parents[3],
    )
    assert run.returncode == 0, run.stderr
    return json.loads(run.stdout)


@pytest.mark.parametrize(
    ("robot", "expansion", "iterations", "seed"),
    [("first-order", "rlc", 1500, 3), ("first-order", "random", 3000, 6), ("second-order", "rlc", 800, 2)],
)
def test_same_run_as_the_cli_bit_for_bit(tmp_path, tread_bin, robot, expansion, iterations, seed):
    out = tmp_path / "cli.json"
    summary = cli_plan(
        tread_bin, out, "--robot", robot, "--map", CITY, "--start", "8,8,0", "--goal", "80,80",
        "--expansion", expansion, "--iterations", str(iterations), "--seed", str(seed),
    )
    r = tread.plan(robot, tread.World.city(1, 96), START, GOAL, expansion=expansion, iterations=iterations, seed=seed)
    assert summary["solved"] and r.solved
    assert r.iterations == summary["iterations"] == iterations
    assert r.nodes == summary["nodes"]
    assert r.propagations == summary["propagations"]
    cli = json.loads(out.read_text())
    assert r.cost == cli["cost"]  # bit for bit: both are serialised to round-trip
    assert r.lower_bound == cli["lower_bound"]
    assert np.array_equal(r.states, np.array(cli["states"]))
    assert np.array_equal(r.plan.controls, np.array([s["control"] for s in cli["plan"]]))
    assert np.array_equal(r.plan.steps, np.array([s["steps"] for s in cli["plan"]]))
    # the whole solution file is the same document
    assert json.loads(r.to_json()) == cli


def test_same_config_runs_the_same(tmp_path):
    a = tread.plan("first-order", CITY, START, GOAL, expansion="random", iterations=1500, seed=9)
    b = tread.plan(config=a.config)
    toml = "\n".join([
        'robot = "first-order"', "seed = 9",
        'world = { kind = "city", seed = 1, size = 96 }',
        'query = { kind = "given", start = [8.0, 8.0, 0.0], goal = [80.0, 80.0] }',
        'expansion = { kind = "random", policy_dirs = ["training/policies"] }',
        "budget = { iterations = 1500 }",
    ])
    c = tread.plan(config=toml)
    assert np.array_equal(a.tree.states, b.tree.states)
    assert np.array_equal(a.tree.states, c.tree.states)
    assert a.config == c.config


def test_arrays_have_their_shapes_and_dtypes():
    robot = tread.Robot.builtin("second-order")
    r = tread.plan(robot, tread.World.city(1, 96), START, GOAL, iterations=600, seed=1)
    assert r.solved
    n, dim = r.states.shape
    assert dim == robot.state_dim == len(r.state_names) == 5 and r.states.dtype == np.float64
    assert r.poses.shape == (n, 3) and r.poses.dtype == np.float64
    assert r.times.shape == (n,) and r.times[1] == pytest.approx(robot.step_secs)
    k = len(r.plan)
    assert r.plan.controls.shape == (k, robot.control_dim) and r.plan.controls.dtype == np.float64
    assert r.plan.steps.shape == (k,) and r.plan.steps.dtype == np.uint32
    assert r.plan.durations.dtype == np.float64
    assert int(r.plan.steps.sum()) == n - 1 == r.plan.total_steps
    assert math.isclose(float(r.plan.durations.sum()), r.times[-1], rel_tol=1e-12)
    trace = r.trace
    assert set(trace) == {"time_secs", "iteration", "best_cost", "nodes", "optimised"}
    assert all(len(v) == len(trace["iteration"]) for v in trace.values())
    assert trace["iteration"].dtype == np.uint64 and trace["best_cost"].dtype == np.float64
    assert trace["best_cost"][-1] == r.cost
    t = r.tree
    m = len(t)
    assert m == r.nodes
    assert t.states.shape == (m, 5) and t.poses.shape == (m, 3)
    assert t.parents.dtype == np.int64 and t.parents[0] == -1 and (t.parents[1:] >= 0).all()
    assert (t.parents[1:] < np.arange(1, m)).all()  # parents come first
    assert t.costs.shape == (m,) and t.in_goal.dtype == np.bool_
    assert t.edge_poses.dtype == np.float32 and t.edge_poses.shape[1] == 3
    assert t.edge_offsets.shape == (m + 1,) and t.edge_offsets[-1] == len(t.edge_poses)
    paths = t.edge_paths()
    assert len(paths) == m - 1 and all(p.shape[1] == 2 and p.dtype == np.float32 for p in paths)
    # each edge ends at its node
    ends = np.array([p[-1] for p in paths])
    assert np.allclose(ends, t.poses[1:, :2], atol=1e-4)
    # the solution ends in a goal node of the tree
    assert t.in_goal.any()


def test_propagate_replays_the_solution():
    robot = tread.Robot.builtin("first-order")
    world = tread.World.city(1, 96)
    r = tread.plan(robot, world, START, GOAL, iterations=1500, seed=3)
    p = tread.propagate(robot, r.plan, START, world)
    assert p.valid and p.reason is None
    assert np.array_equal(p.states, r.states)
    assert p.cost == r.cost
    # a straight drive into a wall is refused by the world and accepted without it
    lo, hi = robot.control_bounds
    plan = tread.Plan.from_durations(robot, [hi], [60.0])
    assert tread.propagate(robot, plan, START).valid
    hit = tread.propagate(robot, plan, START, world)
    assert not hit.valid and "collides" in hit.reason
    # a whole state works as a start too (the second-order drive, moving)
    so = tread.Robot.builtin("second-order")
    s0 = so.rest_state(START)
    s0[3:] = 0.5
    q = tread.propagate(so, tread.Plan([[0.0, 0.0]], [10]), s0)
    assert q.states.shape == (11, 5) and q.states[-1, 0] > START[0] + 0.4


def test_world_arrays_match_the_map(tmp_path):
    w = tread.World.city(1, 96)
    occ = w.occupancy()
    assert occ.shape == (96, 96) and occ.dtype == np.bool_
    assert 0.05 < occ.mean() < 0.6
    f = w.field(GOAL)
    h = f.h_star
    assert h.shape == (96, 96)
    iy, ix = int(GOAL[1]), int(GOAL[0])
    assert h[iy, ix] < 1.0  # the goal's cell
    # h* is at least the straight-line distance, and infinite in blocked cells
    ys, xs = np.mgrid[0:96, 0:96] + 0.5
    straight = np.hypot(xs - GOAL[0], ys - GOAL[1])
    reach = np.isfinite(h)
    assert (h[reach] >= straight[reach] - 1.5).all()
    assert not reach[occ].any()
    phi = f.phi
    assert phi.shape == (96, 96, 2) and np.isnan(phi[~reach]).all()
    assert f.local_goal(8.5, 8.5) == tuple(phi[8, 8])
    assert f.medial_axis.dtype == np.bool_ and f.medial_axis.any()
    # a Moving AI file: row iy is y
    m = tmp_path / "tiny.map"
    m.write_text("type octile\nheight 10\nwidth 12\nmap\n" + "@" * 12 + "\n" + ("@" + "." * 11 + "\n") * 9)
    occ = tread.World.moving_ai(m, 0.5).occupancy()
    assert occ.shape == (10, 12)
    assert occ[9].all() and not occ[0, 1:].any()  # the file's first row is the top (y max)
    assert tread.World.costmap("terrain_1").costs().shape[0] > 0


def test_routes_go_round_the_blocks_to_the_goal_and_a_cost_map_has_none():
    w = tread.World.city(1, 96)
    routes = w.routes(START[:2], GOAL, tread.Robot.builtin("second-order"))
    assert len(routes) == 3
    occ = w.occupancy()
    straight = np.hypot(GOAL[0] - START[0], GOAL[1] - START[1])
    for r in routes:
        assert r.shape[1] == 2 and tuple(r[-1]) == tuple(GOAL)
        assert np.hypot(*np.diff(r, axis=0).T).sum() >= straight
        # every corner is in a free cell
        assert not occ[r[:-1, 1].astype(int), r[:-1, 0].astype(int)].any()
    assert tread.World.costmap("terrain_1").routes((3.0, 3.0), (20.0, 20.0)) == []
    with pytest.raises(tread.ConfigError, match="finite"):
        w.routes((float("nan"), 3.0), GOAL)
    with pytest.raises(tread.ConfigError, match="no route"):
        w.routes((-5.0, 3.0), GOAL)


def test_a_pursuit_keeps_to_the_middle_of_a_narrow_street(tmp_path):
    # a street 2 cells (2 m) wide, its middle at y = 3: φ's goals run half a cell off it, the
    # Segway's pursuit goal (the medial axis in a narrow street) on it
    m = tmp_path / "street.map"
    rows = ["@" * 40] * 2 + ["@" + "." * 38 + "@"] * 2 + ["@" * 40] * 2
    m.write_text("type octile\nheight 6\nwidth 40\nmap\n" + "\n".join(rows) + "\n")
    f = tread.World.moving_ai(m, 1.0).field((36.5, 2.5), tread.Robot.builtin("segway"))
    x, y = f.pursuit_goal(10.5, 2.5, 4.0)
    assert abs(y - 3.0) < 0.02 and abs(x - 14.5) < 0.5
    assert abs(f.local_goal(10.5, 2.5)[1] - 3.0) > 0.4
    assert f.pursuit_goal(0.5, 0.5, 4.0) is None  # in the wall
    for bad in [0.0, -1.0, float("nan"), float("inf"), 1e6]:
        with pytest.raises(ValueError, match="lookahead_m"):
            f.pursuit_goal(10.5, 2.5, bad)
    with pytest.raises(ValueError, match="point"):
        f.pursuit_goal(float("nan"), 2.5, 4.0)


def test_missing_files_raise_file_not_found(tmp_path):
    with pytest.raises(FileNotFoundError, match="no such file"):
        tread.World.moving_ai(tmp_path / "nope.map")
    with pytest.raises(FileNotFoundError):
        tread.plan("first-order", str(tmp_path / "nope.map"))
    with pytest.raises(FileNotFoundError):
        tread.plan(config={"world": {"kind": "map", "path": str(tmp_path / "nope.map")}})
    with pytest.raises(FileNotFoundError):
        tread.Robot.from_mjcf(tmp_path / "nope.xml")
    with pytest.raises(FileNotFoundError):
        tread.plan("first-order", CITY, rlc_policy=tmp_path / "nope.card.json")


def test_bad_mjcf_raises_robot_error(tmp_path):
    bad = tmp_path / "bad.xml"
    bad.write_text("<mujoco><worldbody><body><geom type='box'/></body></worldbody>")
    with pytest.raises(tread.RobotError) as e:
        tread.Robot.from_mjcf(bad)
    assert isinstance(e.value, ValueError) and isinstance(e.value, tread.Error)
    assert "bad.xml" in str(e.value) or "XML" in str(e.value)


def test_card_for_another_robot_raises_policy_error(policies):
    card = policies / "diff_drive_second_order" / "sac.card.json"
    with pytest.raises(tread.PolicyError, match="robot"):
        tread.plan("first-order", CITY, START, GOAL, rlc_policy=card, iterations=10)


def test_start_in_collision_raises_world_error():
    occ = tread.World.city(1, 96).occupancy()
    iy, ix = np.argwhere(occ)[len(np.argwhere(occ)) // 2]
    with pytest.raises(tread.WorldError, match="start") as e:
        tread.plan("first-order", CITY, (ix + 0.5, iy + 0.5, 0.0), GOAL, iterations=10)
    assert "overlaps an obstacle" in str(e.value)


def test_bad_values_raise_config_errors_with_the_cli_messages(tread_bin):
    with pytest.raises(tread.ConfigError) as e:
        tread.plan("first-order", CITY, blossom=0)
    run = subprocess.run([str(tread_bin), "plan", "--map", CITY, "--set", "blossom=0"], capture_output=True, text=True)
    assert run.returncode != 0
    assert str(e.value) in run.stderr  # the same message
    with pytest.raises(tread.ConfigError, match="time_secs"):
        tread.plan("first-order", CITY, time=float("nan"))
    with pytest.raises(tread.ConfigError, match="finite"):
        tread.plan("first-order", CITY, (float("inf"), 8, 0), GOAL)
    with pytest.raises(tread.ConfigError, match="budget.iterations: is 0"):
        tread.plan("first-order", CITY, iterations=0)
    with pytest.raises(tread.ConfigError, match="budget.time_secs: is 0"):
        tread.plan("first-order", CITY, time=0.0)
    with pytest.raises(tread.ConfigError, match="both or neither"):
        tread.plan("first-order", CITY, START)
    with pytest.raises(tread.ConfigError, match="other arguments"):
        tread.plan("first-order", config={"world": {"kind": "city", "seed": 1}})
    # a planner's tunables are read by its own declaration, as the command line's --set
    with pytest.raises(tread.ConfigError, match="rrt: unknown field `blossom`, expected `goal_bias`"):
        tread.plan("first-order", CITY, planner="rrt", blossom=3)
    with pytest.raises(tread.ConfigError, match="sst: unknown field `store_mib`"):
        tread.plan("first-order", CITY, planner="sst", store_mib=3)
    with pytest.raises(tread.ConfigError, match=r"planner.store_mib: is 2000000; store_mib is in \[0, 1048576\]"):
        tread.plan("first-order", CITY, store_mib=2_000_000)
    with pytest.raises(tread.ConfigError, match="planner.store_mib: is -1"):
        tread.plan("first-order", CITY, store_mib=-1)
    with pytest.raises(tread.ConfigError, match="planner.store_mib: is NaN"):
        tread.plan("first-order", CITY, store_mib=float("nan"))
    with pytest.raises(tread.ConfigError, match="rrt: unknown field `give_up_after`"):
        tread.plan("first-order", CITY, planner="rrt", give_up_after=0)
    with pytest.raises(tread.ConfigError, match="planner.give_up_after: is 4294967296"):
        tread.plan("first-order", CITY, give_up_after=2**32)
    with pytest.raises(tread.ConfigError, match="planner.prune: is 3"):
        tread.plan("first-order", CITY, prune=3)
    with pytest.raises(tread.ConfigError, match="a planner's tunable is a bool, an int, a float or a str"):
        tread.plan("first-order", CITY, blossom=[3])
    with pytest.raises(tread.ConfigError, match="dirt: unknown field `tme`"):
        tread.plan("first-order", CITY, tme=5)
    with pytest.raises(tread.ConfigError, match="world.size"):
        tread.World.city(1, 10**6)
    with pytest.raises(tread.ConfigError, match="steps"):
        tread.Plan([[0.1, 0.1]], [0])
    r = tread.plan("first-order", CITY, START, GOAL, expansion="random", iterations=5)
    assert not r.solved and r.states is None and r.plan is None
    with pytest.raises(tread.ConfigError, match="no solution"):
        r.to_json()


def test_write_and_replay_with_the_cli(tmp_path, tread_bin):
    r = tread.plan("first-order", CITY, START, GOAL, iterations=1500, seed=3)
    path = tmp_path / "py.json"
    r.write(path)
    run = subprocess.run([str(tread_bin), "propagate", "--plan-file", str(path), "--json"], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    v = json.loads(run.stdout)
    assert v["valid"] and v["in_goal"] and v["end_state_matches_file"] and v["cost_matches_file"]
    r.write(tmp_path / "py.csv")
    rows = (tmp_path / "py.csv").read_text().splitlines()
    assert rows[0] == "t,x,y,theta" and len(rows) == len(r.states) + 1


def test_record_writes_the_same_recording_as_the_cli(tmp_path, tread_bin, rerun_cli):
    args = ["--robot", "first-order", "--map", CITY, "--start", "8,8,0", "--goal", "80,80", "--expansion", "rlc",
            "--iterations", "1500", "--seed", "3"]
    cli = tmp_path / "cli.rrd"
    run = subprocess.run([str(tread_bin), "plan", *args, "--record", str(cli)], capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    r = tread.plan("first-order", CITY, START, GOAL, iterations=1500, seed=3)
    py = tmp_path / "py.rrd"
    tread.record(r, py)
    # the same data, but for the wall-clock seconds of each improvement on `planning_time`
    compare = [str(rerun_cli), "rrd", "compare", "--ignore-timeline", "planning_time"]
    same = subprocess.run([*compare, str(cli), str(py)], capture_output=True, text=True)
    assert same.returncode == 0, same.stderr
    # and the comparison can fail: another seed's tree differs
    other = tread.plan("first-order", CITY, START, GOAL, iterations=1500, seed=4)
    other.record(tmp_path / "other.rrd")
    differ = subprocess.run([*compare, str(cli), str(tmp_path / "other.rrd")], capture_output=True, text=True)
    assert differ.returncode != 0


def test_scene_brings_its_robot_and_query():
    w = tread.World.scene("corridor")
    robot = w.robot()
    assert robot is not None and robot.system == robot.name and robot.state_dim > 10
    r = tread.plan(robot, w, expansion="random", iterations=60, seed=1)
    assert r.robot.model_sha256 == robot.model_sha256
    assert r.tree.states.shape[1] == robot.state_dim
    with pytest.raises(tread.ConfigError, match="not the robot of scene"):
        tread.plan("first-order", w, iterations=5)


def test_hostile_inputs_are_refused_before_anything_runs():
    robot = tread.Robot.builtin("first-order")
    with pytest.raises(tread.ConfigError, match="resolution_m"):
        tread.World.city(1, 128, float("nan"))
    with pytest.raises(tread.ConfigError, match="resolution_m"):
        tread.World.moving_ai(__file__, -1.0)
    with pytest.raises(tread.ConfigError, match="a pose is x, y"):
        tread.plan(robot, CITY, (1.0, 2.0), GOAL)
    with pytest.raises(tread.ConfigError, match=r"has 4 numbers; a goal is x, y \(a disc\) or x, y, theta \(a pose\)"):
        tread.plan(robot, CITY, START, (1.0, 2.0, 3.0, 4.0))
    with pytest.raises(tread.ConfigError, match="planner.blossom"):
        tread.plan(robot, CITY, blossom=10**6)
    with pytest.raises(tread.ConfigError, match="start"):
        tread.propagate(robot, tread.Plan([[0.1, 0.1]], [1]), [1.0, 2.0, 3.0, 4.0])
    with pytest.raises(tread.ConfigError, match="finite"):
        tread.propagate(robot, tread.Plan([[float("nan"), 0.0]], [1]), START)
    with pytest.raises(tread.ConfigError, match="controls per segment"):
        tread.propagate(robot, tread.Plan([[0.1, 0.1, 0.1]], [1]), START)
    with pytest.raises(tread.ConfigError, match="1 GB|limit"):
        tread.propagate(robot, tread.Plan([[0.1, 0.1]] * 20, [2**32 - 1] * 20), START)
    with pytest.raises(tread.ConfigError, match="whole number"):
        tread.Plan.from_durations(robot, [[0.0, 0.0]], [0.15])
    with pytest.raises(tread.ConfigError, match="steps"):
        tread.Plan([[0.0, 0.0]], [1.5])
    with pytest.raises(tread.ConfigError, match="shape"):
        tread.Plan([0.0, 0.0], [1])
    with pytest.raises(tread.ConfigError, match="state"):
        robot.pose([1.0, 2.0])
    with pytest.raises(tread.ConfigError, match="expansion"):
        tread.plan(robot, CITY, expansion="magic")
    with pytest.raises(tread.ConfigError, match="safety_margin"):
        tread.plan(robot, CITY, safety_margin=-0.1)
    with pytest.raises(tread.ConfigError, match="run configuration"):
        tread.plan(config="this is = not [a config")
    with pytest.raises(tread.ConfigError, match="world"):
        tread.plan(robot, 42)


def test_the_stub_names_what_the_module_has_and_nothing_else():
    import ast

    import tread._tread as native

    stub = ast.parse((Path(tread.__file__).parent / "_tread.pyi").read_text())
    # the TypedDicts describe the dicts the module returns: types for checkers, not the module's
    typed_dicts = {
        n.name for n in stub.body if isinstance(n, ast.ClassDef) and any(getattr(b, "id", "") == "TypedDict" for b in n.bases)
    }
    for node in stub.body:
        if isinstance(node, ast.ClassDef) and node.name in typed_dicts:
            continue
        if isinstance(node, ast.ClassDef):
            cls = getattr(native, node.name)
            stubbed = {n.name for n in node.body if isinstance(n, ast.FunctionDef) and not n.name.startswith("_")}
            real = {n for n in dir(cls) if not n.startswith("_")}
            assert stubbed == real, f"{node.name}: stub {sorted(stubbed ^ real)}"
            assert cls.__module__ == "tread"
        elif isinstance(node, ast.FunctionDef):
            assert callable(getattr(native, node.name)), node.name
    public = {n for n in dir(native) if not n.startswith("_")}
    stubbed = {n.name for n in stub.body if isinstance(n, (ast.ClassDef, ast.FunctionDef))} - typed_dicts
    assert public == stubbed


def test_the_dynamic_lower_bound_adds_the_second_order_drives_run_up():
    so = tread.plan("second-order", CITY, iterations=10)
    fo = tread.plan("first-order", CITY, iterations=10)
    # from rest at 0.2 m/s^2 up to 0.7 m/s: 0.7 / (2 * 0.2) = 1.75 s more on a long way
    assert so.lower_bound > 10
    assert abs(so.dynamic_lower_bound - (so.lower_bound + 1.75)) < 1e-9
    assert fo.dynamic_lower_bound == fo.lower_bound


DYNOBENCH_PROBLEM = """environment:
  min: [0, 0]
  max: [4, 3]
  obstacles:
    - type: box
      center: [2, 0.75]
      size: [0.5, 1.5]
robots:
  - type: unicycle1_v0
    start: [0.5, 0.75, 0]
    goal: [3.5, 0.75, 1.57]
"""


def test_a_dynobench_problem_is_solved_written_and_checked_by_its_rules(tmp_path):
    problem = tmp_path / "env.yaml"
    problem.write_text(DYNOBENCH_PROBLEM)
    r = tread.plan(world=tread.World.dynobench(problem), expansion="random", iterations=30_000, first_solution=True)
    assert r.solved
    d = r.dynobench()
    assert d["feasible"], d
    # the goal pose to 3 cm in dynobench's distance, computed here from the last state
    x, y, th = d["states"][-1]
    dist = math.hypot(x - 3.5, y - 0.75) + 0.5 * abs(math.remainder(th - 1.57, math.tau))
    assert dist < 0.03 and abs(dist - d["goal_distance"]) < 1e-9
    assert len(d["states"]) == len(d["actions"]) + 1
    assert d["cost"] == pytest.approx(0.1 * len(d["actions"]))
    # the written file passes the same check, read back
    sol = tmp_path / "sol.yaml"
    r.write_dynobench(sol)
    again = tread.check_dynobench(sol, problem)
    assert again["feasible"] and again["goal_distance"] == pytest.approx(d["goal_distance"], abs=1e-12)
    # the disc goal of the paper ignores the heading
    r2 = tread.plan(
        world=tread.World.dynobench(problem), expansion="random", iterations=30_000, first_solution=True, disc_goal=True
    )
    assert r2.solved


def test_dynobench_bad_inputs_raise_with_the_key(tmp_path):
    problem = tmp_path / "env.yaml"
    problem.write_text(DYNOBENCH_PROBLEM.replace("type: box", "type: cone"))
    with pytest.raises(tread.WorldError, match=r"environment\.obstacles\[0\]\.type: is \"cone\""):
        tread.plan(world=tread.World.dynobench(problem), expansion="random", iterations=10)
    problem.write_text(DYNOBENCH_PROBLEM)
    with pytest.raises(tread.ConfigError, match=r"goal_tolerance: is 0"):
        tread.plan(world=tread.World.dynobench(problem), expansion="random", iterations=10, goal_tolerance=0.0)
    with pytest.raises(FileNotFoundError):
        tread.World.dynobench(tmp_path / "absent.yaml")


def test_the_optimiser_is_on_by_default_marks_its_rows_and_can_be_turned_off():
    on = tread.plan("first-order", CITY, START, GOAL, expansion="random", iterations=3000, seed=6)
    off = tread.plan("first-order", CITY, START, GOAL, expansion="random", iterations=3000, seed=6, optimise=False)
    assert on.solved and off.solved
    t_on, t_off = on.trace, off.trace
    assert t_on["optimised"].dtype == np.bool_ and len(t_on["optimised"]) == len(t_on["best_cost"])
    assert not t_off["optimised"].any()
    assert t_on["optimised"].any()
    # the optimised rows lower the cost, and the result replays (checked by the library) at the
    # trace's last cost
    costs = t_on["best_cost"]
    assert all(costs[k] < costs[k - 1] for k in range(1, len(costs)) if t_on["optimised"][k])
    assert on.cost == pytest.approx(costs[-1], rel=1e-9)
    assert on.config["optimise"] == "on" and off.config["optimise"] == "off"
    # no dearer than the best the tree reached itself (the tree may find a better one last)
    tree_best = min(c for c, o in zip(costs, t_on["optimised"]) if not o)
    assert on.cost <= tree_best


def test_the_defaults_are_the_command_lines_and_say_what_they_chose(tmp_path):
    # a robot with a shipped controller plans with it, with tread's Blossom; no note
    r = tread.plan("first-order", "city:1:64", iterations=5)
    assert r.notes == []
    # a robot of the user's with no controller (every built-in robot ships one): random
    # controls, said so
    repo = Path(__file__).resolve().parents[3]
    xml = (repo / "mjcf" / "unicycle1_v0.xml").read_text().replace('<mujoco model="unicycle1_v0">', '<mujoco model="my_unicycle">')
    mine = tmp_path / "my_unicycle.xml"
    mine.write_text(xml)
    r = tread.plan(str(mine), "city:1:64", iterations=5)
    assert any(n.startswith("random controls: robot my_unicycle has no learned controller") for n in r.notes), r.notes
    # a card's later Blossom plans (the first-order unicycles': bang-bang), said so; an
    # argument overrides them, as --later does
    r = tread.plan("unicycle1_v1", "city:1:64", iterations=5)
    assert r.config["expansion"]["later"] == "bang"
    assert any(n.startswith("later Blossom plans by bang: measured best with robot unicycle1_v1") for n in r.notes), r.notes
    r = tread.plan("unicycle1_v1", "city:1:64", iterations=5, later="rlc")
    assert r.config["expansion"]["later"] == "rlc" and not any("later Blossom" in n for n in r.notes), r.notes


def test_a_passage_world_plans_through_its_opening_with_gates_and_refuses_bad_widths():
    world = tread.World.passage("slot", 1.05, seed=2)
    assert world.label == "passage:slot:1.05:2"
    assert tread.World.parse("passage:slot:1.05:2").label == world.label
    on = tread.plan(world=world, expansion="random", iterations=4000, first_solution=True, threads=1)
    off = tread.plan(world=world, expansion="random", iterations=4000, first_solution=True, threads=1, gates=False)
    # the slot's only way: gate edges find it within the budget, random controls alone do not
    assert on.solved and not off.solved
    assert on.config["expansion"].get("gates", True) and off.config["expansion"]["gates"] is False
    with pytest.raises(tread.ConfigError, match=r"world\.width: is 0\.9; a passage's opening must be in \[1, 4\]"):
        tread.World.passage("door", 0.9)
    with pytest.raises(tread.ConfigError, match=r"world\.width: is NaN"):
        tread.World.passage("door", float("nan"))
    with pytest.raises(tread.ConfigError, match=r"\"hatch\" is not a kind of passage"):
        tread.World.passage("hatch", 1.1)


def test_a_memory_budget_stops_the_run_where_the_command_line_stops_it(tmp_path, tread_bin):
    args = dict(expansion="random", iterations=1_000_000, max_memory_mib=1, seed=4, threads=1)
    r = tread.plan("first-order", tread.World.city(1, 96), START, GOAL, **args)
    assert r.stop == "memory"
    # at most one iteration's worth over the bound
    assert 1 << 20 <= r.peak_held_bytes <= (1 << 20) + (64 << 10)
    summary = cli_plan(
        tread_bin, tmp_path / "cli.json", "--map", CITY, "--start", "8,8,0", "--goal", "80,80",
        "--expansion", "random", "--iterations", "1000000", "--max-memory-mib", "1", "--seed", "4", "--threads", "1",
        # a Python result keeps its events for a recording, as the command line does when it records
        "--record", str(tmp_path / "run.rrd"),
    )
    # counted, not timed: the command line stops at the same iteration, with the same tree
    assert summary["stop"] == "memory"
    assert (summary["iterations"], summary["nodes"], summary["peak_held_bytes"]) == (r.iterations, r.nodes, r.peak_held_bytes)
    # (unsolved at this bound, so nothing could be reclaimed; counted the same way)
    assert summary["reclaimed"] == r.reclaimed == {"reclaims": 0, "nodes": 0}
    # reclaiming as the tree grows, without a bound: the useless nodes go, the run still solves
    grown = tread.plan("first-order", tread.World.city(1, 96), START, GOAL, expansion="rlc", iterations=20_000,
                       seed=4, threads=1, optimise=False, reclaim="always")
    assert grown.solved and grown.reclaimed["reclaims"] > 0 and grown.reclaimed["nodes"] > 0
    assert grown.config["budget"]["reclaim"] == "always"
    with pytest.raises(tread.ConfigError, match=r"reclaim: is \"sometimes\"; the policies are off, at_bound and always"):
        tread.plan("first-order", CITY, START, GOAL, iterations=10, reclaim="sometimes")
    assert tread.plan("first-order", CITY, START, GOAL, iterations=5).stop == "iterations"
    with pytest.raises(tread.ConfigError, match=r"budget\.max_memory_mib: is 0; a memory budget is a finite number of MiB"):
        tread.plan("first-order", CITY, START, GOAL, iterations=10, max_memory_mib=0)
    with pytest.raises(tread.ConfigError, match=r"budget\.max_memory_mib: is inf"):
        tread.plan("first-order", CITY, START, GOAL, iterations=10, max_memory_mib=float("inf"))


def tunables_block() -> str:
    """The stub's list of every planner's tunables, as ``tread.planners()`` declares them."""
    import textwrap

    lines = []
    for p in tread.planners():
        lines += textwrap.wrap(f"- ``{p['name']}``: {p['summary']}.", width=92, subsequent_indent="  ")
        for q in p["params"]:
            rng = f", in {q['range']}" if q["range"] else ""
            text = f"``{q['name']}`` ({q['kind']}, default {q['default']}{rng}): {q['doc']}"
            lines += textwrap.wrap(text, width=92, initial_indent="  - ", subsequent_indent="    ")
    return textwrap.indent("\n".join(lines), "    ")


def test_the_stub_lists_every_planners_tunables_as_they_are_declared():
    stub = (Path(tread.__file__).parent / "_tread.pyi").read_text()
    block = tunables_block()
    assert block in stub, "the stub's list of tunables is out of date; it should read:\n" + block
    names = {p["name"] for p in tread.planners()}
    assert {"dirt", "rrt", "sst", "greedy"} <= names
    # the stub's Literal of planner names is the registry's
    assert 'planner: Literal["' + '", "'.join(p["name"] for p in tread.planners()) + '"]' in stub


def test_a_planner_registered_outside_the_planners_crate_runs_by_name_with_its_tunables(tmp_path, tread_bin):
    # greedy best-first search is written in the facade over tread-plan's kit, and registered
    # there by one line: Python reaches it by name and sets its tunable like any planner's
    kw = dict(robot="first-order", world=CITY, expansion="random", iterations=3000, seed=3)
    r = tread.plan(**kw, planner="greedy", blossom=4)
    assert r.solved and r.config["planner"] == {"kind": "greedy", "blossom": 4, "trees": 1}
    assert r.cost >= r.lower_bound
    # the same run as the command line's, bit for bit
    cli = cli_plan(tread_bin, tmp_path / "g.json", "--robot", "first-order", "--map", CITY, "--expansion", "random",
                   "--iterations", "3000", "--seed", "3", "--planner", "greedy", "--set", "blossom=4")
    assert cli["cost"] == r.cost and cli["nodes"] == len(r.tree.states)
    listed = {p["name"]: p for p in tread.planners()}["greedy"]
    assert [(q["name"], q["default"], q["range"]) for q in listed["params"]] == [
        ("blossom", "3", "[1, 1024]"), ("trees", "1", "[1, 256]")]


def test_a_scenes_problems_are_numbered_alike_here_and_on_the_command_line(tread_bin):
    # problem 0 is the scene's own, problem N >= 1 the (N - 1)th generated on its grid: the same
    # problem (told apart by its lower bound) from Python's problem=N and the CLI's --index N
    w = tread.World.scene("ridge")
    robot = w.robot()
    bounds = []
    for problem in (None, 0, 1, 2):
        kw = {} if problem is None else {"problem": problem}
        r = tread.plan(robot, w, expansion="random", iterations=1, seed=1, **kw)
        bounds.append(r.lower_bound)
    assert bounds[0] == bounds[1], "problem 0 is the scene's own"
    assert len(set(bounds[1:])) == 3, f"three problems: {bounds}"
    for n in (0, 2):
        run = subprocess.run(
            [str(tread_bin), "plan", "--scene", "ridge", "--index", str(n), "--iterations", "1", "--json"],
            capture_output=True,
            text=True,
            timeout=600,
        )
        assert run.returncode == 0, run.stderr
        assert json.loads(run.stdout)["lower_bound"] == bounds[n + 1]


def test_a_shipped_card_is_named_shipped_name():
    w = tread.World.scene("valley")
    robot = w.robot()
    r = tread.plan(robot, w, expansion="rlc", rlc_policy="shipped:sac_terrain", blossom=1, iterations=60, seed=1)
    assert r.solved
    with pytest.raises(tread.ConfigError, match=r'has no shipped card "nonesuch" \(it has: sac, slc, sac_terrain\)'):
        tread.plan(robot, w, expansion="rlc", rlc_policy="shipped:nonesuch", iterations=5)
