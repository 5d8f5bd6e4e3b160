"""FK against the published URDF joint chains, the thesis's DH model and eq. 4.11, and fixed anchors."""

import math
import re
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from armtwin.conventions import pendant_to_dh, pendant_to_serial, pose_to_xyzwpr
from armtwin.kinematics import LINK_FRAMES, fk, link_frames
from armtwin.kinematics.fk import axis_rotation
from armtwin.spatial import rot_x, rot_y, rot_z, transform

from conftest import random_joints, shared_path

XACRO = "{http://wiki.ros.org/xacro}"


def _value(text: str) -> float:
    """Evaluate one xacro number such as '.67', '${radians(-185)}' or '${-pi/2.0}'."""
    text = text.strip()
    m = re.fullmatch(r"\$\{(.*)\}", text)
    if m:
        return float(eval(m.group(1), {"__builtins__": {}}, {"pi": math.pi, "radians": math.radians}))
    return float(text)


def urdf_chain(filename: str, tip: str):
    """Joints from base_link to `tip` in a reference xacro: list of (xyz, rpy, axis or None)."""
    root = ET.parse(shared_path("reference", "urdf", filename)).getroot()
    joints = {}
    for joint in root.iter("joint"):
        child = joint.find("child").get("link").replace("${prefix}", "")
        parent = joint.find("parent").get("link").replace("${prefix}", "")
        origin = joint.find("origin")
        if origin is None:  # the macro's attachment joint, with an <xacro:insert_block> origin
            continue
        xyz = [_value(v) for v in origin.get("xyz").split()]
        rpy = [_value(v) for v in re.findall(r"\$\{[^}]*\}|\S+", origin.get("rpy"))]
        axis = joint.find("axis")
        joints[child] = (parent, np.array(xyz), np.array(rpy),
                         None if axis is None else np.array([float(v) for v in axis.get("xyz").split()]))
    chain, link = [], tip
    while link != "base_link":
        parent, xyz, rpy, axis = joints[link]
        chain.append((xyz, rpy, axis))
        link = parent
    return chain[::-1]


def chain_fk(chain, q: np.ndarray) -> np.ndarray:
    """Compose a URDF chain for serial joints q (N, 6) from base_link."""
    T = np.broadcast_to(np.eye(4), (len(q), 4, 4))
    i = 0
    for xyz, rpy, axis in chain:
        T = T @ transform(rot_z(rpy[2]) @ rot_y(rpy[1]) @ rot_x(rpy[0]), xyz)
        if axis is not None:
            T = T @ transform(axis_rotation(axis, q[:, i]), np.zeros(3))
            i += 1
    return T


@pytest.mark.parametrize("robot, filename, tip", [
    ("r2000ic_210f", "fanuc_r2000ic_210f_urdf_macro.xacro", "fanuc_flange"),
    ("r2000ic_210f", "rosi_r2000ic210f_macro.xacro", "tool0"),
    ("r2000ib_210f", "rosi_r2000ib210f_macro.xacro", "tool0"),
])
def test_fk_matches_the_published_urdf(request, robot, filename, tip, rng):
    model = request.getfixturevalue("ic" if robot == "r2000ic_210f" else "ib")
    J = rng.uniform(-2 * np.pi, 2 * np.pi, size=(2000, 6))
    T_urdf = chain_fk(urdf_chain(filename, tip), pendant_to_serial(J))
    T_urdf[:, 2, 3] -= 0.670  # base_link is on the floor, WORLD at the J2 height
    T = fk(model, J)
    assert np.abs(T[:, :3, 3] - T_urdf[:, :3, 3]).max() < 1e-9
    assert np.abs(T[:, :3, :3] - T_urdf[:, :3, :3]).max() < 1e-12


def test_zero_pose_faceplate(ic, ib):
    assert np.allclose(pose_to_xyzwpr(fk(ic, np.zeros(6))), [1807, 0, 1300, 180, -90, 0], atol=1e-9)
    assert pose_to_xyzwpr(fk(ib, np.zeros(6)))[0] == pytest.approx(1827.0)


@pytest.mark.parametrize("J, xyzwpr", [
    ([30, 20, -10, 45, -30, 60], [1899.497, 1008.902, 902.290, 122.084, 20.179, 108.132]),
    ([-90, -40, 30, -120, 90, -180], [-186.195, -670.766, 1565.256, 120.000, -30.000, -90.000]),
    ([120, 60, -60, 10, 110, -45], [-1137.070, 1899.297, -295.348, -27.494, -31.181, -0.340]),
])
def test_published_cross_check_poses(ic, J, xyzwpr):
    assert np.allclose(pose_to_xyzwpr(fk(ic, np.radians(J))), xyzwpr, atol=1e-3)


def test_tool_moves_the_tcp_along_the_faceplate_z(ic):
    J = np.radians([10, 20, 30, 40, 50, 60])
    T_face, T_tcp = fk(ic, J), fk(ic, J, ic.tool("gripper"))
    assert np.allclose(T_tcp[:3, 3], T_face[:3, 3] + 0.658 * T_face[:3, 2])


