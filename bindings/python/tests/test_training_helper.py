"""The training loop closes in Python: `tread_training.plan_check` plans with a policy card
through this package and reports what DIRT made of it."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest


def _plan_check():
    try:
        from tread_training import plan_check
    except ImportError as e:
        if os.environ.get("CI") == "true":
            pytest.fail(f"tread_training is not importable ({e}); scripts/test installs it")
        pytest.skip(f"tread_training is not installed ({e}); TREAD_WITH_TRAINING=1 scripts/bootstrap installs it")
    return plan_check


def test_plan_with_the_shipped_card(policies):
    pc = _plan_check()
    # an iteration budget: the same trees however loaded the machine is
    check = pc.plan_with_card(policies / "diff_drive_first_order" / "sac.card.json", world="city:1:96", problems=3, iterations=600)
    assert check.robot == "diff_drive_first_order" and check.expansion == "rlc"
    assert len(check.rows) == 3
    assert check.success_rate == 1.0
    assert 1.0 <= check.median_cost_over_lower_bound < 2.0
    assert "solved 3/3" in check.summary() and "600 iterations each" in check.summary()
    assert all(r.iterations == 600 for r in check.rows)
    slc = pc.plan_with_card(policies / "diff_drive_first_order" / "slc.card.json", world="city:1:96", problems=1, time=0.4)
    assert slc.expansion == "slc" and slc.rows[0].iterations > 0 and "0.4 s each" in slc.summary()


def test_plan_command(policies, repo):
    _plan_check()
    card = policies / "diff_drive_second_order" / "sac.card.json"
    run = subprocess.run(
        [sys.executable, "-m", "tread_training", "plan", "--card", str(card), "--world", "city:2:96", "--problems", "2", "--iterations", "600"],
        capture_output=True, text=True, timeout=600, cwd=repo,
    )
    assert run.returncode == 0, run.stderr
    assert "diff_drive_second_order" in run.stdout and "solved 2/2" in run.stdout
