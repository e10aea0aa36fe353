"""Terrain training: the ground generator, the curriculum, the roll/pitch convention, the robot
stood on the ground, the chassis rule, and the terrain environment under SB3's checker."""

import math

import numpy as np
import pytest
from stable_baselines3.common.env_checker import check_env

from tread_training import terrain
from tread_training.dynamics import MujocoDrive, quat_roll_pitch
from tread_training.envs import GoalReachEnv, TaskParams, place_goals
from tread_training.robots import load_robot


def test_generated_ground_is_seeded_bounded_faded_and_scaled_by_roughness():
    a = terrain.generate(np.random.default_rng(5), 1.0)
    b = terrain.generate(np.random.default_rng(5), 1.0)
    np.testing.assert_array_equal(a.heights, b.heights)
    assert a.friction == b.friction
    assert a.heights.shape == (terrain.SAMPLES, terrain.SAMPLES)
    assert a.heights.min() >= 0.0 and a.heights.max() <= terrain.MAX_HEIGHT_M
    assert a.heights.max() > 0.1, "hills at full roughness"
    # the outer rows and columns are the floor: no cliff at the field's edge
    for edge in (a.heights[0], a.heights[-1], a.heights[:, 0], a.heights[:, -1]):
        assert np.all(edge == 0.0)
    lo, hi = terrain.FRICTION
    assert lo <= a.friction <= hi
    # roughness 0 is the flat floor at the top friction; half roughness halves every height
    flat = terrain.generate(np.random.default_rng(5), 0.0)
    assert np.all(flat.heights == 0.0) and flat.friction == hi
    half = terrain.generate(np.random.default_rng(5), 0.5)
    np.testing.assert_allclose(half.heights, a.heights * 0.5, atol=1e-12)
    assert hi - 0.5 * (hi - lo) <= half.friction <= hi
    # the bilinear height agrees with the samples at the samples, and is 0 outside
    step = terrain.SIDE_M / (terrain.SAMPLES - 1)
    i, j = 40, 77
    x, y = -terrain.SIDE_M / 2 + j * step, -terrain.SIDE_M / 2 + i * step
    assert a.height_at(x, y) == pytest.approx(a.heights[i, j])
    assert a.height_at(terrain.SIDE_M, 0.0) == 0.0


@pytest.mark.parametrize("roughness", [-0.1, 1.5, math.nan, math.inf])
def test_a_roughness_outside_zero_to_one_is_refused(roughness):
    with pytest.raises(ValueError, match="roughness is"):
        terrain.generate(np.random.default_rng(0), roughness)


def test_the_curriculum_rises_from_flat_to_full():
    c = terrain.Curriculum(flat_fraction=0.1, full_fraction=0.5)
    assert [c.roughness(s, 100) for s in (0, 10, 30, 50, 90)] == pytest.approx([0.0, 0.0, 0.5, 1.0, 1.0])


def quat_about(axis, angle):
    axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    return np.concatenate([[math.cos(angle / 2)], math.sin(angle / 2) * axis])


def test_roll_and_pitch_follow_the_rust_convention():
    # pitch about the body's left axis, nose down positive; roll about forward, left side up...
    # by the rotation's own effect on the body axes: the nose (body x) of a positive pitch points
    # down, the left side (body y) of a positive roll points up
    for angle in (0.1, 0.4, -0.3):
        q = quat_about([0, 1, 0], angle)
        roll, pitch = quat_roll_pitch(q)
        assert roll == pytest.approx(0.0, abs=1e-12) and pitch == pytest.approx(angle)
        q = quat_about([1, 0, 0], angle)
        roll, pitch = quat_roll_pitch(q)
        assert roll == pytest.approx(angle) and pitch == pytest.approx(0.0, abs=1e-12)
    # a yaw first changes neither
    yaw = quat_about([0, 0, 1], 1.2)
    pitch = quat_about([0, 1, 0], 0.25)
    w1, x1, y1, z1 = yaw
    w2, x2, y2, z2 = pitch
    q = np.array([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2, w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])
    assert quat_roll_pitch(q) == pytest.approx((0.0, 0.25), abs=1e-12)


