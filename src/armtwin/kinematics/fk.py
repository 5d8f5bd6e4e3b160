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

#: Batch FK works on chunks of this many poses, which keep the temporaries in cache.
CHUNK = 2048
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


def faceplate(model: RobotModel, J: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """Faceplate poses (N, 4, 4) in the robot's WORLD frame, closed form, for pendant joints (N, 6).

    With φ = q2 − q3 = −J3 the forearm orientation is Rz(J1)·Ry(−J3) and the wrist is Rx(−J4)·Ry(−J5)·Rx(−J6)
    (the URDF's axes); the wrist centre is Rz(J1)·(a1 + c2 sJ2 + c3 cJ3 − a2 sJ3, 0, c2 cJ2 + a2 cJ3 + c3 sJ3).
    `out`, an (N, 4, 4) array, receives the result instead of a new one.
    """
    T = np.empty((J.shape[0], 4, 4)) if out is None else out
    for lo in range(0, J.shape[0], CHUNK):
        _faceplate_chunk(model.geometry, J[lo:lo + CHUNK], T[lo:lo + CHUNK])
    return T


def _faceplate_chunk(g, J: np.ndarray, T: np.ndarray) -> None:
    """faceplate() on one cache-sized chunk, written into T.

    The flattened transforms are built row by row in a contiguous (16, n) buffer and transposed into T in
    one copy, which is cheaper than sixteen strided writes.
    """
    c, s = cos_sin(np.ascontiguousarray(J.T))
    c1, c2, c3, c4, c5, c6 = c
    s1, s2, s3, s4, s5, s6 = s
    # Columns of the wrist W = Rx(-J4) Ry(-J5) Rx(-J6) in faceplate order (faceplate = flange ·
    # R_FLANGE_FACEPLATE: x_face = z_flange, y_face = -y_flange, z_face = x_flange).
    c5c6, c5s6, ns5 = c5 * c6, c5 * s6, -s5
    columns = ((ns5 * c6, c4 * s6 + s4 * c5c6, c4 * c5c6 - s4 * s6),
               (ns5 * s6, s4 * c5s6 - c4 * c6, s4 * c6 + c4 * c5s6),
               (c5, s4 * s5, c4 * s5))
    # Rotate each by the forearm Rz(J1) Ry(-J3): with v = cJ3 w0 - sJ3 w2 the rows are
    # c1 v - s1 w1, s1 v + c1 w1 and sJ3 w0 + cJ3 w2.
    rows = np.empty((16, J.shape[0]))
    for k, (w0, w1, w2) in enumerate(columns):
        v = c3 * w0 - s3 * w2
        np.subtract(c1 * v, s1 * w1, out=rows[k])
        np.add(s1 * v, c1 * w1, out=rows[4 + k])
        np.add(s3 * w0, c3 * w2, out=rows[8 + k])
    radial = g.a1 + g.c2 * s2 + g.c3 * c3 - g.a2 * s3
    np.add(c1 * radial, g.c4 * rows[2], out=rows[3])
    np.add(s1 * radial, g.c4 * rows[6], out=rows[7])
    np.add(g.c2 * c2 + g.a2 * c3 + g.c3 * s3, g.c4 * rows[10], out=rows[11])
    rows[12:15] = 0.0
    rows[15] = 1.0
    T.reshape(-1, 16)[:] = rows.T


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
