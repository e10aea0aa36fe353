"""Type stubs of tread's native module (re-exported by ``tread``).

Arrays are numpy arrays, fresh copies on every access. Grids are (height, width) with row ``iy``
at y = (iy + 0.5) × resolution (y up: draw them with ``origin="lower"``).
"""

from collections.abc import Sequence
from os import PathLike
from typing import Any, Literal, TypedDict

import numpy as np
import numpy.typing as npt

__version__: str

_Path = str | PathLike[str]
_Floats = Sequence[float] | npt.NDArray[np.floating[Any]]

class Robot:
    """A robot: a built-in one or an MJCF file (the MJCF defines bounds, step and footprint)."""

    @staticmethod
    def builtin(name: Literal["first-order", "second-order", "segway"] | str) -> Robot:
        """A built-in robot. Raises ``tread.ConfigError`` for another name."""
    @staticmethod
    def from_mjcf(path: _Path) -> Robot:
        """A robot from its MJCF file. Raises ``FileNotFoundError``, or ``tread.RobotError`` with
        MuJoCo's message for a file that does not load or lacks what tread needs."""
    @property
    def spec(self) -> str:
        """As a run configuration names it (a built-in name or the MJCF path)."""
    @property
    def name(self) -> str:
        """The MJCF model's name."""
    @property
    def system(self) -> str:
        """``diff_drive_first_order``, ``diff_drive_second_order``, or a MuJoCo robot's model name."""
    @property
    def model_sha256(self) -> str:
        """Hex SHA-256 of the MJCF file (policy cards and solution files pin it)."""
    @property
    def state_names(self) -> list[str]:
        """The names of a state's numbers."""
    @property
    def state_dim(self) -> int: ...
    @property
    def control_dim(self) -> int: ...
    @property
    def control_bounds(self) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """Lower and upper bounds of the controls."""
    @property
    def step_secs(self) -> float:
        """Seconds per planner step."""
    @property
    def footprint(self) -> npt.NDArray[np.float64]:
        """The footprint's outline in the robot's frame, (k, 2) metres."""
    @property
    def inscribed_radius_m(self) -> float: ...
    @property
    def bounding_radius_m(self) -> float: ...
    @property
    def max_speed_mps(self) -> float: ...
    @property
    def goal_radius_m(self) -> float:
        """The goal disc's radius (``tread:goal_radius``)."""
    @property
    def safety_margin_m(self) -> float:
        """Clearance kept from obstacles (``tread:safety_margin``, 0 by default)."""
    @property
    def hold_steps(self) -> tuple[int, int]:
        """Planner steps a random control is held, inclusive."""
    def rest_state(self, pose: _Floats) -> npt.NDArray[np.float64]:
        """The state of the robot at rest at ``pose`` (x, y, θ)."""
    def pose(self, state: _Floats) -> tuple[float, float, float]:
        """The workspace pose (x, y, θ) of a state."""