@pytest.fixture(scope="module")
def drive():
    d = MujocoDrive(load_robot("segway"), terrain=True)
    # one broad hill at the field's centre, 0.6 m high
    axis = np.linspace(-terrain.SIDE_M / 2, terrain.SIDE_M / 2, terrain.SAMPLES)
    x, y = np.meshgrid(axis, axis)
    d.set_ground(terrain.Ground(0.6 * np.exp(-(x * x + y * y) / (2 * 2.5**2)), 0.9))
    return d


def test_the_robot_at_rest_stands_on_the_ground_tilted_with_it(drive):
    rest_height = 0.3493
    top = drive.rest_state(0.0, 0.0, 0.0)
    z = top[drive.qadr + 2]
    assert z == pytest.approx(0.6 + rest_height, abs=0.05), "on the hilltop"
    flank = drive.rest_state(2.5, 0.0, 0.0)  # facing away from the hill: downhill, nose down
    assert flank[drive.qadr + 2] == pytest.approx(drive.ground.height_at(2.5, 0.0) + rest_height, abs=0.08)
    roll, pitch = quat_roll_pitch(flank[drive.qadr + 3 : drive.qadr + 7])
    slope = math.atan(0.6 * 2.5 / 2.5**2 * math.exp(-0.5))  # the hill's slope at 2.5 m out
    assert pitch == pytest.approx(slope, abs=0.05) and abs(roll) < 0.03
    # at rest it stays valid and its features carry the tilt, scaled by tread:max_tilt
    _, ok = drive.step(flank[None, :], np.zeros((1, drive.nu)), 20)
    assert ok[0]
    f = drive.velocity_features(flank[None, :])[0]
    assert len(f) == drive.velocity_dim == 3 + drive.nu + 2
    assert f[-1] == pytest.approx(pitch / drive.max_tilt) and f[-2] == pytest.approx(roll / drive.max_tilt)
    assert [n["name"] for n in drive.velocity_feature_names()][-2:] == ["roll", "pitch"]


def test_the_chassis_on_the_ground_is_invalid(drive):
    s = drive.rest_state(0.0, 0.0, 0.0)
    sunk = s.copy()
    sunk[drive.qadr + 2] -= 0.3  # the chassis's underside into the hilltop
    _, ok = drive.step(sunk[None, :], np.zeros((1, drive.nu)), 2)
    assert not ok[0]
    # without the check (as when settling) it is not refused for it
    _, ok = drive.step(sunk[None, :], np.zeros((1, drive.nu)), 2, check=False)
    assert ok[0]


def test_terrain_goals_are_placed_around_the_start_and_the_env_passes_the_checker():
    spec = load_robot("segway")
    env = GoalReachEnv(spec, task=TaskParams.default_for(spec).on_terrain())
    check_env(env, warn=True)
    obs, _ = env.reset(seed=3)
    start = env.dyn.pose(env._state)[0]
    assert np.hypot(*start[:2]) <= 1.5 * math.sqrt(2) + 1e-9, "a start within 1.5 m of the centre"
    d = np.hypot(*(env._goal[:2] - start[:2]))
    lo, hi = env.task.goal_distance_m
    assert lo - 1e-9 <= d <= hi + 1e-9, "the goal at the task's distance from where the robot stands"
    assert len(obs["observation"]) == env.observation_space["observation"].shape[0]
    # a flat drive leaves goals where they were drawn
    flat = MujocoDrive(spec)
    g = np.array([[1.0, 2.0]])
    np.testing.assert_array_equal(place_goals(flat, flat.sample_initial(np.random.default_rng(0), 1), g), g)
    # the curriculum's roughness reaches the next episode's ground
    env.set_roughness(0.0)
    env.reset(seed=4)
    assert np.all(env.dyn.ground.heights == 0.0)


def test_terrain_needs_a_mujoco_robot():
    from tread_training.dynamics import make_dynamics

    with pytest.raises(ValueError, match="terrain training needs a MuJoCo-simulated robot"):
        make_dynamics(load_robot("first-order"), terrain=True)
