"""Parsing of pendant-style CLI input: degrees and millimetres in, SI out, with errors that name the value."""

from __future__ import annotations

import math
import re

import numpy as np

from armtwin.conventions import deg_to_rad, xyzwpr_to_pose
from armtwin.errors import InputError
from armtwin.model.robot import RobotModel, Tool


def numbers(values: list[str] | str, count: int, what: str, names: tuple[str, ...]) -> np.ndarray:
    """`count` finite numbers from CLI words, separated by spaces or commas."""
    words = values if isinstance(values, list) else [values]
    items = [item for word in words for item in re.split(r"[,\s]+", word.strip()) if item]
    if len(items) != count:
        raise InputError(f"{what} needs {count} numbers ({' '.join(names)}), got {len(items)}: {' '.join(items) or 'none'}")
    out = []
    for name, item in zip(names, items):
        try:
            value = float(item)
        except ValueError:
            raise InputError(f"{what}: {name} = {item!r} is not a number") from None
        if not math.isfinite(value):
            raise InputError(f"{what}: {name} = {item!r} is not finite")
        out.append(value)
    return np.array(out)


JOINTS = ("J1", "J2", "J3", "J4", "J5", "J6")
XYZWPR = ("X", "Y", "Z", "W", "P", "R")


def joints_deg(values, what: str = "joints") -> np.ndarray:
    """Pendant joints given in degrees, returned in rad."""
    return deg_to_rad(numbers(values, 6, f"{what} (deg)", JOINTS))


def pose_mm_deg(values, what: str = "pose") -> np.ndarray:
    """A WORLD pose given as X Y Z (mm) W P R (deg), returned as a 4x4 transform in m."""
    return xyzwpr_to_pose(numbers(values, 6, f"{what} (mm, deg)", XYZWPR))


def tool(model: RobotModel, text: str | None) -> Tool | None:
    """--tool: the name of one of the robot's tools, or x,y,z,w,p,r of the TCP in the faceplate frame."""
    if text is None:
        return None
    if text in model.tools:
        return model.tools[text]
    if not re.search(r"\d", text):
        known = ", ".join(sorted(model.tools)) or "none"
        raise InputError(f"--tool {text!r}: not a tool of {model.name} (known: {known}) nor x,y,z,w,p,r")
    return Tool("cli", pose_mm_deg(text, "--tool"))