class World:
    """A world: a description, loaded when it is used."""

    @staticmethod
    def moving_ai(path: _Path, resolution: float = 1.0) -> World:
        """A Moving AI ``.map`` file at ``resolution`` metres per cell."""
    @staticmethod
    def city(seed: int = 1, size: int = 128, resolution: float = 1.0) -> World:
        """A generated city (a seeded street grid), ``size`` × ``size`` cells."""
    @staticmethod
    def costmap(path_or_name: _Path, resolution: float = 1.0) -> World:
        """A PGM/PNG cost map (black easy, white impassable) or a shipped one
        (``terrain_1``, ``terrain_2``, ``terrain_3``)."""
    @staticmethod
    def terrain(seed: int = 1, size: int = 128, resolution: float = 1.0) -> World:
        """A generated cost map."""
    @staticmethod
    def scene(name_or_path: str) -> World:
        """A MuJoCo scene (``corridor``, ``pillars``, ``gap``; the terrains ``ridge``, ``valley``,
        ``bumps``; or a scene MJCF file, whose ``<hfield>`` height fields are ground); it brings its
        robot, start and goal."""
    @staticmethod
    def dynobench(path: _Path) -> World:
        """A dynobench problem file (``envs/<model>/<name>.yaml``): its boxes (exact on the
        grid) and spheres, ``min``/``max`` bounding the robot's centre, and its robot (the file's
        ``type``), start and goal pose, reached to ``goal_tolerance`` (default 0.03)."""
    @staticmethod
    def passage(kind: Literal["door", "slot", "alley", "rooms"], width: float, seed: int = 1) -> World:
        """A generated narrow-passage problem, sized to the robot it is planned for: the opening
        ``width`` × the robot's drive-through width (in [1, 4]), the layout, start and goal drawn
        from ``seed``; ``tread.plan`` takes its own start and goal."""
    @staticmethod
    def parse(spec: str, resolution: float = 1.0) -> World:
        """A world as the command line writes it (``city:1:128``, ``passage:door:1.05``,
        ``scene:corridor``, a file)."""
    @property
    def label(self) -> str: ...
    @property
    def spec(self) -> dict[str, Any]:
        """The run configuration's ``world`` table."""
    @property
    def is_cost_map(self) -> bool: ...
    def robot(self) -> Robot | None:
        """A scene's robot; ``None`` for other worlds."""
    def resolution_m(self) -> float: ...
    def occupancy(self) -> npt.NDArray[np.bool_]:
        """(height, width), True where blocked."""
    def costs(self) -> npt.NDArray[np.float64] | None:
        """A cost map's c_tv in [0, 1], (height, width); ``None`` for other worlds."""
    def field(self, goal: _Floats, robot: Robot | None = None) -> Field:
        """The local-goal field toward ``goal`` (x, y) that a run of ``robot`` here uses."""

    def routes(
        self, start: _Floats, goal: _Floats, robot: Robot | None = None
    ) -> list[npt.NDArray[np.float64]]:
        """The routes from ``start`` to ``goal`` (x, y each) that the optimiser's route
        pursuits of a run of ``robot`` here follow: one (n, 2) array of corners per margin off
        the walls (0.5, 1 and 2 m beyond the robot's inscribed radius), the goal last; an empty
        list on a cost map. Raises ``tread.ConfigError`` for a start with no route."""

class Field:
    """A world's local-goal field toward a goal: h* and φ of every cell."""

    @property
    def h_star(self) -> npt.NDArray[np.float64]:
        """(height, width): distance to the goal along the field (m; cost-weighted on cost
        maps); inf where unreachable."""
    @property
    def phi(self) -> npt.NDArray[np.float64]:
        """(height, width, 2): the informed local goal (x, y) from each cell's centre; NaN where
        unreachable."""
    @property
    def medial_axis(self) -> npt.NDArray[np.bool_]:
        """(height, width); all False on cost maps."""
    @property
    def goal(self) -> tuple[float, float]: ...
    @property
    def resolution_m(self) -> float: ...
    def h(self, x: float, y: float) -> float: ...
    def local_goal(self, x: float, y: float) -> tuple[float, float] | None: ...
    def pursuit_goal(self, x: float, y: float, lookahead_m: float) -> tuple[float, float] | None:
        """The goal RLC's pursuit steers to, ``lookahead_m`` ahead (0 < it ≤ 1000): φ followed
        that far, on the medial axis in a narrow street; None where the goal is unreachable.
        Raises ``tread.ConfigError`` for a point that is not finite or a lookahead out of range."""

class Plan:
    """Controls, each held for a whole number of planner steps."""

    def __init__(self, controls: npt.ArrayLike, steps: npt.ArrayLike) -> None:
        """``controls`` (k, control_dim), ``steps`` (k,) whole numbers ≥ 1."""
    @staticmethod
    def from_durations(robot: Robot, controls: npt.ArrayLike, durations: npt.ArrayLike) -> Plan:
        """Durations in seconds, each a whole number of the robot's steps."""
    @property
    def controls(self) -> npt.NDArray[np.float64]:
        """(k, control_dim)."""
    @property
    def steps(self) -> npt.NDArray[np.uint32]:
        """(k,)."""
    @property
    def durations(self) -> npt.NDArray[np.float64] | None:
        """Seconds per segment, (k,); ``None`` when the step is unknown."""
    @property
    def step_secs(self) -> float | None: ...
    @property
    def total_steps(self) -> int: ...
    def __len__(self) -> int: ...

