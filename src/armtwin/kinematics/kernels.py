"""The compiled kinematics: faceplate FK, the eight closed-form IK branches, and the whole single-pose IK.

These are the algorithms of fk.py and ik.py (their docstrings give the geometry) written once, for one pose,
as numba kernels; batch kernels loop over poses. A model enters as one float array (`Constants.of`), so that a
call unboxes few arguments: a numba call costs about 0.15 µs an argument, and an array it allocates and
returns about 1 µs, so outputs are allocated by the caller.

Each batch kernel has a serial form over a range of poses (`*_range`), which small batches call directly, and a
parallel form that splits the batch into one range per numba thread (`*_parallel`); both write each block of
poses to the output in one pass, through a buffer and streaming stores when the output outgrows the caches
(streaming.py).
"""

from __future__ import annotations

import math
import threading
from typing import NamedTuple

import numba
import numpy as np

from armtwin.jit import njit, njit_parallel
from armtwin.kinematics.config import BOUNDARY_EPS, ELBOW_EPS
from armtwin.kinematics.elementary import atan2, inline, root, sin_cos
from armtwin.kinematics.streaming import STREAM_MIN_BYTES, store_fence, stream_out
from armtwin.model.robot import RobotModel
from armtwin.spatial import inverse

# Layout of the constants array: geometry, limits, which joints have ±2π variants, the mount and its inverse,
# the number of coupled limits and of turn variants, then the coupled limits.
A1, C2, A2, C3, C4, FOREARM, COS_BETA, SIN_BETA, BETA = range(9)
LOWER, UPPER, SPEED, WIDE, MOUNT, MOUNT_INV = 9, 15, 21, 27, 33, 49
COUPLED_COUNT, VARIANT_COUNT, TABLES = 65, 66, 67
COUPLED_ROW = 8  # six coefficients, lower, upper

# Layout of a request to solve_ik: the cost, the CONFIG filter and the distance weights.
COST, HAS_CONFIG, FLIP, UP, FRONT, HAS_TURNS, TURNS, WEIGHTS, REQUEST = 0, 1, 2, 3, 4, 5, 6, 9, 15
COST_DISTANCE, COST_TIME = 0.0, 1.0
# Layout of a solution row: joints, cost, (flip, up, front) as 0/1, turns of J1, J4, J6.
ROW_COST, ROW_FLAGS, ROW_TURNS, ROW = 6, 7, 10, 13
# What solve_ik returns instead of a count of solutions.
UNREACHABLE, NO_SOLUTION_IN_LIMITS, POSE_NOT_FINITE, NEAR_NOT_FINITE = -1, -2, -3, -4

#: A branch is reachable when its wrist centre is within this distance (m) of the reachable annulus.
REACH_TOL = 1e-9
#: sin J5 below this is the wrist singularity; the wrist-centre radius below this (m) is the shoulder one.
WRIST_EPS = 1e-9
SHOULDER_EPS = 1e-9
#: Branches closer than this (rad, every joint) are one solution (the elbow pair is √ε-conditioned).
DISTINCT_TOL = 1e-7
#: Joint values within this (rad) of a limit are inside it.
LIMIT_TOL = 1e-9
TWO_PI = 2.0 * math.pi

#: Batches of at least this many poses run on every numba thread (waking them costs more than a smaller
#: batch's work: at 4096 poses, parallel calls were slower than serial ones).
PARALLEL_MIN_POSES = 16384

#: Pieces copied into the kernels that call them (numba inlines them in its own IR), so that the compiler
#: sees one loop body it can vectorise.
expand = numba.njit(inline="always", error_model="numpy")


class Constants(NamedTuple):
    """One model's constants as the kernels read them, and the most solutions one pose can have."""

    array: np.ndarray
    max_solutions: int

    @classmethod
    def of(cls, model: RobotModel) -> "Constants":
        """The constants of `model`, built once per model object (the last one asked for is at hand: single
        FK and IK calls ask for them every time)."""
        last = _LAST
        if last[0] is model:
            return last[1]
        entry = _CONSTANTS.get(id(model))
        if entry is not None and entry[0] is model:
            _remember(entry)
            return entry[1]
        g, limits = model.geometry, model.limits
        coupled = [np.concatenate([c.coefficients, [c.lower, c.upper]]) for c in limits.coupled]
        offsets = limits.turn_offsets
        wide = np.any(offsets != 0.0, axis=0)
        array = np.concatenate([
            [g.a1, g.c2, g.a2, g.c3, g.c4, g.forearm_length, math.cos(g.elbow_angle), math.sin(g.elbow_angle),
             g.elbow_angle], limits.lower, limits.upper, limits.speed, wide, model.T_mount.ravel(),
            inverse(model.T_mount).ravel(), [len(coupled), len(offsets)], np.ravel(coupled)])
        array.flags.writeable = False
        constants = cls(array, 8 * len(offsets))
        _CONSTANTS[id(model)] = (model, constants)
        _remember(_CONSTANTS[id(model)])
        return constants


