"""One command trains a controller for a new robot from its MJCF file and writes ONNX + card."""

import json

from tread_training.__main__ import main
from tread_training.card import validate_card_file
from tread_training.robots import MJCF_DIR


def test_train_a_new_robot_from_its_mjcf(tmp_path):
    xml = (MJCF_DIR / "diff_drive_first_order.xml").read_text()
    xml = xml.replace('model="diff_drive_first_order"', 'model="my_wide_tank"')
    xml = xml.replace('data="0.6"/>', 'data="0.8"/>').replace('ctrlrange="-0.7 0.7"', 'ctrlrange="-1.0 1.0"')
    robot = tmp_path / "my_wide_tank.xml"
    robot.write_text(xml)
    out = tmp_path / "policies"
    args = ["train", "--robot", str(robot), "--algo", "slc", "--config", "quick", "--out", str(out), "--runs", str(tmp_path / "runs"), "--trials", "1"]
    assert main(args) == 0
    card = validate_card_file(out / "slc.card.json")
    assert card["robot"]["control_hi"] == [1.0, 1.0]
    assert card["robot"]["name"] == "my_wide_tank"
    assert card["training"]["command"].startswith("scripts/train --robot")
    assert card["evaluation"]["success_rate"] > 0.3, card["evaluation"]
    assert main(["validate", str(out / "slc.card.json")]) == 0
    # the card pins the file: editing the robot afterwards invalidates it
    robot.write_text(xml.replace("0.8", "0.9"))
    card_text = json.loads((out / "slc.card.json").read_text())
    from tread_training.card import CardError, validate_card

    try:
        validate_card(card_text, out)
    except CardError as e:
        assert "SHA-256" in str(e)
    else:
        raise AssertionError("a card for an edited robot must not validate")