class Propagation:
    """A propagated plan."""

    @property
    def states(self) -> npt.NDArray[np.float64]:
        """(n, state_dim), the start first; up to the failing step when it failed."""
    @property
    def poses(self) -> npt.NDArray[np.float64]:
        """(n, 3): x, y, θ."""
    @property
    def times(self) -> npt.NDArray[np.float64]:
        """(n,) seconds."""
    @property
    def valid(self) -> bool: ...
    @property
    def reason(self) -> str | None:
        """Why it is invalid."""
    @property
    def cost(self) -> float | None:
        """Its cost in the world; ``None`` without a world."""

class Tree:
    """A search tree as arrays."""

    @property
    def states(self) -> npt.NDArray[np.float64]:
        """(n, state_dim)."""
    @property
    def poses(self) -> npt.NDArray[np.float64]:
        """(n, 3)."""
    @property
    def parents(self) -> npt.NDArray[np.int64]:
        """(n,); -1 for the root."""
    @property
    def costs(self) -> npt.NDArray[np.float64]:
        """Cost-to-come, (n,)."""
    @property
    def in_goal(self) -> npt.NDArray[np.bool_]: ...
    @property
    def edge_poses(self) -> npt.NDArray[np.float32]:
        """The poses along every edge, one after another, (p, 3)."""
    @property
    def edge_offsets(self) -> npt.NDArray[np.int64]:
        """(n + 1,): node i's edge is ``edge_poses[edge_offsets[i]:edge_offsets[i + 1]]``."""
    def edge_paths(self) -> list[npt.NDArray[np.float32]]:
        """The (x, y) polyline of every edge, (k, 2) each (for ``LineCollection``)."""
    def __len__(self) -> int: ...

class Result:
    """What a run gave: the solution (replayed and checked), the anytime trace and the tree."""

    @property
    def notes(self) -> list[str]:
        """What the set-up chose where the call left it open: random controls for a robot
        without a learned controller (``expansion`` defaults to ``"auto"``), the Blossom number
        a controller's card gave."""
    @property
    def solved(self) -> bool: ...
    @property
    def cost(self) -> float | None: ...
    @property
    def lower_bound(self) -> float: ...
    @property
    def cost_over_lower_bound(self) -> float | None: ...
    @property
    def dynamic_lower_bound(self) -> float:
        """The same shortest path travelled as fast as the robot's acceleration allows from the
        start (the second-order drive: 1.75 s more from rest); ``lower_bound`` otherwise."""
    @property
    def iterations(self) -> int: ...
    @property
    def nodes(self) -> int: ...
    @property
    def propagations(self) -> int: ...
    @property
    def stop(self) -> str:
        """Why the run stopped: ``iterations``, ``time``, ``first_solution``, ``cancelled``,
        ``memory`` (its ``max_memory_mib``), ``stalled``, ``no_limit`` or ``finished``."""
    @property
    def peak_held_bytes(self) -> int:
        """The most the planner held at once by its own count (its tree, node data, stores,
        neighbour index; bytes): what ``max_memory_mib`` is compared with."""
    @property
    def reclaimed(self) -> dict[str, int]:
        """What reclaiming the nodes that could not help did (``reclaim=``): ``reclaims``
        (passes that removed nodes) and ``nodes`` (removed, all told)."""
    @property
    def plan_secs(self) -> float: ...
    @property
    def iterations_per_sec(self) -> float: ...
    @property
    def preprocess_secs(self) -> float: ...
    @property
    def setup_secs(self) -> float: ...
    @property
    def first_solution_secs(self) -> float | None: ...
    @property
    def first_solution_iteration(self) -> int | None: ...
    @property
    def interrupted(self) -> bool:
        """Whether Ctrl-C stopped the run."""
    @property
    def plan(self) -> Plan | None: ...
    @property
    def states(self) -> npt.NDArray[np.float64] | None:
        """(n, state_dim): the replayed solution, the start first."""
    @property
    def poses(self) -> npt.NDArray[np.float64] | None:
        """(n, 3)."""
    @property
    def times(self) -> npt.NDArray[np.float64] | None:
        """(n,) seconds."""
    @property
    def state_names(self) -> list[str]: ...
    @property
    def trace(self) -> dict[str, npt.NDArray[Any]]:
        """``time_secs``, ``iteration``, ``best_cost`` (inf before the first solution), ``nodes``,
        ``optimised`` (bool: the optimiser made that improvement)."""
    @property
    def tree(self) -> Tree: ...
    @property
    def config(self) -> dict[str, Any]:
        """The run configuration (``tread.plan(config=...)`` takes it back)."""
    @property
    def robot(self) -> Robot: ...
    @property
    def world(self) -> World: ...
    @property
    def start(self) -> tuple[float, float, float]: ...
    @property
    def goal(self) -> tuple[float, float, float]:
        """x, y, radius."""
    @property
    def safety_margin_m(self) -> float: ...
    @property
    def collision_tolerance_m(self) -> float: ...
    def to_json(self) -> str:
        """The solution file (``tread plan --out FILE.json``). ``tread.ConfigError`` without a
        solution."""
    def write(self, path: _Path) -> None:
        """``.json`` (the solution file) or ``.csv`` (the states), written atomically."""
    def record(self, path: _Path) -> None:
        """The rerun recording (``.rrd``), as ``tread plan --record`` writes it."""
    def dynobench(self) -> dict[str, Any] | None:
        """On a dynobench problem: the solution in dynobench's format (``states``, ``actions``,
        ``cost``) with its feasibility by dynobench's rules (``feasible``, ``start_distance``,
        ``goal_distance``, ``max_jump``, ``max_collision``, ``x_bound_distance``,
        ``u_bound_distance``); ``None`` without a solution."""
    def write_dynobench(self, path: _Path) -> None:
        """The solution as dynobench's YAML, written atomically (``ValueError`` without one)."""

