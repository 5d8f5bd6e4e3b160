"""Write a RobotModel as a robot file (TOML) that `load_robot` reads back to the same model.

Units are the file's: lengths in m (tool centres of mass in mm), angles in degrees, as loader.py reads them.
"""

from __future__ import annotations

import json

import numpy as np

from armtwin.conventions import m_to_mm, pose_to_xyzwpr, rad_to_deg
from armtwin.model.loader import GEOMETRY_KEYS
from armtwin.model.robot import LinkInertial, RobotModel


def _number(x: float) -> str:
    """Shortest text that reads back to the same float (repr), TOML-valid."""
    value = float(x)
    return repr(value) if np.isfinite(value) else "nan"


def _vector(values) -> str:
    return "[" + ", ".join(_number(v) for v in np.ravel(values)) + "]"


def _string(text: str) -> str:
    return json.dumps(text, ensure_ascii=False)  # a JSON string is a valid TOML basic string


def _inertia6(inertia: np.ndarray) -> list[float]:
    """(ixx, iyy, izz, ixy, ixz, iyz) of a tensor."""
    return [inertia[0, 0], inertia[1, 1], inertia[2, 2], inertia[0, 1], inertia[0, 2], inertia[1, 2]]


def robot_to_toml(robot: RobotModel, comment: str = "") -> str:
    """The text of a robot file for `robot`; `comment` opens it as # lines."""
    lines = [f"# {line}" if line else "#" for line in comment.splitlines()]
    lines += ["[robot]", f"name = {_string(robot.name)}", f"title = {_string(robot.title)}"]
    if robot.payload_kg is not None:
        lines.append(f"payload_kg = {_number(robot.payload_kg)}")
    if robot.reach_m is not None:
        lines.append(f"reach_m = {_number(robot.reach_m)}")
    if robot.tcp_speed is not None:
        lines.append(f"tcp_speed_mm_s = {_number(m_to_mm(robot.tcp_speed))}")
    lines += ["", "[geometry]"]
    lines += [f"{key} = {_number(getattr(robot.geometry, attr))}" for key, attr in GEOMETRY_KEYS.items()]
    limits = robot.limits
    lines += ["", "[limits]", f"lower_deg = {_vector(rad_to_deg(limits.lower))}",
              f"upper_deg = {_vector(rad_to_deg(limits.upper))}", f"speed_deg_s = {_vector(rad_to_deg(limits.speed))}"]
    for c in limits.coupled:
        lines += ["", "[[limits.coupled]]", f"name = {_string(c.name)}", f"coefficients = {_vector(c.coefficients)}",
                  f"lower_deg = {_number(rad_to_deg(c.lower))}", f"upper_deg = {_number(rad_to_deg(c.upper))}"]
        if c.source:
            lines.append(f"source = {_string(c.source)}")
    d = robot.drives
    lines += ["", "[drives]", f"source = {_string(d.source)}", f"torque_limit_nm = {_vector(d.torque_limit)}",
              f"acceleration_deg_s2 = {_vector(rad_to_deg(d.acceleration))}", f"armature_kgm2 = {_vector(d.armature)}",
              f"coulomb_nm = {_vector(d.coulomb)}", f"viscous_nms_rad = {_vector(d.viscous)}",
              f"smoothing_velocity_deg_s = {_number(rad_to_deg(d.smoothing_velocity))}"]
    lines += ["", "[poses]"] + [f"{name} = {_vector(rad_to_deg(J))}" for name, J in robot.poses.items()]
    for name, tool in robot.tools.items():
        lines += ["", f"[tools.{name}]"]
        if tool.description:
            lines.append(f"description = {_string(tool.description)}")
        lines += [f"xyzwpr = {_vector(pose_to_xyzwpr(tool.T_faceplate_tcp))}", f"mass_kg = {_number(tool.mass)}",
                  f"com_mm = {_vector(m_to_mm(tool.com))}", f"inertia_kgm2 = {_vector(_inertia6(tool.inertia))}"]
    if robot.inertials:
        lines += ["", "[inertia]", "# link = [mass kg, com x y z (m), ixx iyy izz ixy ixz iyz (kg·m²)]"]
        lines += [f"{link.name} = {_vector(_inertial10(link))}" for link in robot.inertials]
    if robot.mounted:
        lines += ["", "[mount]", f"xyzwpr = {_vector(pose_to_xyzwpr(robot.T_mount))}"]
    return "\n".join(lines) + "\n"


def _inertial10(link: LinkInertial) -> list[float]:
    return [link.mass, *np.asarray(link.com, dtype=float), *_inertia6(np.asarray(link.inertia, dtype=float))]
