"""Robot models: constants of one arm, loaded from the data files in armtwin/robots."""

from armtwin.model.loader import DEFAULT_ROBOT, builtin_robots, load_robot, parse_robot
from armtwin.model.robot import JOINT_NAMES, Geometry, Limits, RobotModel, Tool

__all__ = ["DEFAULT_ROBOT", "JOINT_NAMES", "Geometry", "Limits", "RobotModel", "Tool",
           "builtin_robots", "load_robot", "parse_robot"]
