"""Every convention armtwin uses, in one place.

- Units: SI inside (m, rad). Millimetres and degrees only through the named conversions below.
- Joints: the public API speaks FANUC pendant joints J, where J3 is the forearm angle from horizontal.
  The serial (URDF) joints are q with q3 = J3 + J2; the thesis's DH angles are θ
  (thesis table 4.2; the mapping is checked against FANUC's URDF in tests/test_fk.py).
  The helpers here are the only code that knows about the J2/J3 coupling.
- Poses: FANUC WORLD frame, orientation as WPR with R = Rz(R)·Ry(P)·Rx(W) (fixed axes X, Y, Z).
"""

from __future__ import annotations

import numpy as np

from armtwin.spatial import rot_x, rot_y, rot_z, transform

MM_PER_M = 1000.0

#: Tolerance on cos(P) under which WPR is in gimbal lock (P = ±90°).
GIMBAL_EPS = 1e-12


def mm_to_m(value):
    """Millimetres to metres."""
    return np.asarray(value, dtype=float) / MM_PER_M


def m_to_mm(value):
    """Metres to millimetres."""
    return np.asarray(value, dtype=float) * MM_PER_M


def deg_to_rad(value):
    """Degrees to radians."""
    return np.deg2rad(np.asarray(value, dtype=float))


def rad_to_deg(value):
    """Radians to degrees."""
    return np.rad2deg(np.asarray(value, dtype=float))


#: The coupling, once: the serial joint q3 is the pendant J3 plus the pendant J2 (indices from 0).
_DRIVER, _COUPLED = 1, 2


def _shift(x, to: int, source: int, sign: float) -> np.ndarray:
    """A float copy of x (..., 6) with x[to] += sign·x[source]: every conversion below is one such shift."""
    out = x.astype(float) if isinstance(x, np.ndarray) else np.array(x, dtype=float)
    if out.ndim == 1:
        out[to] += sign * out[source]
    else:
        out[..., to] += sign * out[..., source]
    return out


def pendant_to_serial(J: np.ndarray) -> np.ndarray:
    """FANUC pendant joints J (..., 6) to serial URDF joints q: q3 = J3 + J2."""
    return _shift(J, _COUPLED, _DRIVER, 1.0)


def serial_to_pendant(q: np.ndarray) -> np.ndarray:
    """Serial URDF joints q (..., 6) to FANUC pendant joints J: J3 = q3 - q2."""
    return _shift(q, _COUPLED, _DRIVER, -1.0)


def serial_rate_map() -> np.ndarray:
    """∂q/∂J, the 6x6 matrix D with q̇ = D·J̇; its transpose maps serial torques to pendant ones."""
    D = np.eye(6)
    D[_COUPLED, _DRIVER] = 1.0
    return D


def serial_rate_map_inverse() -> np.ndarray:
    """D⁻¹ = ∂J/∂q: J̇ = D⁻¹·q̇; its transpose maps pendant torques to serial ones."""
    D_inv = np.eye(6)
    D_inv[_COUPLED, _DRIVER] = -1.0
    return D_inv


def torque_to_pendant(tau_q: np.ndarray) -> np.ndarray:
    """Serial joint torques (..., 6) to pendant ones, τ_J = Dᵀ·τ_q (virtual work): the J2 motor carries the
    serial J2 and J3 torques."""
    return _shift(tau_q, _DRIVER, _COUPLED, 1.0)


def torque_to_serial(tau_J: np.ndarray) -> np.ndarray:
    """Pendant joint torques (..., 6) to serial ones, τ_q = D⁻ᵀ·τ_J."""
    return _shift(tau_J, _DRIVER, _COUPLED, -1.0)


def matrix_to_pendant(A_q: np.ndarray) -> np.ndarray:
    """A serial joint-space matrix (..., 6, 6) such as M or C in pendant joints, Dᵀ·A·D."""
    A = np.array(A_q, dtype=float)
    A[..., :, _DRIVER] += A[..., :, _COUPLED]
    A[..., _DRIVER, :] += A[..., _COUPLED, :]
    return A


#: θ_DH = DH_SIGN * J + DH_OFFSET + (0, 0, J2, 0, 0, 0): the thesis's DH angles from pendant joints.
DH_SIGN = np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0])
DH_OFFSET = np.array([0.0, np.pi / 2, 0.0, 0.0, 0.0, 0.0])


def pendant_to_dh(J: np.ndarray) -> np.ndarray:
    """Pendant joints to the thesis's DH θ: (J1, π/2 − J2, J2 + J3, −J4, J5, −J6)."""
    q = pendant_to_serial(J)
    return DH_SIGN * q + DH_OFFSET


def dh_to_pendant(theta: np.ndarray) -> np.ndarray:
    """The thesis's DH θ back to pendant joints."""
    q = (np.asarray(theta, dtype=float) - DH_OFFSET) * DH_SIGN
    return serial_to_pendant(q)


def wpr_to_rotation(w, p, r) -> np.ndarray:
    """R = Rz(r)·Ry(p)·Rx(w), angles in rad (FANUC WPR)."""
    return rot_z(r) @ rot_y(p) @ rot_x(w)


def rotation_to_wpr(R: np.ndarray) -> np.ndarray:
    """FANUC (W, P, R) in rad from R (..., 3, 3); in gimbal lock (P = ±90°) R is 0 and W takes the rest."""
    R = np.asarray(R, dtype=float)
    cos_p = np.hypot(R[..., 0, 0], R[..., 1, 0])
    p = np.arctan2(-R[..., 2, 0], cos_p)
    locked = cos_p < GIMBAL_EPS
    w = np.where(locked, np.arctan2(-np.sign(R[..., 2, 0]) * R[..., 0, 1], R[..., 1, 1]),
                 np.arctan2(R[..., 2, 1], R[..., 2, 2]))
    r = np.where(locked, 0.0, np.arctan2(R[..., 1, 0], R[..., 0, 0]))
    return np.stack([_half_open(w), p, _half_open(r)], axis=-1)


def _half_open(angle):
    """Angles in (−π, π]: −π (as atan2 gives for −0.0) becomes π, as the pendant shows 180."""
    return np.where(angle <= -np.pi, angle + 2.0 * np.pi, angle)


def xyzwpr_to_pose(xyzwpr_mm_deg) -> np.ndarray:
    """FANUC X, Y, Z (mm), W, P, R (deg), shape (..., 6), to a transform in m and rad."""
    v = np.asarray(xyzwpr_mm_deg, dtype=float)
    if v.shape[-1] != 6:
        raise ValueError(f"an xyzwpr needs 6 values (X, Y, Z, W, P, R), got {v.shape[-1]}")
    w, p, r = (deg_to_rad(v[..., i]) for i in (3, 4, 5))
    return transform(wpr_to_rotation(w, p, r), mm_to_m(v[..., :3]))


def pose_to_xyzwpr(T: np.ndarray) -> np.ndarray:
    """A transform (..., 4, 4) in m to FANUC X, Y, Z (mm), W, P, R (deg)."""
    T = np.asarray(T, dtype=float)
    return np.concatenate([m_to_mm(T[..., :3, 3]), rad_to_deg(rotation_to_wpr(T[..., :3, :3]))], axis=-1)
