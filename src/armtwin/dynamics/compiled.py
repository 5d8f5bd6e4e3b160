"""The rigid-body algorithms compiled with numba, on arrays taken from a pinocchio model (`CompiledModel.of`).

From Python, a pinocchio call costs 1–3 µs, nearly all of it call overhead, and a 1 kHz loop makes several per
tick; the plant (simulation/plant.py) and the control laws' ticks (armtwin.control) call these instead. They are
the textbook algorithms written out for a chain of revolute joints about a frame axis, in WORLD axes: the
recursive Newton–Euler algorithm (Luh, Walker & Paul 1980; Featherstone 2008 §5.3), the articulated-body
algorithm (Featherstone 2008 §7.3), the joint-space inertia M = Σ Jᵢᵀ·Mᵢ·Jᵢ (thesis eq. 4.46) and a Cholesky
solve, the TCP Jacobian and J̇·q̇, the SO(3) logarithm. Nothing allocates: the scratch is in `Buffers`.
tests/test_simulation.py checks every piece against pinocchio.

All quantities here are serial-joint (q) quantities; the pendant joints enter only through the matrix
D = ∂q/∂J of `conventions.serial_rate_map` (motor rates D⁻¹·q̇, motor torques Dᵀ·τ), as in `friction_serial`.
"""

from __future__ import annotations

import hashlib
import math
from pathlib import Path
from typing import NamedTuple

import numpy as np

from armtwin.conventions import serial_rate_map, serial_rate_map_inverse
from armtwin.dynamics.model import DynamicsModel
from armtwin.jit import inline, njit
from armtwin.kinematics.elementary import sin_cos

_PACKAGE = Path(__file__).resolve().parents[1]
#: The modules whose compiled functions call into one another (this one, the plant and loop, the control laws,
#: the time-optimal planner's constraints, and the kinematics kernels with their elementary and streaming
#: helpers).
_COMPILED_SOURCES = ("dynamics/compiled.py", "dynamics/calls.py", "simulation/*.py", "control/*.py",
                     "kinematics/*.py", "jit.py", "trajectory/topp_constraints.py")


def forget_stale_cache(package: Path = _PACKAGE) -> bool:
    """numba keys a cached function on its own file only, so a loop compiled around a control law's tick would
    keep the old tick after the law's module changed. Drop the cached indexes of all compiled modules whenever
    any of their sources changed; returns whether it did."""
    sources = sorted(f for pattern in _COMPILED_SOURCES for f in package.glob(pattern))
    digest = hashlib.sha256(b"".join(f.read_bytes() for f in sources)).hexdigest()
    stamp = package / "dynamics" / "__pycache__" / "compiled-sources.sha256"
    try:
        if stamp.exists() and stamp.read_text() == digest:
            return False
        for directory in {f.parent / "__pycache__" for f in sources}:
            for index in directory.glob("*.nbi"):
                index.unlink()
        stamp.parent.mkdir(exist_ok=True)
        stamp.write_text(digest)
    except OSError:  # a read-only install: numba keeps its cache elsewhere, by its own rules
        return False
    return True


forget_stale_cache()
# numba passes every array of a tuple argument as 7–11 scalars, so the heavy functions below (armtwin.jit.njit)
# take only the arrays they use, and the thin ones that open the tuples (armtwin.jit.inline) are compiled
# into their callers.


