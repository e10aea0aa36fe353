"""The committed parity fixtures are what this package computes now (else the Rust tests would
compare against stale numbers): regenerate them into a temporary folder and compare."""

import json

from tread_training.fixtures import write_fixtures
from tread_training.robots import REPO_ROOT


def test_committed_fixtures_are_current(tmp_path):
    write_fixtures(tmp_path)
    committed = REPO_ROOT / "tests" / "fixtures"
    for sub in ("dynamics", "features", "onnx"):
        fresh = sorted(p.name for p in (tmp_path / sub).glob("*.json"))
        have = sorted(p.name for p in (committed / sub).glob("*.json"))
        assert fresh == have, f"{sub}: {have} committed, {fresh} expected"
        for name in fresh:
            a = json.loads((tmp_path / sub / name).read_text())
            b = json.loads((committed / sub / name).read_text())
            assert a == b, f"tests/fixtures/{sub}/{name} is stale: run `python -m tread_training fixtures`"
