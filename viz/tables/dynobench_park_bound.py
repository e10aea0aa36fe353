"""How few steps dynobench's unicycle1_v0 parallel park needs, with and without penetration.

A direct transcription, independent of tread's planner: the plan's N controls are the variables
(v, w in [-0.5, 0.5]), the model is dynobench's (explicit Euler at 0.1 s), and SLSQP (scipy) is
asked for any plan whose end is within the goal tolerance in dynobench's distance
(||dp|| + 0.5 |dθ|) and whose footprint (0.5 m x 0.25 m) keeps at least -PENETRATION from every
box at every state (the footprint's boundary sampled every 2 cm against each box, and each box's
corners against the footprint), the centre inside min/max. From several random starts per case it
prints the closest end each start reached among plans that keep clear; a local method, so what
it prints is what it found, not a proof.

    python3 viz/tables/dynobench_park_bound.py ../shared/data/dynobench/envs/unicycle1_v0/parallelpark_0.yaml [STARTS]

The problem file is dynobench's (MIT), read where it lies; only its boxes are read.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import re

import numpy as np
from scipy.optimize import minimize

DT = 0.1
LENGTH, WIDTH = 0.5, 0.25
TOLERANCE = 0.03


def footprint_points() -> np.ndarray:
    xs = np.linspace(-LENGTH / 2, LENGTH / 2, 26)
    ys = np.linspace(-WIDTH / 2, WIDTH / 2, 14)
    top = np.column_stack([xs, np.full_like(xs, WIDTH / 2)])
    bottom = np.column_stack([xs, np.full_like(xs, -WIDTH / 2)])
    front = np.column_stack([np.full_like(ys, LENGTH / 2), ys])
    back = np.column_stack([np.full_like(ys, -LENGTH / 2), ys])
    return np.vstack([top, bottom, front, back])


def box_sdf(points: np.ndarray, half: np.ndarray) -> np.ndarray:
    """Signed distance of points (..., 2) to a centred box of half sizes `half`."""
    q = np.abs(points) - half
    return np.linalg.norm(np.maximum(q, 0.0), axis=-1) + np.minimum(q.max(axis=-1), 0.0)


def read_problem(path: Path) -> dict[str, list[list[float]]]:
    """The flow-style lists of a dynobench problem file, by key, in order (boxes only)."""
    out: dict[str, list[list[float]]] = {}
    for line in path.read_text().splitlines():
        m = re.match(r"\s*(?:- )?(\w+):\s*\[([^\]]*)\]", line)
        if m:
            out.setdefault(m.group(1), []).append([float(v) for v in m.group(2).split(",")])
        elif re.match(r"\s*(?:- )?type:\s*(\w+)", line) and "box" not in line and "unicycle" not in line:
            sys.exit(f"{path}: only box obstacles are read here: {line.strip()}")
    return out


class Park:
    def __init__(self, path: Path, steps: int, penetration: float):
        doc = read_problem(path)
        self.lo, self.hi = np.array(doc["min"][0]), np.array(doc["max"][0])
        self.boxes = [(np.array(c), np.array(s) / 2) for c, s in zip(doc["center"], doc["size"])]
        self.start, self.goal = np.array(doc["start"][0]), np.array(doc["goal"][0])
        self.steps, self.penetration = steps, penetration
        self.points = footprint_points()
        self.corners = np.array([[(c + s * h) for s in ([-1, -1], [-1, 1], [1, -1], [1, 1])] for c, h in self.boxes])

    def roll(self, u: np.ndarray) -> np.ndarray:
        u = u.reshape(-1, 2)
        s = np.empty((len(u) + 1, 3))
        s[0] = self.start
        for k, (v, w) in enumerate(u):
            x, y, th = s[k]
            s[k + 1] = (x + v * np.cos(th) * DT, y + v * np.sin(th) * DT, th + w * DT)
        return s

    def goal_slack(self, u: np.ndarray, tolerance: float) -> float:
        e = self.roll(u)[-1] - self.goal
        return tolerance - (np.hypot(e[0], e[1]) + 0.5 * abs(e[2]))

    def clearance(self, u: np.ndarray) -> np.ndarray:
        s = self.roll(u)[1:]
        c, si = np.cos(s[:, 2]), np.sin(s[:, 2])
        rot = np.stack([np.stack([c, -si], -1), np.stack([si, c], -1)], -2)  # (n, 2, 2)
        world = np.einsum("nij,pj->npi", rot, self.points) + s[:, None, :2]
        d = np.full(len(s), np.inf)
        for (centre, half), corners in zip(self.boxes, self.corners):
            d = np.minimum(d, box_sdf(world - centre, half).min(axis=1))
            local = np.einsum("nji,cnj->nci", rot, corners[:, None, :] - s[None, :, :2])
            d = np.minimum(d, box_sdf(local, np.array([LENGTH / 2, WIDTH / 2])).min(axis=1))
        return d + self.penetration

    def inside(self, u: np.ndarray) -> np.ndarray:
        p = self.roll(u)[1:, :2]
        return np.concatenate([(p - self.lo).ravel(), (self.hi - p).ravel()])

    def closest(self, u0: np.ndarray) -> float | None:
        """The end's distance to the goal of the plan SLSQP finds from `u0`, if it keeps clear."""
        r = minimize(
            lambda u: -self.goal_slack(u, 0.0),
            u0,
            method="SLSQP",
            bounds=[(-0.5, 0.5)] * len(u0),
            constraints=[{"type": "ineq", "fun": self.clearance}, {"type": "ineq", "fun": self.inside}],
            options={"maxiter": 400, "ftol": 1e-10},
        )
        if self.clearance(r.x).min() < -1e-6 or self.inside(r.x).min() < -1e-6:
            return None
        return -self.goal_slack(r.x, 0.0)


def main() -> None:
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    path = Path(sys.argv[1])
    if not path.is_file():
        sys.exit(f"{path}: no such problem file (dynobench's problems are in ../shared/data/dynobench/envs)")
    starts = int(sys.argv[2]) if len(sys.argv) > 2 else 4
    if not 1 <= starts <= 100:
        sys.exit(f"starts {starts}: must be in [1, 100]")
    print(f"{path.name}: closest end (dynobench's distance, m) of {starts} random starts; tolerance {TOLERANCE}")
    for steps in (29, 30):
        for penetration in (0.0, 0.01):
            park = Park(path, steps, penetration)
            rng = np.random.default_rng(steps)
            found = [park.closest(rng.uniform(-0.5, 0.5, 2 * steps)) for _ in range(starts)]
            clear = [f for f in found if f is not None]
            best = min(clear) if clear else float("nan")
            verdict = "reaches the goal" if best <= TOLERANCE else "misses the goal"
            print(
                f"{steps} steps ({steps * DT:.1f} s), penetration up to {penetration * 100:.0f} cm: closest "
                f"{best:.4f} m ({len(clear)} of {starts} starts kept clear): {verdict}"
            )
            sys.stdout.flush()


if __name__ == "__main__":
    main()
