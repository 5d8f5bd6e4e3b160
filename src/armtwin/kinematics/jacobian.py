"""Geometric Jacobian, manipulability, singularity measures and the velocity and static-force maps.

The Jacobian maps pendant joint rates J̇ (rad/s) to the TCP twist (v, ω): v is the velocity of the TCP point
(m/s), ω the angular velocity (rad/s), both in WORLD ("world") or in the TCP frame ("tool"). Because the
columns are for pendant joints, Jᵀ W gives the torques conjugate to the pendant joints: the J3 torque is
the one about the forearm's own axis drive, as FANUC's J3 motor acts through its parallel link.
"""

from __future__ import annotations

import numpy as np

from armtwin.conventions import pendant_to_serial, serial_rate_map
from armtwin.errors import InputError
from armtwin.kinematics.config import wrist_radial
from armtwin.kinematics._xp import VECTOR
from armtwin.kinematics.fk import as_joint_batch, link_frames
from armtwin.model.chain import JOINT_AXES
from armtwin.model.robot import RobotModel, Tool


def jacobian(model: RobotModel, J, tool: Tool | None = None, frame: str = "world") -> np.ndarray:
    """Geometric Jacobian (N, 6, 6) or (6, 6) of the TCP: column i = [zᵢ × (p − pᵢ); zᵢ] over serial
    joint axes zᵢ at pᵢ (Modern Robotics §5.1.1, space form at the TCP), then × ∂q/∂J for pendant joints."""
    if frame not in ("world", "tool"):
        raise InputError(f"frame must be 'world' or 'tool', got {frame!r}")
    Jb, single = as_joint_batch(J)
    frames = link_frames(model, Jb)
    T_tcp = frames[:, -1] if tool is None else frames[:, -1] @ tool.T_faceplate_tcp
    joint_frames = frames[:, 1:7]
    axes = np.einsum("nkij,kj->nki", joint_frames[..., :3, :3], JOINT_AXES)
    lever = T_tcp[:, None, :3, 3] - joint_frames[..., :3, 3]
    serial = np.concatenate([np.cross(axes, lever), axes], axis=-1).transpose(0, 2, 1)
    jac = serial @ serial_rate_map()
    if frame == "tool":
        Rt = np.swapaxes(T_tcp[:, :3, :3], -1, -2)
        jac = np.concatenate([Rt @ jac[:, :3], Rt @ jac[:, 3:]], axis=1)
    return jac[0] if single else jac


def manipulability(jac: np.ndarray) -> np.ndarray:
    """Yoshikawa's measure w = √det(J Jᵀ) = Π σᵢ; zero at a singularity."""
    return np.prod(np.linalg.svd(jac, compute_uv=False), axis=-1)


def inverse_condition(jac: np.ndarray, length: float = 1.0) -> np.ndarray:
    """σ_min / σ_max of the Jacobian with its angular rows scaled by `length` (m) so that both halves
    share units; 1 is isotropic, 0 singular."""
    scaled = np.concatenate([jac[..., :3, :], length * jac[..., 3:, :]], axis=-2)
    s = np.linalg.svd(scaled, compute_uv=False)
    return s[..., -1] / s[..., 0]


def singularity_distances(model: RobotModel, J) -> dict[str, np.ndarray]:
    """How far the arm is from each of its three singularities:
    wrist |sin J5| (J4 and J6 align), elbow |cos(q3 + β)| (forearm stretched or folded), and
    shoulder: the wrist centre's distance (m) from the J1 axis."""
    Jb, single = as_joint_batch(J)
    g = model.geometry
    out = {
        "wrist": np.abs(np.sin(Jb[:, 4])),
        "elbow": np.abs(np.cos(pendant_to_serial(Jb)[:, 2] + g.elbow_angle)),
        "shoulder_m": np.abs(wrist_radial(VECTOR, g, Jb[:, 1], Jb[:, 2])),
    }
    return {k: v[0] for k, v in out.items()} if single else out


def tcp_twist(model: RobotModel, J, J_dot, tool: Tool | None = None, frame: str = "world") -> np.ndarray:
    """TCP twist (v, ω) = J(J) J̇."""
    return np.einsum("...ij,...j->...i", jacobian(model, J, tool, frame), np.asarray(J_dot, dtype=float))


def static_torques(model: RobotModel, J, wrench, tool: Tool | None = None, frame: str = "world") -> np.ndarray:
    """Joint torques τ = Jᵀ W that hold the wrench W = (f, m) applied at the TCP (virtual work)."""
    return np.einsum("...ji,...j->...i", jacobian(model, J, tool, frame), np.asarray(wrench, dtype=float))
