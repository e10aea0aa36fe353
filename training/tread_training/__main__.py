"""Command line: `python -m tread_training <command>`; see `--help`."""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="tread_training", description="Train, evaluate and export tread's goal-reaching controllers.")
    sub = p.add_subparsers(dest="cmd", required=True)

    t = sub.add_parser("train", help="train a controller on an MJCF robot and write its ONNX file and policy card")
    t.add_argument("--robot", required=True, help="MJCF file, or a built-in name: first-order, second-order, segway, unicycle1_v0, unicycle1_v1, unicycle1_v2, unicycle2_v0")
    t.add_argument("--algo", required=True, choices=["sac", "td3", "dqn", "slc"])
    t.add_argument("--config", default="full", choices=["full", "half", "quick"])
    t.add_argument("--seed", type=int, default=0)
    t.add_argument("--runs", type=Path, default=Path("training/runs"), help="where SB3 models and curves go (not committed)")
    t.add_argument("--out", type=Path, help="folder for <algo>.onnx and <algo>.card.json (default: training/policies/<model name>)")
    t.add_argument("--trials", type=int, default=30, help="evaluation trials of 100 goals for the card")
    t.add_argument(
        "--slc-model",
        default="index",
        choices=["index", "mse"],
        help="the SLC's model: index (the lookup; slc.*) or mse (the paper's regression; slc_mse.*)",
    )
    t.add_argument(
        "--goals",
        default="auto",
        choices=["auto", "point", "pose"],
        help="goals of the task: points (any heading), poses, or auto: poses for robots whose file gives tread:goal_weights",
    )
    t.add_argument(
        "--terrain",
        action="store_true",
        help="train on generated terrain (a MuJoCo robot: height fields, friction, a flat-to-rough curriculum); writes <algo>_terrain.*",
    )
    t.add_argument("--plan-problems", type=int, default=5, help="then plan with the new card on this many generated city problems (0: no)")

    e = sub.add_parser("export", help="export a finished run (ONNX + card) without training again")
    e.add_argument("--run", type=Path, required=True)
    e.add_argument("--out", type=Path, required=True)
    e.add_argument("--trials", type=int, default=30)

    v = sub.add_parser("validate", help="check a policy card against its ONNX file and robot")
    v.add_argument("card", type=Path)

    pl = sub.add_parser("plot", help="training-comparison plot (PNG + CSV) from finished runs")
    pl.add_argument("--robot", required=True)
    pl.add_argument("--runs", type=Path, default=Path("training/runs"))
    pl.add_argument("--png", type=Path, required=True)
    pl.add_argument("--csv", type=Path, required=True)

    pc = sub.add_parser("plan", help="plan with a policy card on generated problems (through the Python package tread)")
    pc.add_argument("--card", type=Path, required=True)
    pc.add_argument("--world", default="city:1", help="a world as `tread plan --map` takes it (default city:1)")
    pc.add_argument("--resolution", type=float, default=1.0, help="metres per cell")
    pc.add_argument("--problems", type=int, default=5)
    pc.add_argument("--time", type=float, default=1.0, help="seconds per problem")
    pc.add_argument("--iterations", type=int, help="iterations per problem instead of --time (the same trees on any machine)")
    pc.add_argument("--seed", type=int, default=1)

    wv = sub.add_parser("weave", help="drive a card's controller down a straight empty lane: swings, speed, lateral error")
    wv.add_argument("--card", type=Path, required=True)
    wv.add_argument("--spacing", type=float, nargs="+", default=[0.5, 1.0, 2.0, 3.0, 5.0], help="goal spacing / look-ahead (m)")
    wv.add_argument("--lane", type=float, default=60.0, help="lane length (m)")

    ev = sub.add_parser("evaluate", help="score a card's controller under the paper's protocol, on the flat or on generated terrain")
    ev.add_argument("--card", type=Path, required=True)
    ev.add_argument("--terrain", action="store_true", help="every trial on its own generated terrain (full roughness)")
    ev.add_argument("--trials", type=int, default=30)

    fx = sub.add_parser("fixtures", help="write the parity fixtures the Rust tests read")
    fx.add_argument("--out", type=Path, default=Path("tests/fixtures"))

    args = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    if args.cmd in ("train", "export"):
        from . import pipeline  # torch: only for the commands that need it

    if args.cmd == "train":
        card = pipeline.train_and_export(
            args.robot, args.algo, args.config, args.seed, args.runs, args.out, args.trials, argv or sys.argv[1:], args.slc_model, args.goals, args.terrain
        )
        if args.plan_problems > 0 and args.algo in ("sac", "slc"):
            _plan_check(card, "city:1", 1.0, args.plan_problems, 1.0, 1, required=False)
    elif args.cmd == "plan":
        _plan_check(args.card, args.world, args.resolution, args.problems, args.time, args.seed, required=True, iterations=args.iterations)
    elif args.cmd == "export":
        pipeline.export_run(args.run, args.out, args.trials)
    elif args.cmd == "validate":
        from .card import validate_card_file

        validate_card_file(args.card)
        print(f"{args.card}: valid")
    elif args.cmd == "plot":
        from .plots import training_comparison

        training_comparison(args.robot, args.runs, args.png, args.csv)
    elif args.cmd == "weave":
        from .weave import main as weave_main

        return weave_main(str(args.card), args.spacing, args.lane)
    elif args.cmd == "evaluate":
        import json

        from .evaluate import evaluate_card

        print(json.dumps(evaluate_card(args.card, args.terrain, args.trials).to_dict(), indent=1))
    elif args.cmd == "fixtures":
        from .fixtures import write_fixtures

        write_fixtures(args.out)
    return 0


def _plan_check(
    card: Path, world: str, resolution: float, problems: int, secs: float, seed: int, *, required: bool, iterations: int | None = None
) -> None:
    """Plans with `card` and prints the report (`iterations` per problem instead of `secs` when
    given). Without the package tread: an error when asked for (`plan`), a warning after training."""
    try:
        import tread  # noqa: F401
    except ImportError:
        msg = "the Python package tread is not installed (scripts/bootstrap builds it into the venv)"
        if required:
            raise SystemExit(f"error: {msg}")
        logging.warning("%s: no planning check", msg)
        return
    from .plan_check import plan_with_card

    print(plan_with_card(card, world=world, resolution=resolution, problems=problems, time=secs, seed=seed, iterations=iterations).summary())


if __name__ == "__main__":
    sys.exit(main())