class CompiledModel(NamedTuple):
    """Arrays of one model: joint placements (rotation, translation), joint axis index (0 x, 1 y, 2 z), bodies
    (mass, centre, inertia about the centre, in joint frames), armature, gravity, TCP placement in the J6
    frame, and drive friction on the pendant joints."""

    R_parent: np.ndarray
    p_parent: np.ndarray
    axis: np.ndarray
    mass: np.ndarray
    com: np.ndarray
    inertia: np.ndarray
    armature: np.ndarray
    gravity: np.ndarray
    R_tcp: np.ndarray
    p_tcp: np.ndarray
    coulomb: np.ndarray
    viscous: np.ndarray
    smoothing: float
    D: np.ndarray  # ∂q/∂J (conventions.serial_rate_map): motor rates are D⁻¹·q̇, motor torques Dᵀ·τ
    D_inv: np.ndarray

    @classmethod
    def of(cls, dyn: DynamicsModel) -> "CompiledModel":
        m = dyn.pin
        axes = []
        for joint in m.joints[1:]:
            axes.append({"JointModelRX": 0, "JointModelRY": 1, "JointModelRZ": 2}[joint.shortname()])
        tcp = m.frames[dyn.tcp_frame].placement
        return cls(
            R_parent=np.array([m.jointPlacements[i].rotation for i in range(1, 7)]),
            p_parent=np.array([m.jointPlacements[i].translation for i in range(1, 7)]),
            axis=np.array(axes, dtype=np.int64),
            mass=np.array([m.inertias[i].mass for i in range(1, 7)]),
            com=np.array([m.inertias[i].lever for i in range(1, 7)]),
            inertia=np.array([m.inertias[i].inertia for i in range(1, 7)]),
            armature=np.array(m.armature, dtype=float),
            gravity=np.array(m.gravity.linear, dtype=float),
            R_tcp=np.array(tcp.rotation), p_tcp=np.array(tcp.translation),
            coulomb=np.array(dyn.drives.coulomb, dtype=float), viscous=np.array(dyn.drives.viscous, dtype=float),
            smoothing=float(dyn.drives.smoothing_velocity),
            D=serial_rate_map(), D_inv=serial_rate_map_inverse(),
        )


class Buffers(NamedTuple):
    """Scratch arrays of one model's passes, so that the hot loop allocates nothing. One flat tuple: numba
    counts a reference on every array it takes out of a tuple, so nested tuples in the hot loop cost more
    than the arithmetic."""

    Rw: np.ndarray  # (7, 3, 3) world rotations of joints 1..6 and the TCP
    o: np.ndarray  # (7, 3) world positions of joint origins 1..6 and the TCP
    z: np.ndarray  # (6, 3) world joint axes
    c: np.ndarray  # (6, 3) world centres of mass
    Iw: np.ndarray  # (6, 3, 3) inertia about the centre, world axes
    w: np.ndarray  # (6, 3) angular velocities
    dw: np.ndarray  # (6, 3) angular accelerations
    ao: np.ndarray  # (6, 3) linear accelerations of the origins
    L: np.ndarray  # (6, 6) Cholesky or LU factor
    jac: np.ndarray  # (6, 6) TCP Jacobian
    dJv: np.ndarray  # (6,) J̇·q̇ of the TCP
    zero: np.ndarray  # (6,) stays zero
    bias: np.ndarray  # (6,) C·q̇ + G + F of the plant
    net: np.ndarray  # (6,) τ − bias
    a: np.ndarray  # (6,) commanded joint acceleration of a control tick
    e: np.ndarray  # (6,) tracking error of a control tick
    R_err: np.ndarray  # (3, 3) orientation error
    r3: np.ndarray  # (3,) a rotation vector
    M: np.ndarray  # (6, 6) joint-space inertia of the plant
    tau_q: np.ndarray  # (6,) serial torques applied to the plant
    acc: np.ndarray  # (6,) q̈ of the plant
    k: np.ndarray  # (4, 12) RK4 slopes
    stage: np.ndarray  # (12,) RK4 stage state
    v: np.ndarray  # (6,) joint rates of the state at hand (a copy: a view costs reference counts every tick)
    IA: np.ndarray  # (6, 6, 6) articulated-body inertias, spatial, at the WORLD origin
    link: np.ndarray  # (6, 26) per body: bias force p^A, U = I^A·S, c = v×S·q̇, S, and D, u (ABA)

    @classmethod
    def new(cls) -> "Buffers":
        three = [np.zeros((6, 3)) for _ in range(3)]
        six = [np.zeros(6) for _ in range(6)]
        return cls(np.zeros((7, 3, 3)), np.zeros((7, 3)), np.zeros((6, 3)), np.zeros((6, 3)), np.zeros((6, 3, 3)),
                   *three, np.zeros((6, 6)), np.zeros((6, 6)), *six, np.zeros((3, 3)), np.zeros(3),
                   np.zeros((6, 6)), np.zeros(6), np.zeros(6), np.zeros((4, 12)), np.zeros(12), np.zeros(6),
                   np.zeros((6, 6, 6)), np.zeros((6, 26)))


@inline
def kinematics(km, q, b):
    """Forward kinematics in WORLD: joint rotations R_i = R_{i−1}·R_parent·Rot_k(q_i) and origins, axes, centres
    of mass and inertias R·I·Rᵀ of the bodies, into b."""
    _kinematics(km.R_parent, km.p_parent, km.axis, km.com, km.inertia, q, b.Rw, b.o, b.z, b.c, b.Iw, True)


