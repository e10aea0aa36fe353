"""Plan across a generated city with DIRT and the shipped learned controller, then draw the map,
the local-goal field's h*, the search tree and the solution with matplotlib.

    python bindings/python/examples/plan_and_plot.py --out plan.png
"""

from __future__ import annotations

import argparse

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402
from matplotlib.patches import Circle, Polygon  # noqa: E402

import tread  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="plan.png", help="the PNG to write")
    ap.add_argument("--seed", type=int, default=1, help="the planner's seed")
    ap.add_argument("--time", type=float, default=1.0, help="planning time (s)")
    args = ap.parse_args()

    robot = tread.Robot.builtin("first-order")
    world = tread.World.city(seed=1, size=128)
    # generated problem 0: start and goal at least 0.4 x the map's side apart
    result = tread.plan(robot, world, expansion="rlc", time=args.time, seed=args.seed)
    print(result)
    if not result.solved:
        raise SystemExit("no solution within the budget")

    occupancy = world.occupancy()
    field = world.field(result.goal[:2], robot)
    res = world.resolution_m()
    h, w = occupancy.shape
    extent = (0, w * res, 0, h * res)

    fig, ax = plt.subplots(figsize=(8, 8), dpi=100)
    h_star = np.where(np.isfinite(field.h_star), field.h_star, np.nan)
    ax.imshow(h_star, origin="lower", extent=extent, cmap="viridis", alpha=0.35)
    ax.imshow(np.ma.masked_where(~occupancy, occupancy), origin="lower", extent=extent, cmap="gray_r", vmin=0, vmax=1.4)
    tree = result.tree
    ax.add_collection(LineCollection(tree.edge_paths(), colors="#4a6fa5", linewidths=0.4, alpha=0.6))
    poses = result.poses
    ax.plot(poses[:, 0], poses[:, 1], color="#d21e1e", linewidth=2.0, label=f"solution: {result.cost:.1f} s")
    x, y, theta = result.start
    c, s = np.cos(theta), np.sin(theta)
    outline = robot.footprint @ np.array([[c, s], [-s, c]]) + (x, y)
    ax.add_patch(Polygon(outline, closed=True, color="#1eaa3c"))
    gx, gy, gr = result.goal
    ax.add_patch(Circle((gx, gy), max(gr, 1.0), fill=False, color="#1eaa3c", linewidth=2))
    ax.set_xlim(extent[0], extent[1])
    ax.set_ylim(extent[2], extent[3])
    ax.set_aspect("equal")
    ax.set_title(
        f"DIRT + RLC on {world.label}: {result.cost_over_lower_bound:.2f} x the lower bound, "
        f"{result.nodes} nodes in {result.plan_secs:.1f} s",
        fontsize=10,
    )
    ax.legend(loc="upper left", fontsize=9)
    fig.tight_layout()
    fig.savefig(args.out)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
