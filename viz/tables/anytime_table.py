"""The anytime table of docs/results.md from a `tread bench run` folder (city maps, cost maps).

    python3 viz/tables/anytime_table.py docs/results/optimiser_cities

Reads the sweep's by_time.csv and summary.csv and prints, per variant: the mean cost over the
lower bound (over the runs solved by then, as the sweep computes it) at the sweep's sampled
times nearest 0.1, 1, 3 and 10 s, the share solved at 0.1 s, the median time and iteration of
the first solution, and the iterations per second. Python's standard library only.
"""

from __future__ import annotations

import csv
import sys
from pathlib import Path

TIMES = (0.1, 1.0, 3.0, 10.0)


def main(folder: str) -> None:
    d = Path(folder)
    by_time = list(csv.DictReader((d / "by_time.csv").open()))
    summary = {r["variant"]: r for r in csv.DictReader((d / "summary.csv").open())}
    print("| | " + " | ".join(f"{t:g} s" for t in TIMES) + " | solved at 0.1 s | first solution | iterations/s |")
    print("|---" * (len(TIMES) + 4) + "|")
    for variant, s in summary.items():
        rows = [r for r in by_time if r["variant"] == variant]
        near = [min(rows, key=lambda r: abs(float(r["secs"]) - t)) for t in TIMES]
        cells = [f"{float(r['cost_over_lower_bound']):.3f}" if r["cost_over_lower_bound"] else "–" for r in near]
        print(
            f"| {variant} | " + " | ".join(cells) + f" | {100 * float(near[0]['success']):.0f}% | "
            f"{float(s['median_first_solution_secs']):.4f} s, {float(s['median_first_solution_iteration']):.0f} it | "
            f"{s['iterations_per_sec']} |"
        )


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "out/optimiser_cities")
