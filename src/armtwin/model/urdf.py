"""URDF export of a RobotModel, loadable by pinocchio, ROS and MoveIt.

Frames and names follow FANUC's published URDF: base_link on the floor, joints J1..J6 (serial convention,
q3 = J3 + J2), links J1_link..J6_link, then flange, faceplate ("fanuc_flange" there), the WORLD frame
"wbase", and the TCP of a tool when one is given. The serial J3 limit is the range of q3 that the
pendant box and the coupled limits allow; a URDF cannot express the J2/J3 interference itself.
"""

from __future__ import annotations

from xml.sax.saxutils import quoteattr

import numpy as np

from armtwin.conventions import rotation_to_wpr, serial_rate_map
from armtwin.model.chain import R_FLANGE_FACEPLATE, flange_offset, serial_chain
from armtwin.model.robot import RobotModel, Tool


def serial_limits(model: RobotModel) -> tuple[np.ndarray, np.ndarray]:
    """Box limits (rad) of the serial joints q = D·J implied by the pendant box (interval arithmetic through
    D), narrowed by every coupled limit that bounds one serial joint (its coefficients are a row of D)."""
    lim = model.limits
    D = serial_rate_map()
    lower = np.minimum(D * lim.lower, D * lim.upper).sum(axis=1)
    upper = np.maximum(D * lim.lower, D * lim.upper).sum(axis=1)
    for c in lim.coupled:
        for i, row in enumerate(D):
            if np.array_equal(c.coefficients, row):
                lower[i], upper[i] = max(lower[i], c.lower), min(upper[i], c.upper)
    return lower, upper


def to_urdf(model: RobotModel, tool: Tool | None = None) -> str:
    """The URDF text of the model (with its inertials when it has them, and a TCP frame for `tool`)."""
    g = model.geometry
    lower, upper = serial_limits(model)
    inertials = {link.name: link for link in model.inertials}
    effort = model.drives.torque_limit
    out = ["<?xml version='1.0'?>", f"<robot name={quoteattr(model.name)}>"]
    out.append(_link("base_link", inertials.get("base")))
    parent = "base_link"
    for i, joint in enumerate(serial_chain(g)):
        child = f"{joint.name}_link"
        out.append(_link(child, inertials.get(joint.name)))
        out.append(
            f'  <joint name="{joint.name}" type="revolute">\n'
            f'    <origin xyz="{_xyz(joint.origin)}" rpy="0 0 0"/>\n'
            f'    <parent link="{parent}"/>\n    <child link="{child}"/>\n'
            f'    <axis xyz="{_xyz(joint.axis)}"/>\n'
            f'    <limit lower="{_num(lower[i])}" upper="{_num(upper[i])}" effort="{_num(effort[i])}" '
            f'velocity="{_num(model.limits.speed[i])}"/>\n  </joint>')
        parent = child
    out.append(_fixed("wbase", "base_link", np.array([0.0, 0.0, g.world_height]), np.eye(3)))
    out.append(_fixed("flange", "J6_link", flange_offset(g), np.eye(3)))
    out.append(_fixed("faceplate", "flange", np.zeros(3), R_FLANGE_FACEPLATE))
    if tool is not None:
        out.append(_fixed("tcp", "faceplate", tool.T_faceplate_tcp[:3, 3], tool.T_faceplate_tcp[:3, :3]))
    out.append("</robot>\n")
    return "\n".join(out)


def _num(x) -> str:
    """Shortest round-trip text of a float."""
    return repr(float(x))


def _xyz(v) -> str:
    return " ".join(_num(x) for x in v)


def _rpy(R: np.ndarray) -> str:
    """URDF rpy = (roll about x, pitch about y, yaw about z) with R = Rz·Ry·Rx: the same as WPR."""
    return _xyz(rotation_to_wpr(R))


def _link(name: str, inertial) -> str:
    if inertial is None:
        return f'  <link name="{name}"/>'
    I = inertial.inertia
    return (f'  <link name="{name}">\n    <inertial>\n'
            f'      <origin xyz="{_xyz(inertial.com)}" rpy="0 0 0"/>\n'
            f'      <mass value="{_num(inertial.mass)}"/>\n'
            f'      <inertia ixx="{_num(I[0, 0])}" ixy="{_num(I[0, 1])}" ixz="{_num(I[0, 2])}" '
            f'iyy="{_num(I[1, 1])}" iyz="{_num(I[1, 2])}" izz="{_num(I[2, 2])}"/>\n'
            f'    </inertial>\n  </link>')


def _fixed(child: str, parent: str, xyz, R) -> str:
    return (f'  <link name="{child}"/>\n  <joint name="{parent}-{child}" type="fixed">\n'
            f'    <origin xyz="{_xyz(xyz)}" rpy="{_rpy(R)}"/>\n'
            f'    <parent link="{parent}"/>\n    <child link="{child}"/>\n  </joint>')
