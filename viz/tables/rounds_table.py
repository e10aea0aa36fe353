"""The rounds table of docs/performance.md from two `tread bench run` folders of a rounds
experiment: the same sweep run with one and with two propagation threads per run.

    python3 viz/tables/rounds_table.py docs/results/rounds_first_order

Reads `threads_1/runs.jsonl` and `threads_2/runs.jsonl` under the folder and prints, per
(variant, threads) present in both: the mean iterations per second, the median cost over the
lower bound at 0.1, 1 and 2 s (read from each run's trace; a run not solved by then counts as
unsolved, and the number solved is given), the mean over the solved runs at 1 and 2 s, and the
median first solution; then the two-thread speed-up of each variant run both ways. Only the runs
whose (map, problem, seed) every row has are counted. Python's standard library only.
"""

from __future__ import annotations

import json
import statistics
import sys
from pathlib import Path

TIMES = (0.1, 1.0, 2.0)


def load(path: Path) -> dict[str, dict[tuple, dict]]:
    runs: dict[str, dict[tuple, dict]] = {}
    with path.open() as f:
        for line in f:
            r = json.loads(line)
            runs.setdefault(r["variant"], {})[(r["map"], r["problem"], r["seed"])] = r
    return runs


def cost_at(run: dict, t: float) -> float | None:
    cost = None
    for _iteration, secs, c in run.get("trace") or []:
        if secs <= t:
            cost = c
    return cost


def main(folder: str) -> None:
    base = Path(folder)
    rows = []
    for threads in (1, 2):
        path = base / f"threads_{threads}" / "runs.jsonl"
        if not path.exists():
            sys.exit(f"{path}: missing (run the experiment with --threads {threads})")
        for variant, runs in sorted(load(path).items()):
            rows.append((variant, threads, runs))
    keys = set.intersection(*(set(runs) for _, _, runs in rows))
    if not keys:
        sys.exit(f"{folder}: no (map, problem, seed) is in every row")
    speed = {}
    print(f"{len(keys)} runs per row")
    print("| variant | threads | iterations/s | median cost / lower bound at 0.1 / 1 / 2 s (solved) "
          "| mean at 1 / 2 s | median first solution |")
    print("|---|---|---|---|---|---|")
    for variant, threads, runs in rows:
        ips = statistics.mean(runs[k]["iterations"] / runs[k]["secs"] for k in keys)
        speed[(variant, threads)] = ips
        medians, means = [], []
        for t in TIMES:
            ratios = [cost_at(runs[k], t) / runs[k]["lower_bound"] if cost_at(runs[k], t) else float("inf")
                      for k in keys]
            solved = [x for x in ratios if x != float("inf")]
            med = statistics.median(ratios)
            medians.append(f"{med:.3f} ({len(solved)})" if med != float("inf") else f"– ({len(solved)})")
            if t >= 1.0:
                means.append(f"{statistics.mean(solved):.3f}" if solved else "–")
        firsts = [runs[k]["trace"][0][1] for k in keys if runs[k].get("trace")]
        first = f"{statistics.median(firsts):.3f} s" if firsts else "–"
        print(f"| {variant} | {threads} | {ips:.0f} | {' / '.join(medians)} | {' / '.join(means)} | {first} |")
    for variant in sorted({v for v, _, _ in rows}):
        if (variant, 1) in speed and (variant, 2) in speed:
            print(f"{variant}: 2 threads / 1 thread {speed[(variant, 2)] / speed[(variant, 1)]:.2f}x")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])
