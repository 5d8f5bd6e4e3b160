"""Forward kinematics: faceplate, TCP and every link frame, batch-first.

Inputs are pendant joints J (rad), shaped (N, 6) or (6,); outputs are transforms in the FANUC WORLD frame
(through the model's mount frame when it has one), shaped (N, 4, 4) or (4, 4).
"""

from __future__ import annotations

import numpy as np

from armtwin.conventions import pendant_to_serial
from armtwin.errors import InputError
from armtwin.kinematics import kernels
from armtwin.kinematics.kernels import Constants, as_kernel_array
from armtwin.model.chain import R_FLANGE_FACEPLATE, flange_offset, serial_chain
from armtwin.model.robot import RobotModel, Tool
from armtwin.spatial import transform, translation

LINK_FRAMES = ("base_link", "J1", "J2", "J3", "J4", "J5", "J6", "faceplate")
#: The tool fk() passes to the kernel when none is given (unused there: with_tool is False).
_NO_TOOL = np.eye(4)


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
    `out`, an (N, 4, 4) array, receives the result instead of a new one. Compiled: kernels.faceplate_pose.
    """
    J = as_kernel_array(J)
    T = np.empty((J.shape[0], 4, 4)) if out is None else out
    flags = T.flags
    writeable = flags.c_contiguous and flags.aligned and flags.writeable
    if T.shape != (J.shape[0], 4, 4) or T.dtype != float or not writeable:
        raise InputError(f"out must be a writeable C-contiguous float array shaped ({J.shape[0]}, 4, 4), got {T.shape}")
    if not tcp_poses(Constants.of(model).array, J, _NO_TOOL, False, False, T):
        raise InputError("joints contain NaN or infinity")
    return T


def tcp_poses(const, J, T_tcp, with_tool, mounted, T) -> bool:
    """The batch FK kernel for N poses: on every numba thread for a large batch, streamed to memory when T
    outgrows the caches (kernels.tcp_poses_range). False when a joint is not finite."""
    n, threads = J.shape[0], kernels.threads_for(J.shape[0])
    if threads > 1:
        return kernels.tcp_poses_parallel(const, J, T_tcp, with_tool, mounted, T, kernels.stream_for(T), threads)
    return kernels.tcp_poses_range(const, J, T_tcp, with_tool, mounted, T, 0, n, kernels.stream_for(T))


def fk(model: RobotModel, J, tool: Tool | None = None, T_tool: np.ndarray | None = None) -> np.ndarray:
    """TCP pose of pendant joints J: mount · faceplate(J) · tool; the faceplate when no tool is given.

    `tool` is one of the model's tools; `T_tool` an explicit TCP-in-faceplate transform (e.g. from UTOOL).
    """
    J = as_kernel_array(J)
    with_tool = tool is not None or T_tool is not None
    const = Constants.of(model).array
    if J.shape == (6,) and not with_tool:
        T = np.empty((4, 4))
        if kernels.faceplate_one(const, J, model.mounted, T):
            return T
        raise InputError("joints contain NaN or infinity")
    if J.shape != (6,) and (J.ndim != 2 or J.shape[1] != 6):
        raise InputError(f"joints must be shaped (6,) or (N, 6), got {J.shape}")
    T_tcp = tool_transform(tool, T_tool) if with_tool else _NO_TOOL
    if J.ndim == 1:
        T = np.empty((4, 4))
        finite = kernels.tcp_pose(const, J, T_tcp, with_tool, model.mounted, T)
    else:
        T = np.empty((J.shape[0], 4, 4))
        finite = tcp_poses(const, J, T_tcp, with_tool, model.mounted, T)
    if not finite:
        raise InputError("joints contain NaN or infinity")
    return T


def tool_transform(tool: Tool | None, T_tool) -> np.ndarray:
    """The TCP in the faceplate frame: tool · T_tool, either of them absent."""
    T = np.eye(4) if tool is None else tool.T_faceplate_tcp
    if T_tool is not None:
        T_tool = np.asarray(T_tool, dtype=float)
        if T_tool.shape != (4, 4) or not np.isfinite(T_tool).all():
            raise InputError(f"a tool must be a finite 4x4 transform, got shape {T_tool.shape}")
        T = T @ T_tool
    return np.array(T, dtype=float)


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