_CONSTANTS: dict[int, tuple[RobotModel, Constants]] = {}
_LAST: tuple = (None, None)


def _remember(entry: tuple) -> None:
    """Keep `entry` (model, constants) as the last one asked for (one tuple, replaced whole: thread-safe)."""
    global _LAST
    _LAST = entry


def threads_for(poses: int) -> int:
    """How many numba threads a batch of `poses` runs on: numba.get_num_threads() for a large batch called from
    the main thread, else 1. Other threads stay serial: their caller already works in parallel, and numba's
    workqueue layer (where neither TBB nor OpenMP is installed) aborts on two parallel launches at once.
    (A kernel that asks numba for the count itself could not be cached.)"""
    if poses < PARALLEL_MIN_POSES or threading.current_thread() is not threading.main_thread():
        return 1
    return numba.get_num_threads()


def stream_for(out: np.ndarray) -> bool:
    """Whether an output array is large enough to be written with streaming stores (streaming.py)."""
    return out.nbytes >= STREAM_MIN_BYTES


def as_kernel_array(a) -> np.ndarray:
    """`a` as a C-contiguous, writeable float array: the one kind of array the kernels are compiled for (a
    read-only or strided argument would make numba compile, and cache, another specialisation)."""
    a = np.asarray(a, dtype=float)
    flags = a.flags
    return a if flags.c_contiguous and flags.writeable else np.array(a, dtype=float, order="C")


@expand
def faceplate_pose(a1, c2, a2, c3, c4, J1, J2, J3, J4, J5, J6):
    """The faceplate pose of pendant joints (see fk.faceplate) as its rotation, row by row, and position.
    The geometry comes as numbers, not as the constants array: a load from an array inside a loop that
    also stores keeps the compiler from vectorising it."""
    sJ1, cJ1 = sin_cos(J1)
    sJ2, cJ2 = sin_cos(J2)
    sJ3, cJ3 = sin_cos(J3)
    sJ4, cJ4 = sin_cos(J4)
    sJ5, cJ5 = sin_cos(J5)
    sJ6, cJ6 = sin_cos(J6)
    c5c6, c5s6, ns5 = cJ5 * cJ6, cJ5 * sJ6, -sJ5
    # Columns of the wrist Rx(-J4) Ry(-J5) Rx(-J6) in faceplate order, rotated by the forearm Rz(J1) Ry(-J3).
    w0, w1, w2 = ns5 * cJ6, cJ4 * sJ6 + sJ4 * c5c6, cJ4 * c5c6 - sJ4 * sJ6
    v = cJ3 * w0 - sJ3 * w2
    nx, ny, nz = cJ1 * v - sJ1 * w1, sJ1 * v + cJ1 * w1, sJ3 * w0 + cJ3 * w2
    w0, w1, w2 = ns5 * sJ6, sJ4 * c5s6 - cJ4 * cJ6, sJ4 * cJ6 + cJ4 * c5s6
    v = cJ3 * w0 - sJ3 * w2
    ox, oy, oz = cJ1 * v - sJ1 * w1, sJ1 * v + cJ1 * w1, sJ3 * w0 + cJ3 * w2
    w0, w1, w2 = cJ5, sJ4 * sJ5, cJ4 * sJ5
    v = cJ3 * w0 - sJ3 * w2
    ax, ay, az = cJ1 * v - sJ1 * w1, sJ1 * v + cJ1 * w1, sJ3 * w0 + cJ3 * w2
    radial = a1 + c2 * sJ2 + c3 * cJ3 - a2 * sJ3
    px = cJ1 * radial + c4 * ax
    py = sJ1 * radial + c4 * ay
    pz = c2 * cJ2 + a2 * cJ3 + c3 * sJ3 + c4 * az
    return nx, ox, ax, ny, oy, ay, nz, oz, az, px, py, pz