@njit
def _kinematics(P, T, axis, com, inertia, q, Rw, o, z, c, Iw, with_inertia):
    """`kinematics` on the arrays it uses (Iw only if with_inertia: gravity needs none); scalars in registers,
    no array views (numba counts references on every view)."""
    p00, p01, p02, p10, p11, p12, p20, p21, p22 = 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0
    ox, oy, oz = 0.0, 0.0, 0.0
    for i in range(6):
        tx, ty, tz = T[i, 0], T[i, 1], T[i, 2]
        ox += p00 * tx + p01 * ty + p02 * tz
        oy += p10 * tx + p11 * ty + p12 * tz
        oz += p20 * tx + p21 * ty + p22 * tz
        a00 = p00 * P[i, 0, 0] + p01 * P[i, 1, 0] + p02 * P[i, 2, 0]
        a01 = p00 * P[i, 0, 1] + p01 * P[i, 1, 1] + p02 * P[i, 2, 1]
        a02 = p00 * P[i, 0, 2] + p01 * P[i, 1, 2] + p02 * P[i, 2, 2]
        a10 = p10 * P[i, 0, 0] + p11 * P[i, 1, 0] + p12 * P[i, 2, 0]
        a11 = p10 * P[i, 0, 1] + p11 * P[i, 1, 1] + p12 * P[i, 2, 1]
        a12 = p10 * P[i, 0, 2] + p11 * P[i, 1, 2] + p12 * P[i, 2, 2]
        a20 = p20 * P[i, 0, 0] + p21 * P[i, 1, 0] + p22 * P[i, 2, 0]
        a21 = p20 * P[i, 0, 1] + p21 * P[i, 1, 1] + p22 * P[i, 2, 1]
        a22 = p20 * P[i, 0, 2] + p21 * P[i, 1, 2] + p22 * P[i, 2, 2]
        sq, cq = sin_cos(q[i])
        k = axis[i]
        if k == 0:
            p00, p10, p20 = a00, a10, a20
            p01, p11, p21 = cq * a01 + sq * a02, cq * a11 + sq * a12, cq * a21 + sq * a22
            p02, p12, p22 = cq * a02 - sq * a01, cq * a12 - sq * a11, cq * a22 - sq * a21
            z[i, 0], z[i, 1], z[i, 2] = p00, p10, p20
        elif k == 1:
            p01, p11, p21 = a01, a11, a21
            p02, p12, p22 = cq * a02 + sq * a00, cq * a12 + sq * a10, cq * a22 + sq * a20
            p00, p10, p20 = cq * a00 - sq * a02, cq * a10 - sq * a12, cq * a20 - sq * a22
            z[i, 0], z[i, 1], z[i, 2] = p01, p11, p21
        else:
            p02, p12, p22 = a02, a12, a22
            p00, p10, p20 = cq * a00 + sq * a01, cq * a10 + sq * a11, cq * a20 + sq * a21
            p01, p11, p21 = cq * a01 - sq * a00, cq * a11 - sq * a10, cq * a21 - sq * a20
            z[i, 0], z[i, 1], z[i, 2] = p02, p12, p22
        Rw[i, 0, 0], Rw[i, 0, 1], Rw[i, 0, 2] = p00, p01, p02
        Rw[i, 1, 0], Rw[i, 1, 1], Rw[i, 1, 2] = p10, p11, p12
        Rw[i, 2, 0], Rw[i, 2, 1], Rw[i, 2, 2] = p20, p21, p22
        o[i, 0], o[i, 1], o[i, 2] = ox, oy, oz
        cx, cy, cz = com[i, 0], com[i, 1], com[i, 2]
        c[i, 0] = ox + p00 * cx + p01 * cy + p02 * cz
        c[i, 1] = oy + p10 * cx + p11 * cy + p12 * cz
        c[i, 2] = oz + p20 * cx + p21 * cy + p22 * cz
        if not with_inertia:
            continue
        # Iw = R·I·Rᵀ: first the rows of R·I, then their products with the rows of R (symmetric)
        for r in range(3):
            r0, r1, r2 = Rw[i, r, 0], Rw[i, r, 1], Rw[i, r, 2]
            m0 = r0 * inertia[i, 0, 0] + r1 * inertia[i, 1, 0] + r2 * inertia[i, 2, 0]
            m1 = r0 * inertia[i, 0, 1] + r1 * inertia[i, 1, 1] + r2 * inertia[i, 2, 1]
            m2 = r0 * inertia[i, 0, 2] + r1 * inertia[i, 1, 2] + r2 * inertia[i, 2, 2]
            for col in range(r + 1):
                value = m0 * Rw[i, col, 0] + m1 * Rw[i, col, 1] + m2 * Rw[i, col, 2]
                Iw[i, r, col] = value
                Iw[i, col, r] = value


