"""The constraints of armtwin's time-optimal motion as rows a·u + b·x ≤ c at the grid points (the equations
are in topp.py), evaluated for all grid points in one compiled call: joint accelerations, motor torques, the
charge's acceleration as a polygon, and, as bounds on x = ṡ², the joint speeds and the TCP speed.

The rigid-body terms come from the compiled RNEA and TCP kinematics of dynamics/compiled.py (its
CompiledModel and Buffers, as pinocchio's Model and Data), on the serial joints q = D·J; torques return to the
pendant joints as τ_J = Dᵀ·τ_q (D = conventions.serial_rate_map).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from armtwin.dynamics import DynamicsModel
from armtwin.dynamics.calls import matvec6, matvec6_transposed
from armtwin.dynamics.compiled import Buffers, CompiledModel, kinematics, rnea, tcp_state
from armtwin.errors import Infeasible, InputError
from armtwin.jit import njit

#: Sides of the polygon that stands for the disc |a_TCP| ≤ A (see PathBounds.of).
PAYLOAD_SIDES = 32
#: Where no joint moves along the path (J' = 0) and no TCP speed bounds it, x = ṡ² is bounded by this.
X_MAX = 1e16


class PathBounds(NamedTuple):
    """The bounds along the path, margins applied: joint speeds, accelerations, the motors' rigid-body torque,
    the TCP speed (inf: none), the charge's acceleration (inf: none) and its polygon: unit directions at angles
    θ_k in the plane a_TCP can lie in at a grid point, d_k·a_TCP ≤ payload_side_m_s2 (no directions: no limit)."""

    speed_rad_s: np.ndarray
    accel_rad_s2: np.ndarray
    torque_Nm: np.ndarray
    tcp_speed_m_s: float
    payload_accel_m_s2: float
    payload_side_m_s2: float
    side_cos: np.ndarray
    side_sin: np.ndarray

    @classmethod
    def of(cls, dyn: DynamicsModel, speed, accel, torque_scale: float, tcp_speed: float | None = None,
           payload_accel: float | None = None, margin: float = 1.0, sides: int = PAYLOAD_SIDES) -> "PathBounds":
        """Every bound times `margin`. The motors' limits are lowered by the friction at full speed,
        |τ| ≤ torque_scale·(τ_max − F_c − F_v·v_max) (the friction is not quadratic in ṡ). |a_TCP| ≤ A becomes the
        polygon d_k·a ≤ A·cos(π/k) over k directions evenly spread in the plane: never above A, and within
        1 − cos(π/k) (0.5 % for k = 32) of it."""
        drives = dyn.drives
        torque = torque_scale * (drives.torque_limit - drives.coulomb - drives.viscous * dyn.robot.limits.speed)
        if np.any(torque <= 0):
            raise Infeasible("friction at full speed uses up a motor's whole torque: no torque left to move")
        if tcp_speed is not None and not (np.isfinite(tcp_speed) and tcp_speed > 0):
            raise InputError(f"the TCP speed limit must be positive (m/s), got {tcp_speed}")
        if payload_accel is not None and not (np.isfinite(payload_accel) and payload_accel > 0):
            raise InputError(f"the payload acceleration limit must be positive (m/s²), got {payload_accel}")
        angles = 2.0 * np.pi * np.arange(sides if payload_accel is not None else 0) / sides
        limit = math.inf if payload_accel is None else margin * float(payload_accel)
        return cls(margin * np.asarray(speed, dtype=float), margin * np.asarray(accel, dtype=float), margin * torque,
                   math.inf if tcp_speed is None else margin * float(tcp_speed), limit,
                   limit * math.cos(math.pi / sides), np.cos(angles), np.sin(angles))


class GridTerms(NamedTuple):
    """The dynamics along the path at every grid point (N + 1, ·): the pendant torques τ = tau_a·u + tau_b·x + G
    (N·m) and the TCP's linear acceleration a_TCP = p_a·u + p_b·x (m/s²; |p_a| is also the TCP speed per ṡ)."""

    tau_a: np.ndarray
    tau_b: np.ndarray
    G: np.ndarray
    p_a: np.ndarray
    p_b: np.ndarray


