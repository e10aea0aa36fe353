"""Close the training loop in Python: plan with the policy card just written, on a few generated
problems, through the `tread` package (the same planner as `tread plan`), and report success and
cost over the lower bound. Needs only `tread` (installed into the venv by `scripts/bootstrap`),
not torch.

    from tread_training.plan_check import plan_with_card
    print(plan_with_card("training/policies/diff_drive_first_order/sac.card.json").summary())

or `python -m tread_training plan --card CARD`.
"""

from __future__ import annotations

import json
import statistics
from dataclasses import dataclass, field
from pathlib import Path

from .robots import REPO_ROOT

# the expansion a card's algorithm plays in DIRT, and the argument that takes the card
EXPANSIONS = {"sac+her": ("rlc", "rlc_policy"), "td3+her": ("rlc", "rlc_policy"), "dqn+her": ("rlc", "rlc_policy"), "slc": ("slc", "slc_policy")}


@dataclass
class ProblemRow:
    """One planned problem."""

    problem: int
    solved: bool
    cost_over_lower_bound: float | None
    first_solution_secs: float | None
    iterations: int


@dataclass
class PlanCheck:
    """What planning with a card gave."""

    card: str
    robot: str
    world: str
    expansion: str
    time_secs: float | None
    rows: list[ProblemRow] = field(default_factory=list)
    #: The iteration budget per problem instead of `time_secs`, when one was given.
    iterations: int | None = None

    @property
    def success_rate(self) -> float:
        return sum(r.solved for r in self.rows) / max(len(self.rows), 1)

    @property
    def median_cost_over_lower_bound(self) -> float | None:
        costs = [r.cost_over_lower_bound for r in self.rows if r.cost_over_lower_bound is not None]
        return statistics.median(costs) if costs else None

    def budget(self) -> str:
        """The budget per problem, as the summary says it."""
        return f"{self.iterations} iterations" if self.iterations is not None else f"{self.time_secs:g} s"

    def summary(self) -> str:
        med = self.median_cost_over_lower_bound
        lines = [
            f"DIRT + {self.expansion.upper()} with {self.card} for {self.robot} on {self.world}, {self.budget()} each:",
            f"  solved {sum(r.solved for r in self.rows)}/{len(self.rows)}"
            + (f", median cost {med:.2f} x the lower bound" if med is not None else ""),
        ]
        for r in self.rows:
            cost = f"{r.cost_over_lower_bound:.2f} x LB" if r.cost_over_lower_bound is not None else "not solved"
            first = f", first after {r.first_solution_secs:.3f} s" if r.first_solution_secs is not None else ""
            lines.append(f"  problem {r.problem}: {cost}{first} ({r.iterations} iterations)")
        return "\n".join(lines)


def card_robot(card_path: Path) -> Path:
    """The MJCF file a card was trained on (its `robot.model`, relative to the repository)."""
    card = json.loads(Path(card_path).read_text())
    model = Path(card["robot"]["model"])
    return model if model.is_absolute() else REPO_ROOT / model


def plan_with_card(
    card_path: str | Path,
    *,
    world: str = "city:1",
    resolution: float = 1.0,
    problems: int = 5,
    time: float = 1.0,
    seed: int = 1,
    iterations: int | None = None,
) -> PlanCheck:
    """Plans with DIRT and the card's controller (RLC for SAC/TD3/DQN cards, SLC for SLC cards)
    for the card's robot on generated problems 0..`problems` of `world` (a world string as the
    command line takes it), `time` seconds each, or `iterations` each when given (the same tree
    on any machine, however loaded). Raises `tread.PolicyError` for a card that does not fit its
    robot."""
    import tread

    card_path = Path(card_path)
    card = json.loads(card_path.read_text())
    expansion, arg = EXPANSIONS.get(card.get("algorithm", ""), ("rlc", "rlc_policy"))
    robot = tread.Robot.from_mjcf(card_robot(card_path))
    w = tread.World.parse(world, resolution)
    budget = {"iterations": iterations} if iterations is not None else {"time": time}
    secs = None if iterations is not None else time
    check = PlanCheck(card=str(card_path), robot=robot.name, world=w.label, expansion=expansion, time_secs=secs, iterations=iterations)
    from .progress import Progress

    with Progress(f"planning with {card_path.name} on {w.label}", problems, "problems") as progress:
        for i in range(problems):
            r = tread.plan(robot, w, expansion=expansion, seed=seed, problem=i, **budget, **{arg: card_path})
            check.rows.append(ProblemRow(i, r.solved, r.cost_over_lower_bound, r.first_solution_secs, r.iterations))
            progress.update(i + 1)
            progress.note(solved=f"{sum(row.solved for row in check.rows)}/{i + 1}")
    return check
