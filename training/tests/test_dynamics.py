"""The training dynamics against closed forms and against MuJoCo's own state."""

import math

import numpy as np
import pytest

from tread_training.dynamics import FirstOrderDrive, MujocoDrive, SecondOrderDrive, quat_yaw, wrap_angle
from tread_training.robots import RobotError, load_robot


def test_first_order_straight_and_turn_match_closed_form():
    dyn = FirstOrderDrive(load_robot("first-order"))
    s0 = np.array([[1.0, 2.0, 0.3]])
    s, ok = dyn.step(s0, np.array([[0.5, 0.5]]), 20)  # 2 s at 0.5 m/s along heading 0.3
    assert ok.all()
    np.testing.assert_allclose(s[0], [1.0 + math.cos(0.3), 2.0 + math.sin(0.3), 0.3], atol=1e-12)
    s, _ = dyn.step(s0, np.array([[-0.3, 0.3]]), 10)  # on the spot: w = 0.6 / 0.6 = 1 rad/s for 1 s
    np.testing.assert_allclose(s[0], [1.0, 2.0, 1.3], atol=1e-12)


def test_first_order_arc_stays_on_its_circle():
    dyn = FirstOrderDrive(load_robot("first-order"))
    vl, vr = 0.2, 0.6  # v = 0.4, w = 0.4 / 0.6: radius 0.6 m
    r = 0.4 / (0.4 / 0.6)
    s = np.zeros((1, 3))
    centre = np.array([0.0, r])
    for _ in range(50):
        s, _ = dyn.step(s, np.array([[vl, vr]]), 1)
        assert abs(np.linalg.norm(s[0, :2] - centre) - r) < 1e-12


def test_second_order_closed_form_and_saturation():
    spec = load_robot("second-order")
    dyn = SecondOrderDrive(spec)
    s0 = np.array([[0.0, 0.0, 0.0, 0.1, 0.1]])
    s = dyn.step_raw(s0, np.array([[0.2, 0.2]]), 10)  # straight: x = v0 t + a t^2 / 2
    np.testing.assert_allclose(s[0], [0.1 + 0.1, 0.0, 0.0, 0.3, 0.3], atol=1e-12)
    fast = np.array([[0.0, 0.0, 0.0, 0.69, -0.69]])
    s, ok = dyn.step(fast, np.array([[0.2, -0.2]]), 5)
    assert ok.all() and np.all(np.abs(s[0, 3:]) <= spec.track_speed_limit)
    np.testing.assert_allclose(np.abs(s[0, 3:]), spec.track_speed_limit, rtol=1e-8)


def test_wrap_angle_matches_the_rust_definition():
    a = np.array([-7.0, -math.pi, 0.0, math.pi, 3.5, 100.0])
    w = wrap_angle(a)
    assert np.all(w > -math.pi - 1e-15) and np.all(w <= math.pi)
    np.testing.assert_allclose(np.cos(w), np.cos(a), atol=1e-12)
    assert w[1] == pytest.approx(math.pi)  # -pi wraps to +pi, as rem_euclid does


def test_segway_recentre_keeps_the_motion():
    dyn = MujocoDrive(load_robot("segway"))
    rng = np.random.default_rng(0)
    s = dyn.rest_state()
    s, ok = dyn.step(s[None, :], np.array([[2.0, 6.0]]), 20)
    assert ok.all()
    moved = s[0]
    centred = dyn.recentre(moved)
    assert abs(quat_yaw(centred[3:7])) < 1e-9 and np.allclose(centred[:2], 0.0)
    vo = dyn.nq
    assert np.hypot(*centred[vo : vo + 2]) == pytest.approx(np.hypot(*moved[vo : vo + 2]), rel=1e-12)
    # the same control from both continues the same way, seen in each one's frame
    a, _ = dyn.step(moved[None, :], np.array([[4.0, 4.0]]), 10)
    b, _ = dyn.step(centred[None, :], np.array([[4.0, 4.0]]), 10)
    yaw = quat_yaw(moved[3:7])
    d = a[0, :2] - moved[:2]
    local = [math.cos(yaw) * d[0] + math.sin(yaw) * d[1], -math.sin(yaw) * d[0] + math.cos(yaw) * d[1]]
    np.testing.assert_allclose(local, b[0, :2], atol=2e-3)
    assert dyn.sample_initial(rng, 3).shape == (3, dyn.state_dim)


def test_bad_model_files_are_named(tmp_path):
    bad = tmp_path / "bad.xml"
    bad.write_text("<mujoco><worldbody><geom type='box'/></worldbody>")
    with pytest.raises(RobotError, match="bad.xml: MuJoCo does not load it"):
        load_robot(bad)
    noact = tmp_path / "noact.xml"
    noact.write_text("<mujoco><worldbody><body><freejoint/><geom type='box' size='1 1 1'/></body></worldbody></mujoco>")
    with pytest.raises(RobotError, match="no actuators"):
        load_robot(noact)
    with pytest.raises(RobotError, match="no such model file"):
        load_robot(tmp_path / "missing.xml")


def test_unicycles_step_by_explicit_euler():
    from tread_training.dynamics import make_dynamics
    from tread_training.robots import load_robot

    # unicycle1: x' = v cos theta, y' = v sin theta, theta' = omega, each step from the step's start
    d = make_dynamics(load_robot("unicycle1_v0"))
    s, ok = d.step(np.array([[0.0, 0.0, 0.0]]), np.array([[0.5, 0.5]]), 2)
    want_x = 0.05 + 0.05 * math.cos(0.05)
    want_y = 0.05 * math.sin(0.05)
    np.testing.assert_allclose(s[0], [want_x, want_y, 0.1], atol=1e-15)
    assert ok[0]
    # unicycle1_v1 cannot go slower than 0.25 m/s: a stop is clipped to its bound
    d1 = make_dynamics(load_robot("unicycle1_v1"))
    s, _ = d1.step(np.array([[0.0, 0.0, 0.0]]), np.array([[0.0, 0.0]]), 1)
    np.testing.assert_allclose(s[0], [0.025, 0.0, 0.0], atol=1e-15)
    # unicycle2: the speeds integrate the accelerations; a push past a speed bound is saturated
    d2 = make_dynamics(load_robot("unicycle2_v0"))
    s, ok = d2.step(np.array([[0.0, 0.0, 0.0, 0.45, 0.0]]), np.array([[0.25, 0.25]]), 3)
    assert ok[0] and s[0, 3] <= 0.5 and s[0, 3] > 0.4999
    np.testing.assert_allclose(s[0, 4], 3 * 0.025, atol=1e-15)