class Rows(NamedTuple):
    """The constraints at every grid point: a·u + b·x ≤ c, (N + 1, R) each, and 0 ≤ x ≤ x_max (N + 1,)."""

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    x_max: np.ndarray


class Loads(NamedTuple):
    """At given states (J, J̇, J̈), (N, ·): gravity torques G and the moving part τ − G (N·m, pendant joints),
    the TCP's linear acceleration (m/s²) and velocity (m/s)."""

    G_Nm: np.ndarray
    tau_moving_Nm: np.ndarray
    tcp_accel_m_s2: np.ndarray
    tcp_velocity_m_s: np.ndarray


def grid_terms(arm: CompiledModel, buf: Buffers, J: np.ndarray, J_s: np.ndarray, J_ss: np.ndarray) -> GridTerms:
    """GridTerms along J(s) at the grid, from J, J' = dJ/ds and J'' (N + 1, 6):
    tau_a = M·J' = RNEA(J, 0, J') − G, tau_b = RNEA(J, J', J'') − G, p_a = J_v·J', p_b = J_v·J'' + J̇_v·J'."""
    n = len(J)
    out = GridTerms(np.empty((n, 6)), np.empty((n, 6)), np.empty((n, 6)), np.empty((n, 3)), np.empty((n, 3)))
    _grid_terms(arm, buf, J, J_s, J_ss, out)
    return out


def loads(arm: CompiledModel, buf: Buffers, J: np.ndarray, J_dot: np.ndarray, J_ddot: np.ndarray) -> Loads:
    """Loads at the states (N, 6) each: G, RNEA(J, J̇, J̈) − G, J_v·J̈ + J̇_v·J̇ and J_v·J̇."""
    n = len(J)
    out = Loads(np.empty((n, 6)), np.empty((n, 6)), np.empty((n, 3)), np.empty((n, 3)))
    _loads(arm, buf, J, J_dot, J_ddot, out)
    return out


def rows(bounds: PathBounds, J_s: np.ndarray, J_ss: np.ndarray, terms: GridTerms) -> Rows:
    """The rows at the grid points: ±(J'·u + J''·x) ≤ accel, ±(tau_a·u + tau_b·x + G) ≤ torque, the polygon's
    sides d_k·(p_a·u + p_b·x) ≤ payload_side; x_max = min over the joints of (speed/|J'|)², and
    (tcp_speed/|p_a|)²."""
    n, count = len(J_s), 24 + len(bounds.side_cos)
    out = Rows(np.empty((n, count)), np.empty((n, count)), np.empty((n, count)), np.empty(n))
    _rows(bounds, J_s, J_ss, terms, out)
    return out


@njit
def _linear(jac, v, extra, out):
    """out = J_v·v + extra (the linear rows of the TCP Jacobian)."""
    for r in range(3):
        acc = extra[r]
        for k in range(6):
            acc += jac[r, k] * v[k]
        out[r] = acc


@njit
def _grid_terms(arm, buf, J, J_s, J_ss, out):
    """GridTerms (see grid_terms) into out."""
    q, v, a, tau = np.empty(6), np.empty(6), np.empty(6), np.empty(6)
    zero3 = np.zeros(3)
    for n in range(len(J)):
        matvec6(arm.D, J[n], q)
        matvec6(arm.D, J_s[n], v)
        matvec6(arm.D, J_ss[n], a)
        kinematics(arm, q, buf)
        rnea(arm, buf, buf.zero, buf.zero, 1.0, tau)
        matvec6_transposed(arm.D, tau, out.G[n])
        rnea(arm, buf, buf.zero, v, 0.0, tau)
        matvec6_transposed(arm.D, tau, out.tau_a[n])
        rnea(arm, buf, v, a, 0.0, tau)
        matvec6_transposed(arm.D, tau, out.tau_b[n])
        tcp_state(arm, buf, v, buf.jac, buf.dJv)
        _linear(buf.jac, v, zero3, out.p_a[n])
        _linear(buf.jac, a, buf.dJv, out.p_b[n])