def check_dynobench(solution: _Path, problem: _Path, robot: str | None = None) -> dict[str, Any]:
    """Checks a dynobench solution file against its problem file by dynobench's rules (for the
    problem's robot, or ``robot``): the dict of ``Result.dynobench()``."""

def plan(
    robot: Robot | str | None = None,
    world: World | str | None = None,
    start: _Floats | None = None,
    goal: _Floats | None = None,
    *,
    config: dict[str, Any] | str | None = None,
    planner: Literal["dirt", "rrt", "sst", "greedy"] | None = None,
    expansion: Literal["auto", "rlc", "slc", "random"] | None = None,
    heuristic: Literal["field", "euclidean"] | None = None,
    time: float | None = None,
    iterations: int | None = None,
    first_solution: bool | None = None,
    max_memory_mib: float | None = None,
    reclaim: Literal["off", "at_bound", "always"] | None = None,
    seed: int | None = None,
    rlc_policy: _Path | None = None,
    slc_policy: _Path | None = None,
    policy_dirs: Sequence[_Path] | None = None,
    first_goal: Literal["pursued", "informed", "random"] | None = None,
    first: Literal["rlc", "slc", "random", "bang"] | None = None,
    later: Literal["rlc", "slc", "random", "bang"] | None = None,
    safety_margin: float | None = None,
    problem: int | None = None,
    problem_seed: int | None = None,
    threads: int | None = None,
    goal_tolerance: float | None = None,
    disc_goal: bool | None = None,
    optimise: bool | None = None,
    gates: bool | None = None,
    **tunables: bool | int | float | str,
) -> Result:
    """Plans on ``world`` for ``robot`` (default: the scene's or the dynobench problem's robot,
    else ``first-order``) from ``start`` (x, y, θ; at rest) to the goal disc around ``goal``
    (x, y), or to the goal pose ``goal`` (x, y, θ) within ``goal_tolerance`` in the robot's
    weighted distance (default dynobench's 0.03); without them, generated problem ``problem``
    (seed ``problem_seed``), or a scene's or a dynobench problem's own start and goal (on a
    scene, ``problem=0`` is its own and ``problem=N`` problem ``N - 1`` of the set generated on
    its grid, as experiments number them).
    ``disc_goal=True`` plans to the disc even where the goal is a pose. ``optimise``
    (default ``True``): every new best solution is shortened by the optimiser (the whole plan
    tightened into fewer steps, then shortcuts and, with a learned controller, pursuits that
    re-drive the rest of the solution along its path or along one of the world's routes
    (``World.routes``); by forward propagation, each kept only when valid and cheaper); ``False`` keeps the tree's
    solutions, as in the paper. ``gates`` (default ``True``): near a passage too narrow for the
    robot to turn in, a node's first Blossom gets one more edge, to the passage's next gate pose
    (on its axis, aligned, by Levenberg–Marquardt over forward propagation); ``False`` leaves
    the expansion as the paper's.

    Defaults, the same as ``tread plan``'s and a run configuration's: DIRT; ``expansion="auto"``,
    the learned controller (``rlc``: the shipped policy for built-in robots, else
    ``rlc_policy`` or one in ``policy_dirs``, default ``training/policies``; ``rlc_policy`` may
    also name a shipped card of the robot as ``"shipped:NAME"``, such as the Segway's
    ``"shipped:sac_terrain"``, trained on terrain) when the robot has
    one, random controls otherwise (``Result.notes`` says so); the Blossom number a card gives
    for that controller (its ``planner`` section), else 5; the later Blossom plans' controller
    the card names there (``later``: ``"bang"`` for ``unicycle1_v1``, a corner of the control
    bounds held long), else the RLC toward random local goals; the field heuristic, seed 1, and a
    budget of 5 s when neither ``time`` nor ``iterations`` is given (both: whichever comes
    first). ``threads``: the run's threads (default: every core; the trees are the same whatever
    the number): a portfolio's trees (``trees=``) run a thread each, taking turns when there are
    fewer, and the threads left over propagate a tree's rounds and a simulator's Blossoms.
    ``store_mib``: MiB DIRT's edges waiting at nodes may hold (default 4; beyond it the one of
    highest f = g + cost + h is dropped). ``give_up_after``: DIRT's selections in a row that add
    no edge after which a node gives up its dominance-informed region (default 8; 0: never).
    ``max_memory_mib``: the memory budget of what the planner holds, by its own count (default:
    1024, or half the machine's memory where that is less); at it the planner reclaims the nodes
    that cannot help, and the run stops with its best solution and ``Result.stop == "memory"``
    when that frees too little.
    ``reclaim``: when the planner gives back the nodes that can no longer lead to a cheaper
    solution (g + the admissible bound >= the best cost): ``"off"``, ``"at_bound"`` (the
    default: at the memory budget) or ``"always"`` (also whenever the tree has grown by half).

    Any other keyword argument is a tunable of the planner, read by the planner's own declaration
    (the same as ``tread plan --set NAME=VALUE`` and a run configuration's ``[planner]`` table; a
    tunable the planner does not declare is refused with ``tread.ConfigError``). Those not given
    keep their defaults. ``tread.planners()`` lists them; they are:

    - ``dirt``: dominance-informed region trees with Blossom expansion (the paper's planner;
      asymptotically optimal).
      - ``blossom`` (integer, default 5, in [1, 1024]): Edges propagated on a node's first
        expansion (the Blossom number; later ones propagate one). Unset: the learned
        controller's card's measured best, else 5.
      - ``prune`` (bool, default false): Drop an edge whose end lies inside the region of a node
        that dominates it (lower f).
      - ``store_mib`` (number, default 4, in [0, 1048576]): MiB the edges waiting at nodes for
        their later selections may hold, all told; beyond it the waiting edge of highest f = g +
        cost + h is dropped (its node propagates anew when next selected).
      - ``give_up_after`` (integer, default 8): Selections in a row that add no edge after which
        a node gives up its dominance-informed region (0: never), so that a dead end stops
        dominating its neighbourhood.
      - ``round`` (integer, default 1, in [1, 256]): Nodes selected and expanded together in a
        round: their Blossoms are proposed and propagated at once (on the propagation threads),
        then merged into the tree in order. The tree depends on it, never on the number of
        threads; 1 is the paper's DIRT, one node at a time. Unset in a run: 32 with the learned
        controller on an analytic drive toward a goal region, else 1.
      - ``round_start`` (integer, default 2000, in [0, 1000000000]): With a round above 1:
        iterations one node at a time before rounds begin, unless the first solution comes
        sooner. A round's nodes are chosen before any of them is added, so a greedy descent goes
        one node per round; one node at a time finds the first solution in a fraction of the
        iterations.
      - ``trees`` (integer, default 1, in [1, 256]): Trees grown at once, each by this planner
        and a thread each while threads last, sharing their best costs every 256 iterations (a
        portfolio); the cheapest tree's solution is the run's. The result depends on it, never
        on the threads. Unset in a run: 2 where round is 32 by default and the optimiser is off,
        else 1.
    - ``rrt``: kinodynamic RRT: the node nearest a random sample, one edge from the expansion (a
      baseline).
      - ``goal_bias`` (number, default 0.05, in [0, 1]): Chance that a sample is the goal's
        centre.
      - ``round`` (integer, default 1, in [1, 256]): Nodes selected and extended together in a
        round (their edges proposed and propagated at once on the threads, then added in order);
        the tree depends on it, not on the number of threads. 1: one at a time.
      - ``trees`` (integer, default 1, in [1, 256]): Trees grown at once, each by this planner
        and a thread each while threads last, sharing their best costs every 256 iterations (a
        portfolio); the cheapest tree's solution is the run's. The result depends on it, never
        on the threads. Unset in a run: 2 where round is 32 by default and the optimiser is off,
        else 1.
    - ``sst``: stable sparse RRT: the cheapest active node near a sample, one edge, one node per
      witness ball.
      - ``delta_bn`` (number or auto, default auto, in [0.001, 1000000]): Best-near selection
        radius δ_BN (m; auto: twice the world's cell size).
      - ``delta_s`` (number or auto, default auto, in [0.001, 1000000]): Witness radius δ_s (m;
        auto: the world's cell size).
      - ``round`` (integer, default 1, in [1, 256]): Nodes selected and extended together in a
        round (their edges proposed and propagated at once on the threads, then kept or not in
        order); the tree depends on it, not on the number of threads. 1: one at a time.
      - ``trees`` (integer, default 1, in [1, 256]): Trees grown at once, each by this planner
        and a thread each while threads last, sharing their best costs every 256 iterations (a
        portfolio); the cheapest tree's solution is the run's. The result depends on it, never
        on the threads. Unset in a run: 2 where round is 32 by default and the optimiser is off,
        else 1.
    - ``greedy``: greedy best-first search: the open node of lowest h, every valid edge of its
      Blossom, branch-and-bound after the first solution (not optimal).
      - ``blossom`` (integer, default 3, in [1, 1024]): Plans proposed at each expansion; every
        valid one is added.
      - ``trees`` (integer, default 1, in [1, 256]): Trees grown at once, each by this planner
        and a thread each while threads last, sharing their best costs every 256 iterations (a
        portfolio); the cheapest tree's solution is the run's. The result depends on it, never
        on the threads. Unset in a run: 2 where round is 32 by default and the optimiser is off,
        else 1.

    Or ``config``: a run configuration (``tread::RunConfig``) as a dict or TOML/JSON text, with
    no other argument.

    The GIL is released while planning. Ctrl-C stops the run and raises ``KeyboardInterrupt``
    whose ``result`` attribute holds what was found. Raises ``tread.ConfigError`` (bad values),
    ``FileNotFoundError``, ``tread.RobotError``, ``tread.WorldError`` (e.g. a start in
    collision), ``tread.PolicyError`` (e.g. a card for another robot), with the command line's
    messages.
    """

class PlannerParam(TypedDict):
    """A declared tunable of a planner."""

    name: str
    kind: Literal["integer", "number", "bool", "number or auto"]
    default: str
    range: str | None
    doc: str

class PlannerInfo(TypedDict):
    """A planner ``plan`` can run."""

    name: str
    summary: str
    params: list[PlannerParam]

def planners() -> list[PlannerInfo]:
    """The planners ``plan(planner=...)`` runs, each with its declared tunables (name, kind,
    default, range, doc), as ``tread plan --list-params`` lists them."""

def propagate(
    robot: Robot | str,
    plan: Plan,
    start: _Floats,
    world: World | None = None,
    safety_margin: float | None = None,
) -> Propagation:
    """Propagates ``plan`` from ``start`` (a pose x, y, θ with the robot at rest, or a whole
    state) with the propagator the planner uses; with a ``world``, checks the motion in it as the
    planner checks edges."""

def record(result: Result, path: _Path) -> None:
    """Writes ``result``'s rerun recording (``.rrd``), as ``tread plan --record`` does: with its
    layout (the plan in metres, the local-goal field, the best cost over the iterations, a
    scene's 3D view), so it opens the same way in every viewer."""
