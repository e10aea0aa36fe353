"""What a Python user expects of a long computation: other threads keep running while it plans,
Ctrl-C stops it and keeps what it found, and the training's `mujoco` wheel can be imported in
the same process. Also the example, run as a user runs it."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

import tread

CITY = "city:1:96"
START, GOAL = (8.0, 8.0, 0.0), (80.0, 80.0)


def test_planning_releases_the_gil():
    ticks = 0
    stop = threading.Event()

    def count() -> None:
        nonlocal ticks
        while not stop.is_set():
            ticks += 1
            time.sleep(0.002)

    t = threading.Thread(target=count)
    t.start()
    t0 = time.perf_counter()
    r = tread.plan("first-order", CITY, START, GOAL, time=1.5)
    elapsed = time.perf_counter() - t0
    stop.set()
    t.join()
    assert r.plan_secs >= 1.4
    # a thread sleeping 2 ms per tick ticks ~500 times a second when it can run at all; with the
    # GIL held for the whole call it would not tick once
    assert ticks > 0.3 * elapsed / 0.002, f"{ticks} ticks in {elapsed:.2f} s"


@pytest.fixture
def sigint_raises():
    """Python turns SIGINT into KeyboardInterrupt only if SIGINT was not ignored when it started
    (a shell's background jobs start with it ignored): the handler a terminal gives, for the test."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


def test_ctrl_c_stops_the_plan_and_keeps_what_was_found(sigint_raises):
    def interrupt() -> None:
        # well after the set-up (~0.1 s here), so the signal lands in the planning loop
        time.sleep(2.0)
        os.kill(os.getpid(), signal.SIGINT)

    threading.Thread(target=interrupt, daemon=True).start()
    t0 = time.perf_counter()
    with pytest.raises(KeyboardInterrupt) as e:
        tread.plan("first-order", CITY, START, GOAL, time=120.0)
    waited = time.perf_counter() - t0
    assert waited < 12.0, f"the plan ran {waited - 2.0:.1f} s after Ctrl-C"
    r = e.value.result
    assert isinstance(r, tread.Result)
    assert r.interrupted
    assert 1.0 < r.plan_secs < 12.0
    assert r.solved and r.iterations > 0 and r.nodes > 1
    # what was found is whole: it replays
    assert tread.propagate(r.robot, r.plan, r.start, r.world).valid


def _needs_mujoco() -> None:
    try:
        import mujoco  # noqa: F401
    except ImportError:
        if os.environ.get("CI") == "true":
            pytest.fail("the mujoco wheel is missing; scripts/test installs the training's dependencies")
        pytest.skip("the mujoco wheel is not installed (TREAD_WITH_TRAINING=1 scripts/bootstrap installs it)")


@pytest.mark.parametrize("first", ["mujoco", "tread"])
def test_mujoco_and_tread_in_one_process(first):
    _needs_mujoco()
    code = f"""
import {first}
import mujoco, tread
m = mujoco.MjModel.from_xml_string("<mujoco><worldbody><body><freejoint/><geom size='0.1'/></body></worldbody></mujoco>")
d = mujoco.MjData(m)
for _ in range(100):
    mujoco.mj_step(m, d)
assert d.qpos[2] < 0, d.qpos  # it falls
r = tread.plan(world=tread.World.scene("corridor"), expansion="random", iterations=40, seed=1)
assert r.nodes > 1
print(mujoco.__version__, r.nodes)
"""
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    version, nodes = run.stdout.split()
    assert version.startswith("3.") and int(nodes) > 1


def test_the_example_draws_a_picture(tmp_path, repo):
    png = tmp_path / "plan.png"
    example = repo / "bindings" / "python" / "examples" / "plan_and_plot.py"
    run = subprocess.run([sys.executable, str(example), "--out", str(png), "--time", "0.5"],
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    import matplotlib.image as mpimg
    import numpy as np

    img = mpimg.imread(png)
    assert img.shape[0] >= 600 and img.shape[1] >= 600
    rgb = img[..., :3]
    assert rgb.std() > 0.05  # not blank
    # the solution's red is drawn
    red = (rgb[..., 0] > 0.7) & (rgb[..., 1] < 0.25) & (rgb[..., 2] < 0.25)
    assert red.sum() > 200
    assert len(np.unique((rgb * 15).astype(int).reshape(-1, 3), axis=0)) > 20


def test_the_benchmark_runs(tmp_path, repo, tread_bin):
    """The benchmark of `docs/performance.md`, once with a short budget (its figures come from
    release builds; here it only has to run and report both sides)."""
    out = tmp_path / "bench.json"
    bench = repo / "bindings" / "python" / "bench" / "bench_plan.py"
    run = subprocess.run(
        [sys.executable, str(bench), "--bin", str(tread_bin), "--rounds", "2", "--iterations", "200", "--map", "city:1:96", "--json", str(out)],
        capture_output=True, text=True, timeout=600,
    )
    assert run.returncode == 0, run.stderr
    import json

    v = json.loads(out.read_text())
    assert v["cli_iterations_per_sec"] > 0 and v["python_iterations_per_sec"] > 0
    assert v["python_setup_ms"] > 0 and v["python_conversion_ms"] > 0


def test_two_threads_plan_at_once_as_they_would_alone():
    import numpy as np

    kw = dict(robot="first-order", world=CITY, start=START, goal=GOAL, iterations=1200)
    alone = [tread.plan(**kw, seed=s) for s in (1, 2)]
    together: dict[int, tread.Result] = {}

    def run(seed: int) -> None:
        together[seed] = tread.plan(**kw, seed=seed)

    threads = [threading.Thread(target=run, args=(s,)) for s in (1, 2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for a, s in zip(alone, (1, 2)):
        b = together[s]
        assert a.cost == b.cost
        assert np.array_equal(a.tree.states, b.tree.states)


def test_the_propagation_threads_do_not_change_the_tree():
    import numpy as np

    # the Segway's Blossom propagates on the threads; the tree must not depend on their number
    kw = dict(robot="segway", world="city:1:64", expansion="random", iterations=60, seed=3)
    one, two = tread.plan(**kw, threads=1), tread.plan(**kw, threads=2)
    assert len(one.tree.states) > 20
    assert np.array_equal(one.tree.states, two.tree.states)
    assert np.array_equal(one.tree.parents, two.tree.parents)
    assert one.config["threads"] == 1 and two.config["threads"] == 2
    with pytest.raises(tread.ConfigError, match="threads: is 0"):
        tread.plan(**kw, threads=0)


def test_dead_ends_give_up_their_regions_unless_told_not_to():
    import numpy as np

    kw = dict(robot="first-order", world=CITY, expansion="random", iterations=3000, seed=2)
    default, never, soon = tread.plan(**kw), tread.plan(**kw, give_up_after=0), tread.plan(**kw, give_up_after=1)
    assert default.config["planner"]["give_up_after"] == 8 and never.config["planner"]["give_up_after"] == 0
    # a node that fails once gives up its region: random controls in a city fail often, the trees part
    assert soon.tree.states.shape != never.tree.states.shape or not np.array_equal(soon.tree.states, never.tree.states)
    assert tread.plan(**kw, give_up_after=8).tree.states.tobytes() == default.tree.states.tobytes()


def test_a_store_of_waiting_edges_changes_the_run_only_once_it_is_full():
    import numpy as np

    kw = dict(robot="first-order", world=CITY, expansion="random", iterations=3000, seed=2)
    default, large, none = tread.plan(**kw), tread.plan(**kw, store_mib=1024), tread.plan(**kw, store_mib=0)
    assert default.config["planner"]["store_mib"] == 4 and none.config["planner"]["store_mib"] == 0
    # 3 000 iterations stay far below 4 MiB: the same tree as an unbounded store's
    assert np.array_equal(default.tree.states, large.tree.states)
    # with no store every re-selected node propagates anew: another tree, still a valid run
    assert none.propagations != default.propagations
    assert none.tree.edge_offsets[-1] == len(none.tree.edge_poses)
