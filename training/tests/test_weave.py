"""The lane measurement of the weave: its counting, and its figures for the first-order drive,
whose top speed and straight line are known without any controller."""

import numpy as np

from tread_training.robots import REPO_ROOT
from tread_training.weave import drive, reversals

CARDS = REPO_ROOT / "training" / "policies"


def test_reversals_count_sign_changes_outside_the_dead_band():
    assert reversals(np.array([0.1, 0.2, -0.1, -0.3, 0.05])) == 2
    # values inside the band are ignored, they do not split a run of one sign
    assert reversals(np.array([0.1, 0.001, -0.001, 0.2, -0.2])) == 1
    assert reversals(np.zeros(10)) == 0


def test_the_first_order_controller_drives_the_lane_at_top_speed():
    # no inertia: from rest it can hold its top speed from the first step, so covering 30 m takes
    # 30 m / v_max; the shipped policy gets within 3% of that, and stays on the line
    run = drive(CARDS / "diff_drive_first_order" / "sac.card.json", "waypoints", 3.0, lane_m=30.0)
    assert run.covered
    assert run.mean_speed_over_top >= 0.97, run
    assert run.lateral_max_m < 0.2, run

