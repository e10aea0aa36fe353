"""Generated terrain for training a MuJoCo vehicle's controller off the flat.

A terrain episode puts the robot on a MuJoCo height field (`<hfield>`) of `SIDE_M` x `SIDE_M`,
drawn afresh every episode from a seeded generator: a few broad hills and hollows, sometimes a
ridge, and a scatter of small bumps, with the ground's friction drawn too (a slippery episode is
one the tyres slide on). `roughness` in [0, 1] scales every height and how far the friction drops:
0 is the flat floor, 1 the full range. Training raises it over the first part of the run (the
curriculum, `Curriculum`); the evaluation scores at 1.

Heights fade to 0 over the field's outer `FADE_M`, so a robot that drives far never meets a cliff
at the edge of the field (the robot's own floor plane continues there).

The scene is the robot's own MJCF file, included as it is, plus the height field (given by its
sample counts, no file: the samples are written into the compiled model every episode) and its
geom, which has collision bits 3 (it meets the tyres and the chassis, like the robot's floor) and
priority 1 (its friction, not the tyres', is the contact's).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: Side of the square height field (m).
SIDE_M = 16.0
#: Samples along a side (0.125 m apart).
SAMPLES = 129
#: MuJoCo's elevation scale: a sample of 1 stands this high (m).
MAX_HEIGHT_M = 2.0
#: Depth of the height field's base below its lowest point (MuJoCo's 4th size; m).
BASE_M = 0.2
#: Heights fade to 0 over this outer band (m).
FADE_M = 1.5
#: Range of the ground's sliding friction at roughness 1 (at 0: the highest).
FRICTION = (0.4, 1.0)
#: Name of the height field and of its geom in the scene.
NAME = "terrain"


def scene_xml(robot_file: str) -> str:
    """The training scene: the robot's file (named as the assets dict holds it) and the field."""
    half = SIDE_M / 2.0
    return f"""<mujoco model="terrain_training">
  <include file="{robot_file}"/>
  <asset>
    <hfield name="{NAME}" nrow="{SAMPLES}" ncol="{SAMPLES}" size="{half} {half} {MAX_HEIGHT_M} {BASE_M}"/>
  </asset>
  <worldbody>
    <geom name="{NAME}" type="hfield" hfield="{NAME}" contype="0" conaffinity="3" priority="1"
          friction="1.0 0.02 0.0001"/>
  </worldbody>
</mujoco>
"""


@dataclass(frozen=True)
class Ground:
    """One episode's ground: heights (m) on the `SAMPLES` x `SAMPLES` grid (row 0 at y = -SIDE/2,
    column 0 at x = -SIDE/2, as MuJoCo lays out a height field) and the sliding friction."""

    heights: np.ndarray
    friction: float

    def height_at(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Bilinear height (m) at world points (x, y); outside the field, 0."""
        x, y = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
        step = SIDE_M / (SAMPLES - 1)
        u = (x + SIDE_M / 2.0) / step
        v = (y + SIDE_M / 2.0) / step
        inside = (u >= 0) & (u <= SAMPLES - 1) & (v >= 0) & (v <= SAMPLES - 1)
        u, v = np.clip(u, 0, SAMPLES - 1 - 1e-9), np.clip(v, 0, SAMPLES - 1 - 1e-9)
        i, j = np.floor(v).astype(int), np.floor(u).astype(int)
        fv, fu = v - i, u - j
        h = self.heights
        z = (h[i, j] * (1 - fu) + h[i, j + 1] * fu) * (1 - fv) + (h[i + 1, j] * (1 - fu) + h[i + 1, j + 1] * fu) * fv
        return np.where(inside, z, 0.0)

    def max_slope(self) -> float:
        """The steepest slope between neighbouring samples (rad)."""
        step = SIDE_M / (SAMPLES - 1)
        gy, gx = np.gradient(self.heights, step)
        return float(np.arctan(np.hypot(gx, gy).max()))


def flat() -> Ground:
    """The flat floor."""
    return Ground(np.zeros((SAMPLES, SAMPLES)), FRICTION[1])


def generate(rng: np.random.Generator, roughness: float) -> Ground:
    """A random ground at `roughness` in [0, 1]: 2-4 hills or hollows (amplitude up to 0.8 m,
    widths 1.5-3.5 m), a ridge in a third of the episodes (up to 0.5 m, 1.2-2 m wide), and up to
    40 bumps (up to 0.1 m, 0.2-0.5 m wide); all heights times `roughness`, shifted so the lowest
    point is 0, faded to 0 at the edge; friction uniform between the range's top and
    top - roughness x (top - bottom)."""
    if not (math.isfinite(roughness) and 0.0 <= roughness <= 1.0):
        raise ValueError(f"roughness is {roughness}; it must be in [0, 1]")
    axis = np.linspace(-SIDE_M / 2.0, SIDE_M / 2.0, SAMPLES)
    x, y = np.meshgrid(axis, axis)  # rows: y, columns: x
    h = np.zeros_like(x)
    half = SIDE_M / 2.0 - FADE_M
    for _ in range(rng.integers(2, 5)):
        cx, cy = rng.uniform(-half, half, size=2)
        a = rng.uniform(0.2, 0.8) * rng.choice([-1.0, 1.0])
        s = rng.uniform(1.5, 3.5)
        h += a * np.exp(-((x - cx) ** 2 + (y - cy) ** 2) / (2 * s * s))
    if rng.uniform() < 1.0 / 3.0:
        th = rng.uniform(0, math.pi)
        off = rng.uniform(-3.0, 3.0)
        d = np.cos(th) * x + np.sin(th) * y - off
        s = rng.uniform(1.2, 2.0)
        h += rng.uniform(0.2, 0.5) * np.exp(-(d * d) / (2 * s * s))
    for _ in range(rng.integers(0, 41)):
        cx, cy = rng.uniform(-half, half, size=2)
        s = rng.uniform(0.2, 0.5)
        h += rng.uniform(0.03, 0.10) * np.exp(-((x - cx) ** 2 + (y - cy) ** 2) / (2 * s * s))
    h = (h - h.min()) * roughness
    edge = np.minimum(half + FADE_M - np.abs(x), half + FADE_M - np.abs(y))
    t = np.clip(edge / FADE_M, 0.0, 1.0)
    h *= t * t * (3 - 2 * t)
    h = np.clip(h, 0.0, MAX_HEIGHT_M)
    lo, hi = FRICTION
    friction = float(rng.uniform(hi - roughness * (hi - lo), hi))
    return Ground(h, friction)


@dataclass(frozen=True)
class Curriculum:
    """Roughness over training: 0 for the first `flat_fraction` of the steps, rising linearly to 1
    at `full_fraction`, 1 after."""

    flat_fraction: float = 0.05
    full_fraction: float = 0.5

    def roughness(self, step: int, total: int) -> float:
        """The roughness at `step` of `total`."""
        f = step / max(total, 1)
        if f <= self.flat_fraction:
            return 0.0
        return float(min(1.0, (f - self.flat_fraction) / (self.full_fraction - self.flat_fraction)))
