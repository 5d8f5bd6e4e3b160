"""Forward kinematics: faceplate, TCP and every link frame, batch-first.

Inputs are pendant joints J (rad), shaped (N, 6) or (6,); outputs are transforms in the FANUC WORLD frame
(through the model's mount frame when it has one), shaped (N, 4, 4) or (4, 4).
"""

from __future__ import annotations

import numpy as np

from armtwin.conventions import pendant_to_serial
from armtwin.errors import InputError
from armtwin.model.chain import R_FLANGE_FACEPLATE, flange_offset, serial_chain
from armtwin.model.robot import RobotModel, Tool
from armtwin.spatial import cos_sin, transform, translation

LINK_FRAMES = ("base_link", "J1", "J2", "J3", "J4", "J5", "J6", "faceplate")


def as_joint_batch(J) -> tuple[np.ndarray, bool]:
    """(N, 6) float array of finite joints, and whether the input was a single vector."""
    J = np.asarray(J, dtype=float)
    single = J.ndim == 1
    J = np.atleast_2d(J)
    if J.ndim != 2 or J.shape[1] != 6:
        raise InputError(f"joints must be shaped (6,) or (N, 6), got {np.shape(J)}")
    if not np.all(np.isfinite(J)):
        raise InputError("joints contain NaN or infinity")
    return J, single


def faceplate(model: RobotModel, J: np.ndarray) -> np.ndarray:
    """Faceplate poses (N, 4, 4) in the robot's WORLD frame, closed form, for pendant joints (N, 6).

    With φ = q2 − q3 = −J3 the forearm orientation is Rz(J1)·Ry(−J3) and the wrist is Rx(−J4)·Ry(−J5)·Rx(−J6)
    (the URDF's axes); the wrist centre is Rz(J1)·(a1 + c2 sJ2 + c3 cJ3 − a2 sJ3, 0, c2 cJ2 + a2 cJ3 + c3 sJ3).
    """
    g = model.geometry
    c, s = cos_sin(J.T)
    c1, c2, c3, c4, c5, c6 = c
    s1, s2, s3, s4, s5, s6 = s
    # Wrist rotation W = Rx(-J4) Ry(-J5) Rx(-J6), row by row.
    w00, w01, w02 = c5, -s5 * -s6, -s5 * c6
    w10 = -s4 * -s5
    w11 = c4 * c6 - (-s4) * c5 * (-s6)
    w12 = -c4 * (-s6) - (-s4) * c5 * c6
    w20 = -c4 * -s5
    w21 = (-s4) * c6 + c4 * c5 * (-s6)
    w22 = -(-s4) * (-s6) + c4 * c5 * c6
    # Forearm rotation F = Rz(J1) Ry(-J3): columns (c1 c3, s1 c3, s3), (-s1, c1, 0), (-c1 s3, -s1 s3, c3).
    f_xx, f_xy, f_xz = c1 * c3, -s1, -c1 * s3
    f_yx, f_yy, f_yz = s1 * c3, c1, -s1 * s3
    f_zx, f_zz = s3, c3
    # Flange rotation = F W.
    r00 = f_xx * w00 + f_xy * w10 + f_xz * w20
    r01 = f_xx * w01 + f_xy * w11 + f_xz * w21
    r02 = f_xx * w02 + f_xy * w12 + f_xz * w22
    r10 = f_yx * w00 + f_yy * w10 + f_yz * w20
    r11 = f_yx * w01 + f_yy * w11 + f_yz * w21
    r12 = f_yx * w02 + f_yy * w12 + f_yz * w22
    r20 = f_zx * w00 + f_zz * w20
    r21 = f_zx * w01 + f_zz * w21
    r22 = f_zx * w02 + f_zz * w22
    radial = g.a1 + g.c2 * s2 + g.c3 * c3 - g.a2 * s3
    T = np.empty((J.shape[0], 4, 4))
    # Faceplate = flange · R_FLANGE_FACEPLATE: x_face = z_flange, y_face = -y_flange, z_face = x_flange.
    T[:, 0, 0], T[:, 1, 0], T[:, 2, 0] = r02, r12, r22
    T[:, 0, 1], T[:, 1, 1], T[:, 2, 1] = -r01, -r11, -r21
    T[:, 0, 2], T[:, 1, 2], T[:, 2, 2] = r00, r10, r20
    T[:, 0, 3] = c1 * radial + g.c4 * r00
    T[:, 1, 3] = s1 * radial + g.c4 * r10
    T[:, 2, 3] = g.c2 * c2 + g.a2 * c3 + g.c3 * s3 + g.c4 * r20
    T[:, 3, :3] = 0.0
    T[:, 3, 3] = 1.0
    return T


def fk(model: RobotModel, J, tool: Tool | None = None, T_tool: np.ndarray | None = None) -> np.ndarray:
    """TCP pose of pendant joints J: mount · faceplate(J) · tool; the faceplate when no tool is given.

    `tool` is one of the model's tools; `T_tool` an explicit TCP-in-faceplate transform (e.g. from UTOOL).
    """
    J, single = as_joint_batch(J)
    T = faceplate(model, J)
    if tool is not None:
        T = T @ tool.T_flange_tcp
    if T_tool is not None:
        T = T @ T_tool
    if not np.array_equal(model.T_mount, np.eye(4)):
        T = model.T_mount @ T
    return T[0] if single else T


def link_frames(model: RobotModel, J) -> np.ndarray:
    """Every link frame (N, 8, 4, 4) of LINK_FRAMES, by composing the URDF joint chain.

    This is an independent formulation of the faceplate pose (it walks serial joints q3 = J3 + J2).
    Frames are in the mount/WORLD frame: base_link lies world_height below WORLD.
    """
    J, single = as_joint_batch(J)
    q = pendant_to_serial(J)
    n = J.shape[0]
    g = model.geometry
    frames = np.empty((n, len(LINK_FRAMES), 4, 4))
    T = np.broadcast_to(model.T_mount @ translation([0.0, 0.0, -g.world_height]), (n, 4, 4)).copy()
    frames[:, 0] = T
    for i, joint in enumerate(serial_chain(g)):
        T = T @ translation(joint.origin) @ transform(axis_rotation(joint.axis, q[:, i]), np.zeros(3))
        frames[:, i + 1] = T
    frames[:, -1] = T @ transform(R_FLANGE_FACEPLATE, flange_offset(g))
    return frames[0] if single else frames


def axis_rotation(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rodrigues' formula R = I + sinθ [ω] + (1 − cosθ) [ω]² for a unit axis ω (Modern Robotics eq. 3.51)."""
    wx, wy, wz = axis
    K = np.array([[0.0, -wz, wy], [wz, 0.0, -wx], [-wy, wx, 0.0]])
    angle = np.asarray(angle, dtype=float)[..., None, None]
    return np.eye(3) + np.sin(angle) * K + (1.0 - np.cos(angle)) * (K @ K)
