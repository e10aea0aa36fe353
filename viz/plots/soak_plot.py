"""A soak run's memory and cost over time, from `scripts/soak` folders: the resident memory
(sampled every 10 s) and the best cost over the lower bound (the run's anytime trace), one line
per run. Writes `<dir>/soak.png`, and prints each run's figures.

    python viz/plots/soak_plot.py OUT_DIR
"""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("dir", type=Path)
    a = ap.parse_args()
    fig, ax = plt.subplots(1, 2, figsize=(12, 4), dpi=100)
    for rss_file in sorted(a.dir.glob("*.rss.csv")):
        label = rss_file.name.removesuffix(".rss.csv")
        with open(rss_file) as f:
            rss = [(float(r["secs"]), float(r["rss_mib"])) for r in csv.DictReader(f)]
        run = json.loads((a.dir / f"{label}.json").read_text())
        lb = run["lower_bound"]
        trace = [(r["time_secs"], r["best_cost"] / lb) for r in run["trace"] if r["best_cost"] is not None]
        ax[0].plot([t / 60 for t, _ in rss], [m for _, m in rss], label=label)
        if trace:
            # a step line: the best cost holds until the next row
            xs, ys = [], []
            for (t, c), nxt in zip(trace, trace[1:] + [(run["plan_secs"], trace[-1][1])]):
                xs += [t / 60, nxt[0] / 60]
                ys += [c, c]
            ax[1].plot(xs, ys, label=label)
        rises = sum(1 for (_, c0), (_, c1) in zip(trace, trace[1:]) if c1 > c0 + 1e-12)
        peak = max(m for _, m in rss)
        print(
            f"{label}: {run['plan_secs']:.0f} s, stop {run['stop']}, {run['nodes']} nodes, "
            f"held at most {run['peak_held_bytes'] / 2**20:.1f} MiB of {run['max_memory_mib']:.0f}, "
            f"RSS peak {peak:.1f} MiB, reclaimed {run['reclaimed']}, "
            f"cost {trace[-1][1]:.4f}x the lower bound, cost rises {rises}"
        )
    ax[0].set_xlabel("minutes")
    ax[0].set_ylabel("resident memory (MiB)")
    ax[1].set_xlabel("minutes")
    ax[1].set_ylabel("best cost / lower bound")
    for x in ax:
        x.grid(alpha=0.3)
        x.legend()
    fig.tight_layout()
    fig.savefig(a.dir / "soak.png")


if __name__ == "__main__":
    main()
