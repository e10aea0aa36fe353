"""tread's exceptions. Each is also a standard one (``ValueError``), so code that catches those
keeps working; a missing file raises the built-in ``FileNotFoundError``. Messages are the ones the
command line prints: the problem first, then a ``because:`` line per cause."""


class Error(Exception):
    """Any error tread reports (besides ``FileNotFoundError`` and ``OSError``)."""


class ConfigError(Error, ValueError):
    """A configuration value is out of range, or a combination makes no sense. The message names
    the field, the value and the limit."""


class RobotError(Error, ValueError):
    """A robot's MJCF cannot be loaded or used (MuJoCo's message, or what tread needs of it)."""


class WorldError(Error, ValueError):
    """A world cannot be loaded, or the query does not fit it (a start in collision, a goal no
    pose reaches)."""


class PolicyError(Error, ValueError):
    """A policy card cannot be loaded, does not match its ONNX file, or is for another robot;
    or ONNX Runtime cannot be found."""


class SolutionFileError(Error, ValueError):
    """A solution file is malformed or belongs to another robot or world."""


__all__ = ["Error", "ConfigError", "RobotError", "WorldError", "PolicyError", "SolutionFileError"]
