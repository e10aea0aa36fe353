"""Benchmark: the same DIRT + RLC plan from Python and from the command line, side by side.

Each round runs the command line (`tread plan ... --json`) and `tread.plan` on the same problem
with the same time budget, alternating which goes first, and reads the planner's own
iterations per second from both. The Python side runs each round in a fresh interpreter, as the
command line runs in a fresh process (first use of ONNX Runtime included), and, for comparison,
all rounds in one interpreter (as a script planning many times would). It also times what the Python call costs beyond planning:
set-up (robot, world, field, lower bound, policy), the replay that checks the solution, and the
conversion of the results to numpy (states, plan, trace, tree) and to the solution file's JSON.

    python bindings/python/bench/bench_plan.py --bin target/release/tread --rounds 7

Build both in release first (`TREAD_PYTHON_PROFILE=release source scripts/bootstrap` and
`cargo build --release -p tread-cli`): a dev build of either is several times slower.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

import tread

REPO = Path(__file__).resolve().parents[3]


def cli_round(bin_path: Path, args: list[str]) -> dict:
    t0 = time.perf_counter()
    run = subprocess.run([str(bin_path), "plan", *args, "--json"], capture_output=True, text=True, check=True, cwd=REPO)
    wall = time.perf_counter() - t0
    v = json.loads(run.stdout)
    return {"ips": v["iterations_per_sec"], "wall": wall, "plan": v["plan_secs"], "cost_lb": v["cost_over_lower_bound"]}


def py_round(kw: dict) -> dict:
    t0 = time.perf_counter()
    r = tread.plan(**kw)
    t1 = time.perf_counter()
    # what a user reads back: every array, and the solution file
    _ = (r.states, r.poses, r.plan.controls, r.plan.durations, r.trace, r.tree, r.to_json())
    t2 = time.perf_counter()
    return {
        "ips": r.iterations_per_sec,
        "wall": t1 - t0,
        "plan": r.plan_secs,
        "setup": r.setup_secs,
        "call_overhead": (t1 - t0) - r.plan_secs,
        "conversion": t2 - t1,
        "nodes": r.nodes,
        "cost_lb": r.cost_over_lower_bound,
    }


def py_fresh_round(kw: dict) -> dict:
    """`py_round` in a new interpreter."""
    run = subprocess.run([sys.executable, __file__, "--one-round", json.dumps(kw)], capture_output=True, text=True, check=True, cwd=REPO)
    return json.loads(run.stdout)


def main() -> None:
    if len(sys.argv) == 3 and sys.argv[1] == "--one-round":
        print(json.dumps(py_round(json.loads(sys.argv[2]))))
        return
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bin", type=Path, default=REPO / "target" / "release" / "tread")
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--iterations", type=int, default=2000,
                    help="iterations per run (default 2000, about 1 s): the same tree on both sides, so the time compares")
    ap.add_argument("--time", type=float, help="a time budget per run (s) instead of iterations")
    ap.add_argument("--map", default="city:1", help="the world (default: city:1, 128 m x 128 m)")
    ap.add_argument("--robot", default="first-order")
    ap.add_argument("--json", type=Path, help="also write the figures here")
    args = ap.parse_args()

    budget = ["--time", str(args.time)] if args.time else ["--iterations", str(args.iterations)]
    cli_args = ["--robot", args.robot, "--map", args.map, "--expansion", "rlc", *budget, "--seed", "1"]
    kw = dict(robot=args.robot, world=args.map, expansion="rlc", seed=1)
    kw.update({"time": args.time} if args.time else {"iterations": args.iterations})
    cli, py, warm = [], [], []
    for k in range(args.rounds):
        if k % 2 == 0:
            cli.append(cli_round(args.bin, cli_args))
            py.append(py_fresh_round(kw))
        else:
            py.append(py_fresh_round(kw))
            cli.append(cli_round(args.bin, cli_args))
        warm.append(py_round(kw))

    def med(rows: list[dict], key: str) -> float:
        return statistics.median(r[key] for r in rows)

    ratio = statistics.median(p["ips"] / c["ips"] for p, c in zip(py, cli))
    out = {
        "robot": args.robot,
        "map": args.map,
        "budget": " ".join(budget),
        "rounds": args.rounds,
        "cli_iterations_per_sec": med(cli, "ips"),
        "python_iterations_per_sec": med(py, "ips"),
        "python_over_cli": ratio,
        "python_in_one_interpreter_iterations_per_sec": med(warm, "ips"),
        "python_setup_ms": 1e3 * med(py, "setup"),
        "python_call_overhead_ms": 1e3 * med(py, "call_overhead"),
        "python_conversion_ms": 1e3 * med(py, "conversion"),
        "python_warm_setup_ms": 1e3 * med(warm[1:] or warm, "setup"),
        "python_warm_call_overhead_ms": 1e3 * med(warm[1:] or warm, "call_overhead"),
        "python_warm_conversion_ms": 1e3 * med(warm[1:] or warm, "conversion"),
        "python_nodes": med(py, "nodes"),
        "cli_process_overhead_ms": 1e3 * statistics.median(c["wall"] - c["plan"] for c in cli),
    }
    print(f"DIRT + RLC, {args.robot} on {args.map}, {' '.join(budget)} per run, {args.rounds} rounds (medians)")
    print(f"  command line  {out['cli_iterations_per_sec']:9.0f} iterations/s")
    print(f"  Python        {out['python_iterations_per_sec']:9.0f} iterations/s   ({ratio:.3f} x the command line, median of pairs; a fresh interpreter per run)")
    print(f"  Python, all runs in one interpreter {out['python_in_one_interpreter_iterations_per_sec']:9.0f} iterations/s")
    for label, pre in (("a fresh interpreter", "python_"), ("a warm interpreter", "python_warm_")):
        print(f"  in {label}: the call beyond planning {out[pre + 'call_overhead_ms']:.1f} ms "
              f"(set-up {out[pre + 'setup_ms']:.1f} ms: robot, world, field, lower bound, policy; the rest: the replay "
              f"and the result); reading every array and the JSON back {out[pre + 'conversion_ms']:.1f} ms "
              f"({out['python_nodes']:.0f} nodes)")
    print(f"  command line beyond planning (process, set-up, output): {out['cli_process_overhead_ms']:.1f} ms")
    if args.json:
        args.json.write_text(json.dumps(out, indent=2) + "\n")


if __name__ == "__main__":
    main()
