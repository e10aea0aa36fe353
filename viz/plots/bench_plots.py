"""The paper's four-panel figure from a `tread bench` folder: success rate and normalised cost,
each vs time and vs iterations, one line per planner variant. Writes `<dir>/plots.png`.

    python viz/plots/bench_plots.py OUT_DIR [--title TITLE]
"""

from __future__ import annotations

import argparse
import csv
from collections import defaultdict
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read(path: Path, x: str) -> dict[str, list[tuple[float, float, float]]]:
    rows: dict[str, list[tuple[float, float, float]]] = defaultdict(list)
    with open(path) as f:
        for r in csv.DictReader(f):
            cost = float(r["normalised_cost"]) if r["normalised_cost"] else float("nan")
            rows[r["variant"]].append((float(r[x]), float(r["success"]), cost))
    return rows


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("dir", type=Path)
    ap.add_argument("--title", default="")
    a = ap.parse_args()
    by_t = read(a.dir / "by_time.csv", "secs")
    by_i = read(a.dir / "by_iterations.csv", "iterations")
    fig, ax = plt.subplots(1, 4, figsize=(16, 3.6), dpi=100)
    for v in by_t:
        t, i = by_t[v], by_i[v]
        ax[0].plot([r[0] for r in t], [r[1] for r in t], label=v)
        ax[1].plot([r[0] for r in i], [r[1] for r in i], label=v)
        ax[2].plot([r[0] for r in t], [r[2] for r in t], label=v)
        ax[3].plot([r[0] for r in i], [r[2] for r in i], label=v)
    labels = [
        ("time (s)", "success rate"),
        ("iterations", "success rate"),
        ("time (s)", "cost / best cost found"),
        ("iterations", "cost / best cost found"),
    ]
    for k, (xl, yl) in enumerate(labels):
        ax[k].set_xscale("log")
        ax[k].set_xlabel(xl)
        ax[k].set_ylabel(yl)
        ax[k].grid(alpha=0.3)
    ax[0].set_ylim(-0.02, 1.02)
    ax[1].set_ylim(-0.02, 1.02)
    ax[0].legend(fontsize=8)
    fig.suptitle(a.title)
    fig.tight_layout()
    fig.savefig(a.dir / "plots.png")


if __name__ == "__main__":
    main()