@inline
def compose_into(A, B, C):
    """C = A · B for homogeneous transforms (C must not be A or B)."""
    for i in range(3):
        for j in range(4):
            C[i, j] = A[i, 0] * B[0, j] + A[i, 1] * B[1, j] + A[i, 2] * B[2, j]
        C[i, 3] += A[i, 3]
    C[3, 0], C[3, 1], C[3, 2], C[3, 3] = 0.0, 0.0, 0.0, 1.0


@inline
def transform_at(const, start):
    """The 4x4 transform stored row by row at const[start:start + 16]."""
    T = np.empty((4, 4))
    for i in range(4):
        for j in range(4):
            T[i, j] = const[start + 4 * i + j]
    return T


@inline
def place_into(P, T, T_tcp, with_tool, mounted, mount, scratch):
    """T = mount · P · T_tcp for a faceplate pose P (12 numbers, see faceplate_pose), the tool and the
    mount only where asked; scratch (2, 4, 4) holds the intermediate frames."""
    F = scratch[0] if with_tool or mounted else T
    for r in range(3):
        F[r, 0], F[r, 1], F[r, 2], F[r, 3] = P[3 * r], P[3 * r + 1], P[3 * r + 2], P[9 + r]
    F[3, 0], F[3, 1], F[3, 2], F[3, 3] = 0.0, 0.0, 0.0, 1.0
    if with_tool and mounted:
        G = scratch[1]
        compose_into(F, T_tcp, G)
        compose_into(mount, G, T)
    elif with_tool:
        compose_into(F, T_tcp, T)
    elif mounted:
        compose_into(mount, F, T)


#: Batch kernels work on blocks of this many poses, one row of the work buffer per quantity, so that
#: the compiler vectorises the loop over a block (a compile-time width lets it prove the rows apart).
BLOCK = 64
# Rows of the FK work buffer: the joints (rows 0-5), then the pose (rotation row by row, position).
F_POSE, F_ROWS = 6, 18


@njit
def faceplate_block(const, w):
    """faceplate_pose for the BLOCK joint vectors of the work buffer w (F_ROWS·BLOCK,), in place."""
    a1, c2, a2, c3, c4 = const[A1], const[C2], const[A2], const[C3], const[C4]
    for i in range(BLOCK):
        P = faceplate_pose(a1, c2, a2, c3, c4, w[i], w[BLOCK + i], w[2 * BLOCK + i], w[3 * BLOCK + i], w[4 * BLOCK + i],
                           w[5 * BLOCK + i])
        w[F_POSE * BLOCK + i] = P[0]
        w[(F_POSE + 1) * BLOCK + i] = P[1]
        w[(F_POSE + 2) * BLOCK + i] = P[2]
        w[(F_POSE + 3) * BLOCK + i] = P[3]
        w[(F_POSE + 4) * BLOCK + i] = P[4]
        w[(F_POSE + 5) * BLOCK + i] = P[5]
        w[(F_POSE + 6) * BLOCK + i] = P[6]
        w[(F_POSE + 7) * BLOCK + i] = P[7]
        w[(F_POSE + 8) * BLOCK + i] = P[8]
        w[(F_POSE + 9) * BLOCK + i] = P[9]
        w[(F_POSE + 10) * BLOCK + i] = P[10]
        w[(F_POSE + 11) * BLOCK + i] = P[11]


@njit
def tcp_poses_range(const, J, T_tcp, with_tool, mounted, T, lo, hi, stream):
    """T[i] = mount · faceplate(J[i]) · T_tcp for the poses lo <= i < hi of joints J (N, 6), into T (N, 4, 4),
    the tool and mount only where asked, with streaming stores when `stream`. Returns False when a joint is
    not finite."""
    mount = transform_at(const, MOUNT)
    w = np.zeros(F_ROWS * BLOCK)
    P, scratch = np.empty(12), np.empty((2, 4, 4))
    buffer = np.empty((BLOCK, 4, 4))
    flat, flat_buffer = T.reshape(-1), buffer.reshape(-1)
    check = 0.0  # x · 0 is NaN for a NaN or an infinite x: the sum stays 0 while every joint is finite
    for start in range(lo, hi, BLOCK):
        width = min(BLOCK, hi - start)
        for i in range(width):
            for j in range(6):
                w[j * BLOCK + i] = J[start + i, j]
                check += J[start + i, j] * 0.0
        faceplate_block(const, w)
        poses = buffer if stream else T[start:start + width]
        for i in range(width):
            if with_tool or mounted:
                for r in range(12):
                    P[r] = w[(F_POSE + r) * BLOCK + i]
                place_into(P, poses[i], T_tcp, with_tool, mounted, mount, scratch)
                continue
            for r in range(3):
                poses[i, r, 0] = w[(F_POSE + 3 * r) * BLOCK + i]
                poses[i, r, 1] = w[(F_POSE + 3 * r + 1) * BLOCK + i]
                poses[i, r, 2] = w[(F_POSE + 3 * r + 2) * BLOCK + i]
                poses[i, r, 3] = w[(F_POSE + 9 + r) * BLOCK + i]
            poses[i, 3, 0], poses[i, 3, 1], poses[i, 3, 2], poses[i, 3, 3] = 0.0, 0.0, 0.0, 1.0
        if stream:
            stream_out(flat, 16 * start, flat_buffer, 16 * width)
    if stream:
        store_fence()
    return check == 0.0