@inline
def tcp_placement(km, b):
    """The TCP's world rotation and origin (row 6 of b.Rw and b.o) from the J6 frame, after `kinematics`."""
    Rw, o = b.Rw, b.o
    for r in range(3):
        acc = o[5, r]
        for m in range(3):
            acc += Rw[5, r, m] * km.p_tcp[m]
        o[6, r] = acc
        for col in range(3):
            acc = 0.0
            for m in range(3):
                acc += Rw[5, r, m] * km.R_tcp[m, col]
            Rw[6, r, col] = acc


@inline
def rnea(km, b, v, a, gravity_on, tau):
    """Recursive Newton–Euler in WORLD axes on the kinematics in b: τ = M·a + C·v + G·gravity_on (armature
    included), written into tau. Forward pass: ω, ω̇ and the origins' accelerations; backward pass: the force
    and moment each link takes from its parent, projected on the joint axis."""
    _rnea(km.gravity, km.mass, km.armature, b.o, b.z, b.c, b.Iw, b.w, b.dw, b.ao, v, a, gravity_on, tau)


@njit
def _rnea(gravity, mass, armature, o, z, cm, Iw, w, dw, ao, v, a, gravity_on, tau):
    """`rnea` on the arrays it uses."""
    wx, wy, wz = z[0, 0] * v[0], z[0, 1] * v[0], z[0, 2] * v[0]
    ex, ey, ez = z[0, 0] * a[0], z[0, 1] * a[0], z[0, 2] * a[0]  # ω̇
    ax, ay, az = -gravity[0] * gravity_on, -gravity[1] * gravity_on, -gravity[2] * gravity_on
    for i in range(6):
        if i > 0:
            tx, ty, tz = o[i, 0] - o[i - 1, 0], o[i, 1] - o[i - 1, 1], o[i, 2] - o[i - 1, 2]
            ux, uy, uz = wy * tz - wz * ty, wz * tx - wx * tz, wx * ty - wy * tx  # ω × t
            ax += ey * tz - ez * ty + wy * uz - wz * uy
            ay += ez * tx - ex * tz + wz * ux - wx * uz
            az += ex * ty - ey * tx + wx * uy - wy * ux
            zx, zy, zz, vi = z[i, 0], z[i, 1], z[i, 2], v[i]
            ex += zx * a[i] + vi * (wy * zz - wz * zy)
            ey += zy * a[i] + vi * (wz * zx - wx * zz)
            ez += zz * a[i] + vi * (wx * zy - wy * zx)
            wx, wy, wz = wx + zx * vi, wy + zy * vi, wz + zz * vi
        w[i, 0], w[i, 1], w[i, 2] = wx, wy, wz
        dw[i, 0], dw[i, 1], dw[i, 2] = ex, ey, ez
        ao[i, 0], ao[i, 1], ao[i, 2] = ax, ay, az
    fx, fy, fz, nx, ny, nz = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0  # what the child link takes from this one
    for i in range(5, -1, -1):
        wx, wy, wz, ex, ey, ez = w[i, 0], w[i, 1], w[i, 2], dw[i, 0], dw[i, 1], dw[i, 2]
        dx, dy, dz = cm[i, 0] - o[i, 0], cm[i, 1] - o[i, 1], cm[i, 2] - o[i, 2]
        ux, uy, uz = wy * dz - wz * dy, wz * dx - wx * dz, wx * dy - wy * dx  # ω × d
        m = mass[i]
        Fx = m * (ao[i, 0] + ey * dz - ez * dy + wy * uz - wz * uy)
        Fy = m * (ao[i, 1] + ez * dx - ex * dz + wz * ux - wx * uz)
        Fz = m * (ao[i, 2] + ex * dy - ey * dx + wx * uy - wy * ux)
        hx = Iw[i, 0, 0] * wx + Iw[i, 0, 1] * wy + Iw[i, 0, 2] * wz  # I·ω
        hy = Iw[i, 1, 0] * wx + Iw[i, 1, 1] * wy + Iw[i, 1, 2] * wz
        hz = Iw[i, 2, 0] * wx + Iw[i, 2, 1] * wy + Iw[i, 2, 2] * wz
        Nx = Iw[i, 0, 0] * ex + Iw[i, 0, 1] * ey + Iw[i, 0, 2] * ez + wy * hz - wz * hy + dy * Fz - dz * Fy
        Ny = Iw[i, 1, 0] * ex + Iw[i, 1, 1] * ey + Iw[i, 1, 2] * ez + wz * hx - wx * hz + dz * Fx - dx * Fz
        Nz = Iw[i, 2, 0] * ex + Iw[i, 2, 1] * ey + Iw[i, 2, 2] * ez + wx * hy - wy * hx + dx * Fy - dy * Fx
        if i < 5:
            tx, ty, tz = o[i + 1, 0] - o[i, 0], o[i + 1, 1] - o[i, 1], o[i + 1, 2] - o[i, 2]
            Nx += nx + ty * fz - tz * fy
            Ny += ny + tz * fx - tx * fz
            Nz += nz + tx * fy - ty * fx
            Fx, Fy, Fz = Fx + fx, Fy + fy, Fz + fz
        tau[i] = z[i, 0] * Nx + z[i, 1] * Ny + z[i, 2] * Nz + armature[i] * a[i]
        fx, fy, fz, nx, ny, nz = Fx, Fy, Fz, Nx, Ny, Nz