def test_link_frames_end_at_the_faceplate(ic, rng):
    J = random_joints(ic, 500, rng)
    frames = link_frames(ic, J)
    assert frames.shape == (500, len(LINK_FRAMES), 4, 4)
    assert np.abs(frames[:, -1] - fk(ic, J)).max() < 1e-12
    assert np.allclose(frames[:, 0, 2, 3], -0.670)
    assert np.allclose(frames[:, 5, :3, 3], frames[:, 6, :3, 3])  # J5 and J6 meet at the wrist centre


def dh(theta, d, a, alpha):
    """Standard DH link transform Rz(θ) Tz(d) Tx(a) Rx(α) (thesis eq. 4.3)."""
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    return np.array([[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st], [0, sa, ca, d], [0, 0, 0, 1]])


# Thesis table 4.2 (m): θ, d, a, α per link.
DH_TABLE = [(0.0, 0.312, np.pi / 2), (0.0, 1.075, 0.0), (0.0, 0.225, np.pi / 2),
            (1.280, 0.0, -np.pi / 2), (0.0, 0.0, np.pi / 2), (0.235, 0.0, 0.0)]


def test_ib_is_the_thesis_dh_model(ib, rng):
    """Table 4.2 with θ from the pendant joints gives the same faceplate frame as armtwin (DH frame 6 =
    FANUC faceplate)."""
    for J in random_joints(ib, 200, rng):
        T = np.eye(4)
        for theta, (d, a, alpha) in zip(pendant_to_dh(J), DH_TABLE):
            T = T @ dh(theta, d, a, alpha)
        assert np.abs(T - fk(ib, J)).max() < 1e-12


def eq_4_11(theta, a1=0.312, a2=1.075, a3=0.225, d4=1.280, d6=0.235):
    """The thesis's closed-form FK, eq. 4.11 (a, p columns). The extraction garbled two signs; here
    p_y ends in −d6 c1 s4 s5 and a_y in −c1 s4 s5, as the matrix product of eq. 4.10 gives."""
    c1, c2, c4, c5 = np.cos(theta[[0, 1, 3, 4]])
    s1, s2, s4, s5 = np.sin(theta[[0, 1, 3, 4]])
    c23, s23 = np.cos(theta[1] + theta[2]), np.sin(theta[1] + theta[2])
    reach = a1 + a2 * c2 + a3 * c23 + d4 * s23 + d6 * (c23 * c4 * s5 + s23 * c5)
    a_vec = [c1 * (c23 * c4 * s5 + s23 * c5) + s1 * s4 * s5,
             s1 * (c23 * c4 * s5 + s23 * c5) - c1 * s4 * s5,
             s23 * c4 * s5 - c23 * c5]
    p_vec = [c1 * reach + d6 * s1 * s4 * s5, s1 * reach - d6 * c1 * s4 * s5,
             a2 * s2 + a3 * s23 - d4 * c23 + d6 * (s23 * c4 * s5 - c23 * c5)]
    return np.array(a_vec), np.array(p_vec)


def test_ib_reproduces_thesis_eq_4_11(ib, rng):
    for J in random_joints(ib, 200, rng):
        a_vec, p_vec = eq_4_11(pendant_to_dh(J))
        T = fk(ib, J)
        assert np.allclose(T[:3, 2], a_vec, atol=1e-12)
        assert np.allclose(T[:3, 3], p_vec, atol=1e-12)


def test_batch_and_single_agree(ic, rng):
    J = random_joints(ic, 10, rng)
    assert np.array_equal(np.stack([fk(ic, j) for j in J]), fk(ic, J))


def test_mount_and_tools_compose_in_order(ic, rng):
    """fk = mount · faceplate · tool · T_tool, batch and single, and ik() inverts it."""
    import dataclasses

    from armtwin.kinematics import faceplate, ik
    from armtwin.model.robot import Tool

    T_mount = transform(rot_z(0.3) @ rot_x(0.1), [0.5, -0.2, 0.8])
    mounted = dataclasses.replace(ic, T_mount=T_mount)
    tool = Tool("probe", transform(rot_y(0.2), [0.01, 0.02, 0.3]))
    T_tool = transform(rot_x(-0.4), [0.0, 0.05, 0.1])
    J = random_joints(ic, 500, rng)
    expected = T_mount @ faceplate(ic, J) @ tool.T_faceplate_tcp @ T_tool
    assert np.abs(fk(mounted, J, tool, T_tool) - expected).max() < 1e-12
    assert np.abs(fk(mounted, J[7], tool, T_tool) - expected[7]).max() < 1e-12
    assert np.abs(fk(mounted, J) - T_mount @ faceplate(ic, J)).max() < 1e-12
    assert np.abs(fk(ic, J, T_tool=T_tool) - faceplate(ic, J) @ T_tool).max() < 1e-12
    j = J[ic.limits.within(J)][0]
    sols = ik(mounted, expected[np.flatnonzero(ic.limits.within(J))[0]], tool, T_tool, near=j)
    assert np.abs(sols.best.joints - j).max() < 1e-7