@njit_parallel
def tcp_poses_parallel(const, J, T_tcp, with_tool, mounted, T, stream, threads):
    """tcp_poses_range over all N poses, one range of whole blocks for each of `threads` numba threads."""
    n = J.shape[0]
    per = BLOCK * -(-n // (BLOCK * threads))
    finite = np.ones(threads, dtype=np.bool_)
    for t in numba.prange(threads):
        finite[t] = tcp_poses_range(const, J, T_tcp, with_tool, mounted, T, min(n, t * per), min(n, (t + 1) * per),
                                    stream)
    return finite.all()


@njit
def faceplate_one(const, J, mounted, T):
    """mount · faceplate(J) for one joint vector J (6,) into T (4, 4): tcp_pose without a tool, two arguments
    fewer to unbox (fk() is mostly call overhead)."""
    for j in range(6):
        if not math.isfinite(J[j]):
            return False
    P = faceplate_pose(const[A1], const[C2], const[A2], const[C3], const[C4], J[0], J[1], J[2], J[3], J[4], J[5])
    place_into(P, T, T, False, mounted, transform_at(const, MOUNT), np.empty((2, 4, 4)))
    return True


@njit
def tcp_pose(const, J, T_tcp, with_tool, mounted, T):
    """tcp_poses for one joint vector J (6,) into T (4, 4)."""
    for j in range(6):
        if not math.isfinite(J[j]):
            return False
    P = faceplate_pose(const[A1], const[C2], const[A2], const[C3], const[C4], J[0], J[1], J[2], J[3], J[4], J[5])
    place_into(P, T, T_tcp, with_tool, mounted, transform_at(const, MOUNT), np.empty((2, 4, 4)))
    return True


@expand
def wrist_centre(c4, nx, ny, nz, ox, oy, oz, ax, ay, az, px, py, pz, ref1, ref4):
    """The pose-wide part of the IK of a faceplate pose (axes n, o, a and position p): the wrist centre's
    height cz and radius rho, the front-side J1 with its cos and sin (the reference J1 on the J1 axis), and
    the cos and sin of the reference J4 (the wrist singularity keeps it)."""
    cx, cy, cz = px - c4 * ax, py - c4 * ay, pz - c4 * az
    rho = root(cx * cx + cy * cy)
    rho_safe = max(rho, SHOULDER_EPS)
    c1, s1, j1 = cx / rho_safe, cy / rho_safe, atan2(cy, cx)
    s1_ref, c1_ref = sin_cos(ref1)
    if rho < SHOULDER_EPS:
        c1, s1, j1 = c1_ref, s1_ref, ref1
    s4_ref, c4_ref = sin_cos(ref4)
    return cz, rho, c1, s1, j1, ref4, c4_ref, s4_ref


@expand
def branch_pair(a1, c2, L, cb, sb, back, down, nx, ny, nz, ox, oy, oz, ax, ay, az, cz, rho, c1f, s1f, j1f, ref4, c4_ref,
                s4_ref):
    """The branch of one shoulder side (back) and elbow (down) and its flipped twin (thesis §4.2; x and z are the
    wrist centre in the arm plane relative to J2, γ = q3 + β the elbow angle with sin γ = K, φ = −J3):
    J1..J6, the twin's J4, J5, J6, the side's distance outside the workspace, cos(q3 + β) and the signed
    wrist-centre radius. The geometry comes as numbers (see faceplate_pose)."""
    # The back side turns J1 by π: arithmetic on the side's sign, not a branch, keeps the loop vectorisable.
    side = 1.0 - 2.0 * back
    c1, s1, radial = side * c1f, side * s1f, side * rho
    x, j1 = radial - a1, j1f - back * math.copysign(math.pi, j1f)
    z = cz
    d2 = x * x + z * z
    d = root(d2)
    out_of_reach = max(max(d - (c2 + L), abs(c2 - L) - d), 0.0)
    K = min(max((d2 - (c2 * c2 + L * L)) / (2.0 * c2 * L), -1.0), 1.0)
    cos_g = (1.0 - 2.0 * down) * root(1.0 - K * K)
    inv_d2 = 1.0 / max(d2, 1e-300)
    A = c2 + L * K
    # Rows of the flange rotation seen from the shoulder plane (flange x = a, y = -o, z = n).
    u0, u1, u2 = c1 * ax + s1 * ay, -(c1 * ox + s1 * oy), c1 * nx + s1 * ny
    w0, w1 = -s1 * ax + c1 * ay, s1 * ox - c1 * oy
    B = L * cos_g
    y2, x2 = A * x - B * z, B * x + A * z
    j2 = atan2(y2, x2)
    sq2, cq2 = y2 * inv_d2, x2 * inv_d2
    # φ = q2 − q3 = q2 − γ + β = −J3 (the forearm angle below horizontal).
    c_d, s_d = cq2 * cos_g + sq2 * K, sq2 * cos_g - cq2 * K
    cphi, sphi = c_d * cb - s_d * sb, s_d * cb + c_d * sb
    j3 = atan2(-sphi, cphi)
    # M = (Rz(J1) Ry(φ))ᵀ · R_flange = Rx(−J4) Ry(−J5) Rx(−J6).
    m00 = cphi * u0 - sphi * az
    m01 = cphi * u1 + sphi * oz
    m02 = cphi * u2 - sphi * nz
    m20 = sphi * u0 + cphi * az
    m21 = sphi * u1 - cphi * oz
    sin5 = root(m01 * m01 + m02 * m02)
    j5 = -atan2(sin5, m00)
    # a = −J4 from M10 = sin a sin b and M20 = −cos a sin b; at J5 ≈ 0, a = −ref4.
    t4 = atan2(w0, -m20)
    inv_h = 1.0 / max(root(w0 * w0 + m20 * m20), WRIST_EPS)
    ca, sa = -m20 * inv_h, w0 * inv_h
    if sin5 < WRIST_EPS:
        t4, ca, sa = -ref4, c4_ref, -s4_ref
    # c = −J6 from Rx(c) = Ry(b)ᵀ Rx(a)ᵀ M, which keeps the pose exact even where a is ill-conditioned.
    t6 = atan2(sin5 * m01 + m00 * (ca * m21 - sa * w1), ca * w1 + sa * m21)
    return (j1, j2, j3, -t4, j5, -t6, math.copysign(math.pi, t4) - t4, -j5, math.copysign(math.pi, t6) - t6,
            out_of_reach, cos_g, radial)


@inline
def branches_into(const, T, ref1, ref4, joints, reach, elbow, radial):
    """The eight IK branches of one faceplate pose T (4, 4) into joints (8, 6), in slot order 4·flip + 2·back
    + down; reach (2,) gets the distance outside the workspace of the front and back sides, and elbow (8,) and
    radial (8,) the cos(q3 + β) and signed wrist-centre radius that label each slot."""
    nx, ny, nz, ox, oy, oz, ax, ay, az = T[0, 0], T[1, 0], T[2, 0], T[0, 1], T[1, 1], T[2, 1], T[0, 2], T[1, 2], T[2, 2]
    cz, rho, c1, s1, j1, ref4, c4_ref, s4_ref = wrist_centre(const[C4], nx, ny, nz, ox, oy, oz, ax, ay, az,
                                                       T[0, 3], T[1, 3], T[2, 3], ref1, ref4)
    for back in range(2):
        for down in range(2):
            b = branch_pair(const[A1], const[C2], const[FOREARM], const[COS_BETA], const[SIN_BETA], back, down,
                            nx, ny, nz, ox, oy, oz, ax, ay, az, cz, rho, c1, s1, j1, ref4, c4_ref, s4_ref)
            k = 2 * back + down
            for j in range(6):
                joints[k, j] = b[j]
                joints[4 + k, j] = b[j]
            joints[4 + k, 3], joints[4 + k, 4], joints[4 + k, 5] = b[6], b[7], b[8]
            reach[back] = b[9]
            elbow[k] = elbow[4 + k] = b[10]
            radial[k] = radial[4 + k] = b[11]


# Rows of the IK work buffer: the pose (n, o, a, p in rows 0-11), the references, the wrist centre, one branch pair,
# the eight branches and the reach of both sides.
W_REF1, W_REF4, W_CENTRE, W_PAIR, W_JOINTS, W_REACH, W_ROWS = 12, 13, 14, 22, 32, 80, 82


@njit
def ik_branches_block(const, w):
    """branches_into for the BLOCK poses of the work buffer w (W_ROWS·BLOCK,), in place."""
    a1, c2, L, cb, sb, c4 = const[A1], const[C2], const[FOREARM], const[COS_BETA], const[SIN_BETA], const[C4]
    for i in range(BLOCK):
        centre = wrist_centre(c4, w[i], w[BLOCK + i], w[2 * BLOCK + i], w[3 * BLOCK + i], w[4 * BLOCK + i],
                              w[5 * BLOCK + i], w[6 * BLOCK + i], w[7 * BLOCK + i], w[8 * BLOCK + i],
                              w[9 * BLOCK + i], w[10 * BLOCK + i], w[11 * BLOCK + i],
                              w[W_REF1 * BLOCK + i], w[W_REF4 * BLOCK + i])
        for r in range(8):
            w[(W_CENTRE + r) * BLOCK + i] = centre[r]
    for back in range(2):
        for down in range(2):
            # The pair goes to rows at fixed offsets first: with the slot's rows chosen at run time, the
            # compiler could not prove that the loop's writes miss its reads, and would not vectorise it.
            for i in range(BLOCK):
                b = branch_pair(a1, c2, L, cb, sb, back, down, w[i], w[BLOCK + i], w[2 * BLOCK + i], w[3 * BLOCK + i],
                                w[4 * BLOCK + i], w[5 * BLOCK + i], w[6 * BLOCK + i], w[7 * BLOCK + i],
                                w[8 * BLOCK + i], w[W_CENTRE * BLOCK + i], w[(W_CENTRE + 1) * BLOCK + i],
                                w[(W_CENTRE + 2) * BLOCK + i], w[(W_CENTRE + 3) * BLOCK + i],
                                w[(W_CENTRE + 4) * BLOCK + i], w[(W_CENTRE + 5) * BLOCK + i],
                                w[(W_CENTRE + 6) * BLOCK + i], w[(W_CENTRE + 7) * BLOCK + i])
                w[W_PAIR * BLOCK + i] = b[0]
                w[(W_PAIR + 1) * BLOCK + i] = b[1]
                w[(W_PAIR + 2) * BLOCK + i] = b[2]
                w[(W_PAIR + 3) * BLOCK + i] = b[3]
                w[(W_PAIR + 4) * BLOCK + i] = b[4]
                w[(W_PAIR + 5) * BLOCK + i] = b[5]
                w[(W_PAIR + 6) * BLOCK + i] = b[6]
                w[(W_PAIR + 7) * BLOCK + i] = b[7]
                w[(W_PAIR + 8) * BLOCK + i] = b[8]
                w[(W_PAIR + 9) * BLOCK + i] = b[9]
            k = 2 * back + down
            for j in range(6):
                for i in range(BLOCK):
                    w[(W_JOINTS + 6 * k + j) * BLOCK + i] = w[(W_PAIR + j) * BLOCK + i]
                    w[(W_JOINTS + 6 * (4 + k) + j) * BLOCK + i] = w[(W_PAIR + (j if j < 3 else j + 3)) * BLOCK + i]
            for i in range(BLOCK):
                w[(W_REACH + back) * BLOCK + i] = w[(W_PAIR + 9) * BLOCK + i]


@njit
def ik_branches_range(const, T, ref, joints, reach, lo, hi, stream):
    """branches_into for the poses lo <= i < hi of faceplate poses T (N, 4, 4) with references ref (N, 6) or
    (1, 6), into joints (N, 8, 6) and the per-slot out-of-reach distance reach (N, 8), with streaming stores
    when `stream`."""
    w = np.zeros(W_ROWS * BLOCK)
    buffer_joints, buffer_reach = np.empty(BLOCK * 48), np.empty(BLOCK * 8)
    flat_joints, flat_reach = joints.reshape(-1), reach.reshape(-1)
    shared = ref.shape[0] == 1
    for start in range(lo, hi, BLOCK):
        width = min(BLOCK, hi - start)
        for i in range(width):
            for c in range(4):
                for r in range(3):
                    w[(3 * c + r) * BLOCK + i] = T[start + i, r, c]
            row = 0 if shared else start + i
            w[W_REF1 * BLOCK + i], w[W_REF4 * BLOCK + i] = ref[row, 0], ref[row, 3]
        ik_branches_block(const, w)
        block_joints = buffer_joints if stream else flat_joints[48 * start:48 * (start + width)]
        block_reach = buffer_reach if stream else flat_reach[8 * start:8 * (start + width)]
        for i in range(width):
            for k in range(8):
                for j in range(6):
                    block_joints[48 * i + 6 * k + j] = w[(W_JOINTS + 6 * k + j) * BLOCK + i]
                block_reach[8 * i + k] = w[(W_REACH + ((k >> 1) & 1)) * BLOCK + i]
        if stream:
            stream_out(flat_joints, 48 * start, buffer_joints, 48 * width)
            stream_out(flat_reach, 8 * start, buffer_reach, 8 * width)
    if stream:
        store_fence()


@njit_parallel
def ik_branches_parallel(const, T, ref, joints, reach, stream, threads):
    """ik_branches_range over all N poses, one range of whole blocks for each of `threads` numba threads."""
    n = T.shape[0]
    per = BLOCK * -(-n // (BLOCK * threads))
    for t in numba.prange(threads):
        ik_branches_range(const, T, ref, joints, reach, min(n, t * per), min(n, (t + 1) * per), stream)


@njit
def ik_branches_one(const, T, ref1, ref4, joints, reach):
    """branches_into for one faceplate pose, the reach per slot (8,)."""
    side = np.empty(2)
    elbow, radial = np.empty(8), np.empty(8)
    branches_into(const, T, ref1, ref4, joints, side, elbow, radial)
    for k in range(8):
        reach[k] = side[(k >> 1) & 1]


@inline
def rigid_inverse_into(T, out):
    """out = T⁻¹ = [[Rᵀ, −Rᵀp], [0, 1]] (Modern Robotics eq. 3.64)."""
    for i in range(3):
        for j in range(3):
            out[i, j] = T[j, i]
        out[i, 3] = -(T[0, i] * T[0, 3] + T[1, i] * T[1, 3] + T[2, i] * T[2, 3])
    out[3, 0], out[3, 1], out[3, 2], out[3, 3] = 0.0, 0.0, 0.0, 1.0


@inline
def wrapped(x):
    """x − 2π·⌊x / 2π + ½⌋: the remainder of x mod 2π in [−π, π]."""
    return x - TWO_PI * math.floor(x / TWO_PI + 0.5)


@njit
def solve_ik(const, T, T_tcp, near, request, out):
    """Every solution in limits of a TCP pose T (4, 4) in the mount frame with the tool T_tcp (4, 4), sorted by
    cost against `near`, as rows of `out` (see ROW); returns their count, or a negative status. With
    NO_SOLUTION_IN_LIMITS, out[k, :6] holds branch k and out[k, 6] whether it is reachable and distinct; with
    UNREACHABLE, out[0, 0] holds the distance (m). The steps and tolerances are those of ik.ik. (Scratch is
    a few arrays, not one per quantity: each allocation costs about 50 ns, the whole solve about 1 µs.)"""
    for i in range(4):
        for j in range(4):
            if not math.isfinite(T[i, j]):
                return POSE_NOT_FINITE
    for j in range(6):
        if not math.isfinite(near[j]):
            return NEAR_NOT_FINITE
    frames = np.empty((3, 4, 4))  # tool⁻¹, mount⁻¹ · T, the faceplate target
    rigid_inverse_into(T_tcp, frames[0])
    compose_into(transform_at(const, MOUNT_INV), T, frames[1])
    compose_into(frames[1], frames[0], frames[2])
    branches = np.empty((8, 6))
    slot = np.empty((7, 8))  # reach of both sides, cos(q3 + β), radial, kept, the three CONFIG flags
    side, elbow, radial, kept = slot[0], slot[1], slot[2], slot[3]
    branches_into(const, frames[2], near[0], near[3], branches, side, elbow, radial)
    # Reachable branches, without the twins a singularity makes (the flip pair at J5 = 0, the elbow pair
    # at a stretched elbow); J2 and J5 tell twins apart cheaply, so they are compared first.
    any_kept = False
    for k in range(8):
        kept[k] = 0.0
        if side[(k >> 1) & 1] > REACH_TOL:
            continue
        twin = False
        for j in (k ^ 1, k ^ 4, k ^ 5):
            if (kept[j] == 1.0 and abs(branches[k, 1] - branches[j, 1]) < DISTINCT_TOL
                    and abs(branches[k, 4] - branches[j, 4]) < DISTINCT_TOL):
                largest = 0.0
                for m in range(6):
                    largest = max(largest, abs(wrapped(branches[k, m] - branches[j, m])))
                if largest < DISTINCT_TOL:
                    twin = True
                    break
        if not twin:
            kept[k] = 1.0
            any_kept = True
    if not any_kept:
        out[0, 0] = min(side[0], side[1])
        return UNREACHABLE
    flip, up, front = slot[4], slot[5], slot[6]
    for k in range(8):
        flip[k] = 1.0 if branches[k, 4] >= -BOUNDARY_EPS else 0.0
        up[k] = 1.0 if elbow[k] > -ELBOW_EPS else 0.0
        front[k] = 1.0 if radial[k] > -BOUNDARY_EPS else 0.0
        if request[HAS_CONFIG] == 1.0 and not (flip[k] == request[FLIP] and up[k] == request[UP]
                                               and front[k] == request[FRONT]):
            kept[k] = 0.0 if kept[k] == 0.0 else 0.5  # reachable, but not the CONFIG asked for
    # Every ±2π variant of every branch inside the box and the coupled limits, with its turns and cost: per
    # joint the values inside the box, then their combinations in the order of Limits.turn_offsets.
    n_coupled = int(const[COUPLED_COUNT])
    values = np.empty((6, 3))  # the values of each joint inside the box
    counts, digit = np.empty(6, dtype=np.int64), np.empty(6, dtype=np.int64)
    rows = np.empty((int(const[VARIANT_COUNT]) * 8, ROW))
    count = 0
    for k in range(8):
        if kept[k] != 1.0:
            continue
        combinations = 1
        for m in range(6):
            n = 0
            for turn in range(-1, 2):
                if turn != 0 and const[WIDE + m] == 0.0:
                    continue
                value = branches[k, m] + turn * TWO_PI
                if const[LOWER + m] - LIMIT_TOL <= value <= const[UPPER + m] + LIMIT_TOL:
                    values[m, n] = value
                    n += 1
            counts[m], digit[m] = n, 0
            combinations *= n
        for _ in range(combinations):
            for m in range(6):
                rows[count, m] = values[m, digit[m]]
            # The next combination: an odometer over the joints, J6 turning fastest.
            m = 5
            while m >= 0:
                digit[m] += 1
                if digit[m] < counts[m]:
                    break
                digit[m] = 0
                m -= 1
            inside = True
            for c in range(TABLES, TABLES + COUPLED_ROW * n_coupled, COUPLED_ROW):
                s = 0.0
                for m in range(6):
                    s += rows[count, m] * const[c + m]
                inside = inside and const[c + 6] - LIMIT_TOL <= s <= const[c + 7] + LIMIT_TOL
            for t, m in enumerate((0, 3, 5)):
                rows[count, ROW_TURNS + t] = math.ceil((rows[count, m] - math.pi) / TWO_PI - 1e-12)
                if request[HAS_TURNS] == 1.0:
                    inside = inside and rows[count, ROW_TURNS + t] == request[TURNS + t]
            if not inside:
                continue
            cost = 0.0
            for m in range(6):
                delta = abs(rows[count, m] - near[m])
                if request[COST] == COST_TIME:
                    cost = max(cost, delta / const[SPEED + m])
                else:
                    cost += request[WEIGHTS + m] * delta
            rows[count, ROW_COST] = cost
            rows[count, ROW_FLAGS], rows[count, ROW_FLAGS + 1], rows[count, ROW_FLAGS + 2] = flip[k], up[k], \
                front[k]
            count += 1
    # Sorted by cost into `out`: a stable insertion sort of the row numbers (ties keep the order above).
    order = np.arange(count)
    for i in range(1, count):
        j, index = i, order[i]
        while j > 0 and rows[order[j - 1], ROW_COST] > rows[index, ROW_COST]:
            order[j] = order[j - 1]
            j -= 1
        order[j] = index
    for i in range(count):
        for m in range(ROW):
            out[i, m] = rows[order[i], m]
    if count == 0:
        for k in range(8):
            for m in range(6):
                out[k, m] = branches[k, m]
            out[k, 6] = 1.0 if kept[k] > 0.0 else 0.0
        return NO_SOLUTION_IN_LIMITS
    return count