@inline
def mass_matrix(km, b, M):
    """The joint-space inertia M = Σᵢ (mᵢ·Jᵥᵢᵀ·Jᵥᵢ + J_ωᵢᵀ·Iᵢ·J_ωᵢ) + diag(armature) (thesis eq. 4.46), by the
    composite-rigid-body algorithm, on the kinematics in b."""
    _mass_matrix(km.mass, km.armature, b.z, b.o, b.c, b.Iw, M)


@njit
def _mass_matrix(mass, armature, z, o, cm, Iw, M):
    """`mass_matrix` on the arrays it uses: CRBA (Featherstone 2008 §6.2) in WORLD axes at the WORLD origin,
    where a composite body is its mass, first moment h = Σ m·c and rotational inertia about the origin I_O
    (each a plain sum); F = I^c_i·S_i = (I_O·z + h × s, m·s − h × z) with S_i = (z; s = o × z), and
    M_ij = S_jᵀ·F for j ≤ i."""
    m, hx, hy, hz = 0.0, 0.0, 0.0, 0.0
    Ixx, Iyy, Izz, Ixy, Ixz, Iyz = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    for i in range(5, -1, -1):
        mi, cx, cy, cz = mass[i], cm[i, 0], cm[i, 1], cm[i, 2]
        m += mi
        hx, hy, hz = hx + mi * cx, hy + mi * cy, hz + mi * cz
        Ixx += Iw[i, 0, 0] + mi * (cy * cy + cz * cz)
        Iyy += Iw[i, 1, 1] + mi * (cx * cx + cz * cz)
        Izz += Iw[i, 2, 2] + mi * (cx * cx + cy * cy)
        Ixy += Iw[i, 0, 1] - mi * cx * cy
        Ixz += Iw[i, 0, 2] - mi * cx * cz
        Iyz += Iw[i, 1, 2] - mi * cy * cz
        zx, zy, zz, ox, oy, oz = z[i, 0], z[i, 1], z[i, 2], o[i, 0], o[i, 1], o[i, 2]
        sx, sy, sz = oy * zz - oz * zy, oz * zx - ox * zz, ox * zy - oy * zx
        nx = Ixx * zx + Ixy * zy + Ixz * zz + hy * sz - hz * sy
        ny = Ixy * zx + Iyy * zy + Iyz * zz + hz * sx - hx * sz
        nz = Ixz * zx + Iyz * zy + Izz * zz + hx * sy - hy * sx
        fx = m * sx - (hy * zz - hz * zy)
        fy = m * sy - (hz * zx - hx * zz)
        fz = m * sz - (hx * zy - hy * zx)
        for j in range(i + 1):
            wx, wy, wz, px, py, pz = z[j, 0], z[j, 1], z[j, 2], o[j, 0], o[j, 1], o[j, 2]
            value = wx * nx + wy * ny + wz * nz + (py * wz - pz * wy) * fx + (pz * wx - px * wz) * fy \
                + (px * wy - py * wx) * fz
            M[i, j] = value
            M[j, i] = value
        M[i, i] += armature[i]


