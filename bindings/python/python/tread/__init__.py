"""tread: kinodynamic motion planning for vehicles with learned goal-reaching controllers,
backed by MuJoCo.

Plan, propagate and record from Python with the same planner, propagators and files as the
``tread`` command line (this package is a thin layer over the Rust library)::

    import tread

    robot = tread.Robot.builtin("first-order")
    world = tread.World.city(seed=1, size=128)
    result = tread.plan(robot, world, start=(8, 8, 0), goal=(100, 100), expansion="rlc", time=1.0)
    print(result.cost, result.cost_over_lower_bound)
    result.states          # (n, state_dim) numpy array
    tread.record(result, "run.rrd")

Planning releases the GIL, and Ctrl-C stops a run: ``KeyboardInterrupt`` is raised with what
was found as its ``result`` attribute.
"""

import importlib.util as _importlib_util
import os as _os
import pathlib as _pathlib


def _find_onnxruntime() -> None:
    """Points tread at the ONNX Runtime of this interpreter's ``onnxruntime`` package (for the
    learned controllers), unless ``TREAD_ORT_DYLIB`` or ``ORT_DYLIB_PATH`` already says where it is.
    The package is located, not imported."""
    if _os.environ.get("TREAD_ORT_DYLIB") or _os.environ.get("ORT_DYLIB_PATH"):
        return
    spec = _importlib_util.find_spec("onnxruntime")
    if spec is None or not spec.submodule_search_locations:
        return
    for location in spec.submodule_search_locations:
        capi = _pathlib.Path(location) / "capi"
        libs = sorted(capi.glob("libonnxruntime.so*"))
        libs = [p for p in libs if "providers" not in p.name]
        if libs:
            _os.environ["TREAD_ORT_DYLIB"] = str(libs[-1])
            return


_find_onnxruntime()

from . import errors  # noqa: E402
from ._tread import (  # noqa: E402
    Field,
    Plan,
    Propagation,
    Result,
    Robot,
    Tree,
    World,
    __version__,
    check_dynobench,
    plan,
    planners,
    propagate,
    record,
)
from .errors import (  # noqa: E402
    ConfigError,
    Error,
    PolicyError,
    RobotError,
    SolutionFileError,
    WorldError,
)

__all__ = [
    "Robot",
    "World",
    "Field",
    "Plan",
    "Propagation",
    "Result",
    "Tree",
    "plan",
    "planners",
    "propagate",
    "record",
    "check_dynobench",
    "errors",
    "Error",
    "ConfigError",
    "RobotError",
    "WorldError",
    "PolicyError",
    "SolutionFileError",
    "__version__",
]