@njit
def _loads(arm, buf, J, J_dot, J_ddot, out):
    """Loads (see loads) into out."""
    q, v, a, tau = np.empty(6), np.empty(6), np.empty(6), np.empty(6)
    zero3 = np.zeros(3)
    for n in range(len(J)):
        matvec6(arm.D, J[n], q)
        matvec6(arm.D, J_dot[n], v)
        matvec6(arm.D, J_ddot[n], a)
        kinematics(arm, q, buf)
        rnea(arm, buf, buf.zero, buf.zero, 1.0, tau)
        matvec6_transposed(arm.D, tau, out.G_Nm[n])
        rnea(arm, buf, v, a, 0.0, tau)
        matvec6_transposed(arm.D, tau, out.tau_moving_Nm[n])
        tcp_state(arm, buf, v, buf.jac, buf.dJv)
        _linear(buf.jac, a, buf.dJv, out.tcp_accel_m_s2[n])
        _linear(buf.jac, v, zero3, out.tcp_velocity_m_s[n])


@njit
def _plane_basis(p_a, p_b, e1, e2):
    """Orthonormal e1, e2 spanning the plane of p_a and p_b (e1 along p_a); where they do not span one, e2 is
    perpendicular to e1 and the vertical (or x where e1 is vertical)."""
    size = math.sqrt(p_a[0] ** 2 + p_a[1] ** 2 + p_a[2] ** 2)
    for r in range(3):
        e1[r] = p_a[r] / max(size, 1e-300)
    along = p_b[0] * e1[0] + p_b[1] * e1[1] + p_b[2] * e1[2]
    for r in range(3):
        e2[r] = p_b[r] - along * e1[r]
    size = math.sqrt(e2[0] ** 2 + e2[1] ** 2 + e2[2] ** 2)
    if size > 1e-12:
        for r in range(3):
            e2[r] /= size
        return
    e2[0], e2[1], e2[2] = e1[1], -e1[0], 0.0  # e1 × z
    size = math.sqrt(e2[0] ** 2 + e2[1] ** 2)
    if size < 1e-6:
        e2[0], e2[1], e2[2] = 1.0, 0.0, 0.0
    else:
        e2[0], e2[1] = e2[0] / size, e2[1] / size


@njit
def _rows(bounds, J_s, J_ss, terms, out):
    """Rows (see rows) into out: 12 joint-acceleration rows, 12 torque rows, then the polygon's sides."""
    e1, e2 = np.empty(3), np.empty(3)
    for n in range(len(J_s)):
        x_max = X_MAX
        for k in range(6):
            for sign in range(2):
                s = 1.0 - 2.0 * sign
                r = 2 * k + sign
                out.a[n, r], out.b[n, r], out.c[n, r] = s * J_s[n, k], s * J_ss[n, k], bounds.accel_rad_s2[k]
                out.a[n, 12 + r], out.b[n, 12 + r] = s * terms.tau_a[n, k], s * terms.tau_b[n, k]
                out.c[n, 12 + r] = bounds.torque_Nm[k] - s * terms.G[n, k]
            if J_s[n, k] != 0.0:
                x_max = min(x_max, (bounds.speed_rad_s[k] / J_s[n, k]) ** 2)
        p_a, p_b = terms.p_a[n], terms.p_b[n]
        tcp = math.sqrt(p_a[0] ** 2 + p_a[1] ** 2 + p_a[2] ** 2)
        if tcp > 1e-12:
            x_max = min(x_max, (bounds.tcp_speed_m_s / tcp) ** 2)
        out.x_max[n] = x_max
        if len(bounds.side_cos) == 0:
            continue
        _plane_basis(p_a, p_b, e1, e2)
        a1 = p_a[0] * e1[0] + p_a[1] * e1[1] + p_a[2] * e1[2]
        a2 = p_a[0] * e2[0] + p_a[1] * e2[1] + p_a[2] * e2[2]
        b1 = p_b[0] * e1[0] + p_b[1] * e1[1] + p_b[2] * e1[2]
        b2 = p_b[0] * e2[0] + p_b[1] * e2[1] + p_b[2] * e2[2]
        for k in range(len(bounds.side_cos)):
            cos, sin = bounds.side_cos[k], bounds.side_sin[k]
            out.a[n, 24 + k] = cos * a1 + sin * a2
            out.b[n, 24 + k] = cos * b1 + sin * b2
            out.c[n, 24 + k] = bounds.payload_side_m_s2