@inline
def aba(km, b, v, tau, out):
    """Forward dynamics q̈ = M⁻¹·(τ − C·q̇ − G), armature included, by the articulated-body algorithm
    (Featherstone 2008, Table 7.1) on the kinematics in b, into out."""
    _aba(km.gravity, km.mass, km.armature, b.o, b.z, b.c, b.Iw, b.IA, b.link, v, tau, out)


@njit
def _aba(gravity, mass, armature, o, z, cm, Iw, IA, link, v, tau, out):
    """`aba` on the arrays it uses. Every spatial quantity is in WORLD axes at the WORLD origin, so no
    transforms pass between the bodies: motion (ω; v_O), force (n_O; f), joint i's motion subspace
    S = (z; o × z), and body i's spatial inertia [[I_c + m(|c|²·1 − c·cᵀ), m[c]×], [−m[c]×, m·1]]."""
    Vw0, Vw1, Vw2, Vv0, Vv1, Vv2 = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    for i in range(6):  # velocities, c = V × S·q̇, body inertias and bias forces p^A = V ×* I·V
        zx, zy, zz = z[i, 0], z[i, 1], z[i, 2]
        ox, oy, oz = o[i, 0], o[i, 1], o[i, 2]
        S0, S1, S2, S3, S4, S5 = zx, zy, zz, oy * zz - oz * zy, oz * zx - ox * zz, ox * zy - oy * zx
        qd = v[i]
        s0, s1, s2, s3, s4, s5 = S0 * qd, S1 * qd, S2 * qd, S3 * qd, S4 * qd, S5 * qd
        Vw0, Vw1, Vw2, Vv0, Vv1, Vv2 = Vw0 + s0, Vw1 + s1, Vw2 + s2, Vv0 + s3, Vv1 + s4, Vv2 + s5
        link[i, 18], link[i, 19], link[i, 20] = S0, S1, S2
        link[i, 21], link[i, 22], link[i, 23] = S3, S4, S5
        link[i, 12] = Vw1 * s2 - Vw2 * s1
        link[i, 13] = Vw2 * s0 - Vw0 * s2
        link[i, 14] = Vw0 * s1 - Vw1 * s0
        link[i, 15] = Vw1 * s5 - Vw2 * s4 + Vv1 * s2 - Vv2 * s1
        link[i, 16] = Vw2 * s3 - Vw0 * s5 + Vv2 * s0 - Vv0 * s2
        link[i, 17] = Vw0 * s4 - Vw1 * s3 + Vv0 * s1 - Vv1 * s0
        m = mass[i]
        cx, cy, cz = cm[i, 0], cm[i, 1], cm[i, 2]
        mcx, mcy, mcz = m * cx, m * cy, m * cz
        IA[i, 0, 0] = Iw[i, 0, 0] + mcy * cy + mcz * cz
        IA[i, 1, 1] = Iw[i, 1, 1] + mcx * cx + mcz * cz
        IA[i, 2, 2] = Iw[i, 2, 2] + mcx * cx + mcy * cy
        IA[i, 0, 1] = IA[i, 1, 0] = Iw[i, 0, 1] - mcx * cy
        IA[i, 0, 2] = IA[i, 2, 0] = Iw[i, 0, 2] - mcx * cz
        IA[i, 1, 2] = IA[i, 2, 1] = Iw[i, 1, 2] - mcy * cz
        for r in range(3):
            for col in range(3):
                IA[i, 3 + r, 3 + col] = m if r == col else 0.0
        IA[i, 0, 3] = IA[i, 3, 0] = 0.0
        IA[i, 1, 4] = IA[i, 4, 1] = 0.0
        IA[i, 2, 5] = IA[i, 5, 2] = 0.0
        IA[i, 0, 4] = IA[i, 4, 0] = -mcz
        IA[i, 0, 5] = IA[i, 5, 0] = mcy
        IA[i, 1, 3] = IA[i, 3, 1] = mcz
        IA[i, 1, 5] = IA[i, 5, 1] = -mcx
        IA[i, 2, 3] = IA[i, 3, 2] = -mcy
        IA[i, 2, 4] = IA[i, 4, 2] = mcx
        h0 = IA[i, 0, 0] * Vw0 + IA[i, 0, 1] * Vw1 + IA[i, 0, 2] * Vw2 + IA[i, 0, 4] * Vv1 + IA[i, 0, 5] * Vv2
        h1 = IA[i, 1, 0] * Vw0 + IA[i, 1, 1] * Vw1 + IA[i, 1, 2] * Vw2 + IA[i, 1, 3] * Vv0 + IA[i, 1, 5] * Vv2
        h2 = IA[i, 2, 0] * Vw0 + IA[i, 2, 1] * Vw1 + IA[i, 2, 2] * Vw2 + IA[i, 2, 3] * Vv0 + IA[i, 2, 4] * Vv1
        h3 = mcz * Vw1 - mcy * Vw2 + m * Vv0
        h4 = mcx * Vw2 - mcz * Vw0 + m * Vv1
        h5 = mcy * Vw0 - mcx * Vw1 + m * Vv2
        link[i, 0] = Vw1 * h2 - Vw2 * h1 + Vv1 * h5 - Vv2 * h4
        link[i, 1] = Vw2 * h0 - Vw0 * h2 + Vv2 * h3 - Vv0 * h5
        link[i, 2] = Vw0 * h1 - Vw1 * h0 + Vv0 * h4 - Vv1 * h3
        link[i, 3] = Vw1 * h5 - Vw2 * h4
        link[i, 4] = Vw2 * h3 - Vw0 * h5
        link[i, 5] = Vw0 * h4 - Vw1 * h3
    for i in range(5, -1, -1):  # U = I^A·S, D = Sᵀ·U + armature, u = τ − Sᵀ·p^A; the parent takes I^a, p^a
        Dd, u = armature[i], tau[i]
        for r in range(6):
            acc = 0.0
            for col in range(6):
                acc += IA[i, r, col] * link[i, 18 + col]
            link[i, 6 + r] = acc
            Dd += link[i, 18 + r] * acc
            u -= link[i, 18 + r] * link[i, r]
        link[i, 24], link[i, 25] = Dd, u
        if i > 0:
            inv = 1.0 / Dd
            for r in range(6):
                Ur = link[i, 6 + r] * inv
                acc = link[i, r] + Ur * u
                for col in range(6):
                    Ia = IA[i, r, col] - Ur * link[i, 6 + col]
                    IA[i - 1, r, col] += Ia
                    acc += Ia * link[i, 12 + col]
                link[i - 1, r] += acc
    a0, a1, a2, a3, a4, a5 = 0.0, 0.0, 0.0, -gravity[0], -gravity[1], -gravity[2]
    for i in range(6):  # a' = a_parent + c, q̈ = (u − Uᵀ·a') / D, a = a' + S·q̈
        a0, a1, a2 = a0 + link[i, 12], a1 + link[i, 13], a2 + link[i, 14]
        a3, a4, a5 = a3 + link[i, 15], a4 + link[i, 16], a5 + link[i, 17]
        qdd = (link[i, 25] - link[i, 6] * a0 - link[i, 7] * a1 - link[i, 8] * a2 - link[i, 9] * a3
               - link[i, 10] * a4 - link[i, 11] * a5) / link[i, 24]
        out[i] = qdd
        a0, a1, a2 = a0 + link[i, 18] * qdd, a1 + link[i, 19] * qdd, a2 + link[i, 20] * qdd
        a3, a4, a5 = a3 + link[i, 21] * qdd, a4 + link[i, 22] * qdd, a5 + link[i, 23] * qdd


