"""Policy cards: the shipped ones validate; a wrong card is rejected, naming the problem."""

import copy
import json
import shutil
from pathlib import Path

import pytest

from tread_training.card import CardError, validate_card, validate_card_file
from tread_training.robots import REPO_ROOT

CARDS = sorted((REPO_ROOT / "training" / "policies").glob("*/*.card.json"))


def test_policies_are_shipped():
    names = {(c.parent.name, c.name) for c in CARDS}
    for robot in ("diff_drive_first_order", "diff_drive_second_order", "segway_rmp440le"):
        for algo in ("sac", "slc"):
            assert (robot, f"{algo}.card.json") in names, f"{robot}/{algo} is not shipped"


@pytest.mark.parametrize("card", CARDS, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_shipped_card_is_valid(card):
    c = validate_card_file(card)
    assert c["evaluation"]["trials"] == 30 and c["evaluation"]["goals"] == 100


def mutations():
    yield "input_dim", lambda c: c["onnx"].__setitem__("input_dim", c["onnx"]["input_dim"] + 1), "observation layout has"
    yield "robot hash", lambda c: c["robot"].__setitem__("sha256", "0" * 64), "has SHA-256"
    yield "bounds", lambda c: c["robot"].__setitem__("control_hi", [9.0, 9.0]), "control bounds"
    yield "decision", lambda c: c["decision"].__setitem__("secs", 1.0), "decision.secs"
    yield "missing", lambda c: c.pop("goal"), "missing field `goal.tolerance_m`"
    yield "format", lambda c: c.__setitem__("format", "something/2"), "`format`"
    yield "onnx", lambda c: c["onnx"].__setitem__("file", "nope.onnx"), "does not exist"
    yield "output", lambda c: c["onnx"].__setitem__("output_dim", 7), "onnx.output_dim"


@pytest.mark.parametrize("name,mutate,message", list(mutations()), ids=[m[0] for m in mutations()])
def test_wrong_card_is_rejected(tmp_path, name, mutate, message):
    src = REPO_ROOT / "training" / "policies" / "diff_drive_first_order" / "sac.card.json"
    card = json.loads(src.read_text())
    shutil.copy(src.parent / card["onnx"]["file"], tmp_path / card["onnx"]["file"])
    validate_card(copy.deepcopy(card), tmp_path)  # the copy itself is fine
    mutate(card)
    with pytest.raises(CardError, match=message.replace("(", r"\(").replace(".", r"\.")):
        validate_card(card, tmp_path)


def test_onnx_with_other_shapes_is_rejected(tmp_path):
    first = REPO_ROOT / "training" / "policies" / "diff_drive_first_order" / "sac.card.json"
    second = REPO_ROOT / "training" / "policies" / "diff_drive_second_order" / "sac.card.json"
    card = json.loads(first.read_text())
    shutil.copy(second.parent / "sac.onnx", tmp_path / "sac.onnx")  # 4 inputs, the card says 2
    card["onnx"].pop("sha256")
    with pytest.raises(CardError, match=r"ONNX input shape is \['batch', 4\]"):
        validate_card(card, tmp_path)


def test_unreadable_card(tmp_path):
    p = Path(tmp_path) / "x.card.json"
    p.write_text("{not json")
    with pytest.raises(CardError, match="not readable as JSON"):
        validate_card_file(p)
