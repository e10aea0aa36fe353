"""The dynobench table of docs/results.md from a `tread bench run dynobench_unicycles` folder.

    python3 viz/tables/dynobench_table.py out/dynobench

Reads every runs*.jsonl line (one finished run each) and prints, per problem and variant:
success over the seeds, the median time to the first solution, the median first cost and the
median cost at 1 s, 10 s and 30 s (over the runs solved by then), beside the published iDb-A*
row and the best published final cost (the authors' 2023 table and 2024 revision, as issue 32
quotes them). Python's standard library only.
"""

from __future__ import annotations

import json
import statistics
import sys
from pathlib import Path

# success / time to first / first cost / final cost (iDb-A*), and the best final cost published
PUBLISHED = {
    "unicycle1_v0/bugtrap_0": ("1.0 / 0.5 / 22.3 / 21.0", 20.9),
    "unicycle1_v0/kink_0": ("1.0 / 0.3 / 21.4 / 13.2", 13.2),
    "unicycle1_v0/parallelpark_0": ("1.0 / 0.1 / 3.1 / 3.1", 2.9),
    "unicycle1_v1/kink_0": ("1.0 / 0.2 / 23.8 / 21.1", 21.1),
    "unicycle1_v2/wall_0": ("1.0 / 0.8 / 20.8 / 18.4", 18.3),
    "unicycle2_v0/bugtrap_0": ("1.0 / 1.2 / 25.2 / 25.0", 25.0),
    "unicycle2_v0/kink_0": ("1.0 / 0.4 / 19.1 / 17.7", 17.7),
    "unicycle2_v0/parallelpark_0": ("1.0 / 0.1 / 5.8 / 5.8", 5.6),
}


def cost_at(trace: list, secs: float) -> float | None:
    best = None
    for _it, t, c in trace:
        if t <= secs:
            best = c
    return best


def med(xs: list[float]) -> str:
    return f"{statistics.median(xs):.2f}" if xs else "–"


def main(folder: str) -> None:
    runs = []
    for f in sorted(Path(folder).glob("runs*.jsonl")):
        runs += [json.loads(line) for line in f.read_text().splitlines() if line.strip()]
    if not runs:
        sys.exit(f"{folder}: no runs*.jsonl records")
    by = {}
    for r in runs:
        name = r["map"].removeprefix("shared-dynobench:")
        by.setdefault((name, r["variant"]), []).append(r)
    print("| problem | variant | success | first (s) | first cost | cost 1 s | cost 10 s | cost 30 s | best published | iDb-A* (succ / first s / first / final) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for (name, variant), rs in sorted(by.items()):
        solved = [r for r in rs if r["trace"]]
        first_t = [r["trace"][0][1] for r in solved]
        first_c = [r["trace"][0][2] for r in solved]
        at = {s: [c for r in solved if (c := cost_at(r["trace"], s)) is not None] for s in (1.0, 10.0, 30.0)}
        pub, best = PUBLISHED.get(name, ("–", None))
        checked = [r for r in rs if r.get("dynobench_feasible") is not None]
        refused = sum(1 for r in checked if not r["dynobench_feasible"])
        note = f" ({refused} refused by the checker)" if refused else ""
        print(
            f"| {name} | {variant} | {len(solved)}/{len(rs)}{note} | {med(first_t)} | {med(first_c)} | "
            f"{med(at[1.0])} | {med(at[10.0])} | {med(at[30.0])} | {best if best is not None else '–'} | {pub} |"
        )


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "out/dynobench")