@njit
def log3(R, out):
    """Rotation vector of R (the SO(3) logarithm) into out, accurate near 0 and near π."""
    cos_angle = min(1.0, max(-1.0, 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)))
    angle = math.acos(cos_angle)
    x, y, z = 0.5 * (R[2, 1] - R[1, 2]), 0.5 * (R[0, 2] - R[2, 0]), 0.5 * (R[1, 0] - R[0, 1])
    if angle < 1e-6:
        out[0], out[1], out[2] = x, y, z
        return
    if angle < math.pi - 1e-4:
        scale = angle / math.sin(angle)
        out[0], out[1], out[2] = x * scale, y * scale, z * scale
        return
    k = 0
    for i in range(3):
        out[i] = math.sqrt(max(0.0, (R[i, i] - cos_angle) / (1.0 - cos_angle)))
        if out[i] > out[k]:
            k = i
    for i in range(3):
        if i != k:
            out[i] = math.copysign(out[i], R[k, i] + R[i, k])
    for i in range(3):
        out[i] *= angle


@inline
def friction_serial(km, v, out):
    """out += D⁻ᵀ·F(D⁻¹·v): pendant-joint friction F = F_c·tanh(J̇/v_s) + F_v·J̇ as serial torques."""
    _friction_serial(km.D_inv, km.coulomb, km.viscous, km.smoothing, v, out)


