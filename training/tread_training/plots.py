"""The training-comparison plot (the paper's Fig. 5): controller cost vs training steps."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker  # noqa: E402

from .robots import load_robot  # noqa: E402

LABELS = {"sac": "SAC+HER", "td3": "TD3+HER", "dqn": "DQN+HER"}
COLOURS = {"sac": "#1f77b4", "td3": "#ff7f0e", "dqn": "#2ca02c", "slc": "#9467bd"}


def read_curve(path: Path) -> list[dict[str, float]]:
    """A run's `curve.csv` as floats."""
    with open(path) as f:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]


def training_comparison(robot: str, runs: Path, png: Path, csv_out: Path, slc_card: Path | None = None) -> None:
    """Two panels per robot: mean time to the goal (failures at the episode length) and success
    rate, vs training steps, for every algorithm with a finished run in `runs/<model name>/`, with
    the baseline and the lower bound. Also writes all points as one CSV."""
    spec = load_robot(robot)
    # run folders are named after the model (`scripts/train`) or after the name given
    folders = [runs / spec.name, runs / str(robot)]
    curves = {}
    for a in ("sac", "td3", "dqn"):
        for folder in folders:
            if (folder / a / "curve.csv").is_file():
                curves[a] = read_curve(folder / a / "curve.csv")
                break
    folder = folders[0]
    if not curves:
        raise FileNotFoundError(f"no finished runs under {folder}")
    png.parent.mkdir(parents=True, exist_ok=True)
    csv_out.parent.mkdir(parents=True, exist_ok=True)
    fig, (ax_c, ax_s) = plt.subplots(1, 2, figsize=(10, 3.8), dpi=110)
    for algo, rows in curves.items():
        steps = [r["step"] for r in rows]
        ax_c.plot(steps, [r["mean_cost_s"] for r in rows], "-o", ms=3, color=COLOURS[algo], label=LABELS[algo])
        ax_s.plot(steps, [r["success_rate"] for r in rows], "-o", ms=3, color=COLOURS[algo], label=LABELS[algo])
    any_rows = next(iter(curves.values()))
    ax_c.axhline(any_rows[0]["baseline_cost_s"], color="k", ls="--", lw=1, label="turn-then-drive baseline")
    ax_c.axhline(any_rows[0]["lower_bound_s"], color="grey", ls=":", lw=1, label="lower bound (d - tol) / v_max")
    card = slc_card or (Path(__file__).resolve().parents[1] / "policies" / spec.name / "slc.card.json")
    if card.is_file():
        ev = json.loads(card.read_text())["evaluation"]
        ax_c.axhline(ev["mean_cost_s"], color=COLOURS["slc"], ls="-.", lw=1, label="SLC (supervised, final)")
        ax_s.axhline(ev["success_rate"], color=COLOURS["slc"], ls="-.", lw=1, label="SLC (supervised, final)")
    kfmt = matplotlib.ticker.FuncFormatter(lambda x, _: f"{x / 1000:.0f}k")
    ax_c.xaxis.set_major_formatter(kfmt)
    ax_s.xaxis.set_major_formatter(kfmt)
    ax_c.set_xlabel("training steps (decisions)")
    ax_c.set_ylabel("mean time to goal (s), failures at episode length")
    ax_s.set_xlabel("training steps (decisions)")
    ax_s.set_ylabel("success rate")
    ax_s.set_ylim(-0.02, 1.02)
    ax_c.legend(fontsize=7)
    ax_s.legend(fontsize=7, loc="lower right")
    fig.suptitle(f"{spec.name}: goal-reaching controllers, 100 goals per point")
    fig.tight_layout()
    fig.savefig(png)
    plt.close(fig)
    with open(csv_out, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["robot", "algorithm", "step", "success_rate", "mean_cost_s", "baseline_cost_s", "lower_bound_s"])
        for algo, rows in curves.items():
            for r in rows:
                w.writerow([spec.name, algo, int(r["step"]), r["success_rate"], r["mean_cost_s"], r["baseline_cost_s"], r["lower_bound_s"]])