@njit
def _friction_serial(D_inv, coulomb, viscous, smoothing, v, out):
    """`friction_serial` on the arrays it uses."""
    for j in range(6):
        rate = 0.0
        for i in range(6):
            rate += D_inv[j, i] * v[i]
        F = coulomb[j] * math.tanh(rate / smoothing) + viscous[j] * rate
        for i in range(6):
            out[i] += D_inv[j, i] * F


@inline
def tcp_state(km, b, v, J, dJv):
    """The TCP placement (`tcp_placement`), its world-aligned Jacobian (v; ω) and J̇·v (the classical TCP
    acceleration at q̈ = 0), on the kinematics in b."""
    tcp_placement(km, b)
    _tcp_state(b.o, b.z, v, J, dJv)


@njit
def _tcp_state(o, z, v, J, dJv):
    """`tcp_state` after the placement, on the arrays it uses."""
    wx, wy, wz, ex, ey, ez, ax, ay, az = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    for i in range(7):
        if i > 0:
            tx, ty, tz = o[i, 0] - o[i - 1, 0], o[i, 1] - o[i - 1, 1], o[i, 2] - o[i - 1, 2]
            ux, uy, uz = wy * tz - wz * ty, wz * tx - wx * tz, wx * ty - wy * tx
            ax += ey * tz - ez * ty + wy * uz - wz * uy
            ay += ez * tx - ex * tz + wz * ux - wx * uz
            az += ex * ty - ey * tx + wx * uy - wy * ux
        if i < 6:
            zx, zy, zz, vi = z[i, 0], z[i, 1], z[i, 2], v[i]
            ex += vi * (wy * zz - wz * zy)
            ey += vi * (wz * zx - wx * zz)
            ez += vi * (wx * zy - wy * zx)
            wx, wy, wz = wx + zx * vi, wy + zy * vi, wz + zz * vi
    dJv[0], dJv[1], dJv[2], dJv[3], dJv[4], dJv[5] = ax, ay, az, ex, ey, ez
    px, py, pz = o[6, 0], o[6, 1], o[6, 2]
    for i in range(6):
        zx, zy, zz = z[i, 0], z[i, 1], z[i, 2]
        dx, dy, dz = px - o[i, 0], py - o[i, 1], pz - o[i, 2]
        J[0, i], J[1, i], J[2, i] = zy * dz - zz * dy, zz * dx - zx * dz, zx * dy - zy * dx
        J[3, i], J[4, i], J[5, i] = zx, zy, zz


@njit
def solve_spd(M, rhs, L, out):
    """Cholesky solve of M·x = rhs for a symmetric positive definite M, into out (L: scratch)."""
    for i in range(6):
        for j in range(i + 1):
            s = M[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            L[i, j] = math.sqrt(s) if i == j else s / L[j, j]
    for i in range(6):
        s = rhs[i]
        for k in range(i):
            s -= L[i, k] * out[k]
        out[i] = s / L[i, i]
    for i in range(5, -1, -1):
        s = out[i]
        for k in range(i + 1, 6):
            s -= L[k, i] * out[k]
        out[i] = s / L[i, i]


@njit
def solve_lu(A, rhs, LU, out):
    """Solve A·x = rhs (6 × 6) by Gaussian elimination with partial pivoting, into out (LU: scratch)."""
    for i in range(6):
        for j in range(6):
            LU[i, j] = A[i, j]
        out[i] = rhs[i]
    for col in range(6):
        p = col
        for r in range(col + 1, 6):
            if abs(LU[r, col]) > abs(LU[p, col]):
                p = r
        if p != col:
            for j in range(6):
                LU[col, j], LU[p, j] = LU[p, j], LU[col, j]
            out[col], out[p] = out[p], out[col]
        pivot = LU[col, col]
        for r in range(col + 1, 6):
            f = LU[r, col] / pivot
            LU[r, col] = f
            for j in range(col + 1, 6):
                LU[r, j] -= f * LU[col, j]
            out[r] -= f * out[col]
    for i in range(5, -1, -1):
        s = out[i]
        for k in range(i + 1, 6):
            s -= LU[i, k] * out[k]
        out[i] = s / LU[i, i]
