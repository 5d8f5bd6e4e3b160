"""Closed-form inverse kinematics of the ortho-parallel arm with a spherical wrist (thesis §4.2).

The eight branches come from the wrist centre (two shoulder sides T/B, two elbows U/D) and the wrist
(no flip N / flip F). Slot k = 4·flip + 2·back + down, so slot 0 is 'N U T' and slot 4 'F U T'.
The solver never returns NaN: square-root and arcsine arguments are clamped, an out-of-reach branch is
flagged with its distance, and at the singularities
- J5 = 0: J4 keeps its reference value and J6 takes the rest;
- wrist centre on the J1 axis: J1 keeps its reference value;
- stretched or folded elbow: both elbow branches return the limiting solution.
All public joints are pendant joints (rad). The algorithm runs compiled (kernels.py: wrist_centre and
branch_pair, whose comments give the geometry: x and z are the wrist centre in the arm plane relative to J2;
γ = q3 + β is the elbow angle with sin γ = K).
"""

from __future__ import annotations

import math
import threading
from typing import NamedTuple

import numpy as np

from armtwin.errors import InputError, NoSolutionInLimits, Unreachable
from armtwin.kinematics import kernels
from armtwin.kinematics.config import Config, config_of, configs_of
from armtwin.kinematics.fk import tool_transform
from armtwin.kinematics.kernels import REACH_TOL, Constants, as_kernel_array
from armtwin.model.robot import RobotModel, Tool
from armtwin.spatial import inverse

#: Batch IK works on chunks of this many poses, which keep the temporaries in cache.
CHUNK = 4096
TWO_PI = 2.0 * math.pi
#: What ik() passes to the kernel when no tool is given, and as `near` by default
#: (Writeable, as every kernel argument, see kernels.as_kernel_array; nothing writes to them.)
_NO_TOOL = np.eye(4)
_ZERO_JOINTS = np.zeros(6)
_ZERO_REF = np.zeros((1, 6))
#: The solver's request for the default cost: "distance" with unit weights, any CONFIG.
_DEFAULT_REQUEST = np.zeros(kernels.REQUEST)
_DEFAULT_REQUEST[kernels.WEIGHTS:] = 1.0
_THREAD = threading.local()


class Solution(NamedTuple):
    """One IK solution: pendant joints (rad), its CONFIG and its cost against the reference joints."""

    joints: np.ndarray
    config: Config
    cost: float


class Solutions:
    """The IK solutions of one pose, best first, held as arrays: joints (M, 6), costs (M,),
    flags (M, 3) of (flip, up, front) and turns (M, 3) of J1, J4, J6. Indexing gives a Solution."""

    def __init__(self, joints: np.ndarray, costs: np.ndarray, flags: np.ndarray, turns: np.ndarray):
        table = np.empty((len(costs), kernels.ROW))
        table[:, :6], table[:, kernels.ROW_COST] = joints, costs
        table[:, kernels.ROW_FLAGS:kernels.ROW_TURNS], table[:, kernels.ROW_TURNS:] = flags, turns
        self._table = table

    @classmethod
    def of_table(cls, table: np.ndarray) -> "Solutions":
        """Solutions from the solver's rows (kernels.ROW layout), without a copy."""
        solutions = cls.__new__(cls)
        solutions._table = table
        return solutions

    @property
    def joints(self) -> np.ndarray:
        return self._table[:, :6]

    @property
    def costs(self) -> np.ndarray:
        return self._table[:, kernels.ROW_COST]

    @property
    def flags(self) -> np.ndarray:
        return self._table[:, kernels.ROW_FLAGS:kernels.ROW_TURNS] > 0.5

    @property
    def turns(self) -> np.ndarray:
        return self._table[:, kernels.ROW_TURNS:].astype(int)

    def __len__(self) -> int:
        return len(self._table)

    def __getitem__(self, i: int) -> Solution:
        row = self._table[i]
        flip, up, front, t1, t4, t6 = row[kernels.ROW_FLAGS:].tolist()
        return Solution(row[:6], Config(flip > 0.5, up > 0.5, front > 0.5, (int(t1), int(t4), int(t6))),
                        float(row[kernels.ROW_COST]))

    def __iter__(self):
        return (self[i] for i in range(len(self)))

    @property
    def best(self) -> Solution:
        """The lowest-cost solution."""
        return self[0]

    @property
    def configs(self) -> list[Config]:
        """The CONFIG of every solution, in order."""
        return [s.config for s in self]


def faceplate_target(model: RobotModel, T, tool: Tool | None = None, T_tool=None) -> np.ndarray:
    """The faceplate pose in WORLD that puts the TCP at T (given in the mount frame): mount⁻¹ · T · tool⁻¹."""
    T = np.asarray(T, dtype=float)
    if T.shape[-2:] != (4, 4) or not np.isfinite(T.sum()):
        raise InputError(f"a pose must be a finite 4x4 transform, got shape {T.shape}")
    if model.mounted:
        T = inverse(model.T_mount) @ T
    if tool is not None:
        T = T @ inverse(tool.T_faceplate_tcp)
    if T_tool is not None:
        T = T @ inverse(np.asarray(T_tool, dtype=float))
    return T


def ik_branches(model: RobotModel, T_face, ref=None, out=None) -> tuple[np.ndarray, np.ndarray]:
    """All eight raw branches of N faceplate poses (N, 4, 4) in WORLD: joints (N, 8, 6) in (−π, π] and
    the out-of-reach distance (N, 8) in m (0 for a reachable branch). `ref` (N, 6) or (6,) gives J1 and J4
    at the shoulder and wrist singularities (default 0). `out`, the (joints, reach) of an earlier call with
    the same N, is written instead of new arrays (at 10⁶ poses, new arrays cost more in page faults than the
    solve). A large batch runs on every numba thread. One pose (4, 4) returns (8, 6) and (8,)."""
    T_face = as_kernel_array(T_face)
    const = Constants.of(model).array
    if T_face.shape == (4, 4):
        joints, reach = np.empty((8, 6)), np.empty(8)
        ref1, ref4 = (0.0, 0.0) if ref is None else (float(ref[0]), float(ref[3]))
        kernels.ik_branches_one(const, T_face, ref1, ref4, joints, reach)
        return joints, reach
    T_face = T_face.reshape(-1, 4, 4)
    n = T_face.shape[0]
    ref = _ZERO_REF if ref is None else as_kernel_array(np.reshape(ref, (-1, 6)))
    if ref.shape[0] not in (1, n):
        raise InputError(f"ref must be shaped (6,) or ({n}, 6), got {ref.shape}")
    joints, reach = (np.empty((n, 8, 6)), np.empty((n, 8))) if out is None else _branch_outputs(out, n)
    threads = kernels.threads_for(n)
    if threads > 1:
        kernels.ik_branches_parallel(const, T_face, ref, joints, reach, kernels.stream_for(joints), threads)
    else:
        kernels.ik_branches_range(const, T_face, ref, joints, reach, 0, n, kernels.stream_for(joints))
    return joints, reach


def _branch_outputs(out, n: int) -> tuple[np.ndarray, np.ndarray]:
    """`out` checked as the (joints (N, 8, 6), reach (N, 8)) of an earlier ik_branches call."""
    joints, reach = out if isinstance(out, tuple) and len(out) == 2 else (None, None)
    for array, shape in ((joints, (n, 8, 6)), (reach, (n, 8))):
        if not (isinstance(array, np.ndarray) and array.shape == shape and array.dtype == float
                and array.flags.c_contiguous and array.flags.aligned and array.flags.writeable):
            raise InputError(f"out must be the (joints, reach) of an earlier call with N = {n}: C-contiguous "
                             f"float arrays shaped ({n}, 8, 6) and ({n}, 8)")
    return joints, reach


def ik(model: RobotModel, T, tool: Tool | None = None, T_tool=None, near=None,
       config: Config | str | None = None, cost: str = "distance", weights=None) -> Solutions:
    """Every solution inside the joint limits for a TCP pose T (4x4, WORLD, m), best first.

    Each of the eight branches is expanded by its ±2π variants (J1, J4, J6 turns, and J3 where its range
    exceeds 360°), kept if it satisfies every limit, labelled with its CONFIG and scored against `near`
    (the current joints, default zero) by `cost`: "distance" (thesis eq. 4.37, `weights` k_i) or "time"
    (max |ΔJ_i| / v_i with the datasheet speeds). A `config` keeps only the solutions that match it.
    Raises Unreachable with the distance, or NoSolutionInLimits when every solution breaks a limit.
    The work is one compiled call (kernels.solve_ik).
    """
    T = as_kernel_array(T)
    if T.shape != (4, 4):
        raise InputError(f"a pose must be a finite 4x4 transform, got shape {T.shape}")
    near = _ZERO_JOINTS if near is None else as_kernel_array(near)
    if near.shape != (6,):
        raise InputError(f"near must be 6 finite joint values, got {near.shape}")
    wanted = Config.parse(config) if isinstance(config, str) else config
    request = _DEFAULT_REQUEST if wanted is None and cost == "distance" and weights is None else \
        _request(wanted, cost, weights)
    T_tcp = _NO_TOOL if tool is None and T_tool is None else tool_transform(tool, T_tool)
    constants = Constants.of(model)
    out = _solver_rows(constants.max_solutions)
    count = kernels.solve_ik(constants.array, T, T_tcp, near, request, out)
    if count >= 0:
        return Solutions.of_table(out[:count].copy())
    if count == kernels.POSE_NOT_FINITE:
        raise InputError(f"a pose must be a finite 4x4 transform, got shape {T.shape}")
    if count == kernels.NEAR_NOT_FINITE:
        raise InputError(f"near must be 6 finite joint values, got {near.shape}")
    if count == kernels.UNREACHABLE:
        raise Unreachable(out[0, 0], "the wrist centre lies outside the arm's reach")
    branches, reachable = out[:8, :6], [k for k in range(8) if out[k, 6] > 0.5]
    raise NoSolutionInLimits(_no_solution_message(model, branches, reachable, wanted))


def _solver_rows(rows: int) -> np.ndarray:
    """This thread's buffer for the solver's rows. Reused rather than allocated: the solutions are copied
    out (a few hundred bytes), while a fresh buffer of the most a pose can have costs a page fault or two."""
    buffer = getattr(_THREAD, "rows", None)
    if buffer is None or len(buffer) < rows:
        buffer = _THREAD.rows = np.empty((rows, kernels.ROW))
    return buffer


def _request(wanted: Config | None, cost: str, weights) -> np.ndarray:
    """The solver's request (kernels.REQUEST layout) for a cost, a CONFIG filter and distance weights."""
    if cost not in ("distance", "time"):
        raise InputError(f"cost must be 'distance' or 'time', got {cost!r}")
    request = np.zeros(kernels.REQUEST)
    request[kernels.COST] = kernels.COST_TIME if cost == "time" else kernels.COST_DISTANCE
    request[kernels.WEIGHTS:] = 1.0 if weights is None else np.broadcast_to(np.asarray(weights, float), (6,))
    if wanted is not None:
        request[kernels.HAS_CONFIG:kernels.HAS_TURNS] = 1.0, wanted.flip, wanted.up, wanted.front
        if wanted.turns is not None:
            request[kernels.HAS_TURNS] = 1.0
            request[kernels.TURNS:kernels.TURNS + 3] = wanted.turns
    return request


def _costs(model: RobotModel, joints: np.ndarray, near: np.ndarray, cost: str, weights) -> np.ndarray:
    """Cost of each row of joints (M, 6) against near: "distance" Σ k_i |ΔJ_i| (thesis eq. 4.37) or
    "time" max_i |ΔJ_i| / v_i with the datasheet speeds (the improvement the thesis proposes, §4.2.5)."""
    delta = np.abs(joints - near)
    if cost == "distance":
        return delta.sum(axis=-1) if weights is None else delta @ np.broadcast_to(np.asarray(weights, float), (6,))
    if cost == "time":
        return (delta / model.limits.speed).max(axis=-1)
    raise InputError(f"cost must be 'distance' or 'time', got {cost!r}")


def _no_solution_message(model, branches, reachable, wanted) -> str:
    """Explain why no solution survived: the limits each reachable branch breaks, or the CONFIG filter."""
    if wanted is not None:
        return f"no solution inside the joint limits has CONFIG '{wanted}'"
    reasons = []
    for k in reachable:
        label = config_of(model.geometry, branches[k])
        broken = model.limits.violations(np.array(branches[k]))
        reasons.append(f"{str(label).split(',')[0]}: {'; '.join(broken) or 'coupled limit'}")
    return "the pose is reachable but every solution breaks a joint limit (" + " | ".join(reasons) + ")"


def ik_batch(model: RobotModel, T, tool: Tool | None = None, T_tool=None, near=None,
             config: Config | str | None = None, cost: str = "distance", weights=None) -> tuple[np.ndarray, np.ndarray]:
    """One solution per pose for N TCP poses (N, 4, 4): the best by `cost` against `near` (N, 6) or (6,).

    Each branch takes, joint by joint, the 2π variant nearest to `near` that fits the box limits; branches
    that break a coupled limit or differ from `config` drop out. Returns joints (N, 6) and a mask ok (N,);
    rows without a solution hold `near`.
    """
    T_face = faceplate_target(model, np.asarray(T, dtype=float).reshape(-1, 4, 4), tool, T_tool)
    n = T_face.shape[0]
    near = np.broadcast_to(np.zeros(6) if near is None else np.asarray(near, dtype=float), (n, 6))
    wanted = Config.parse(config) if isinstance(config, str) else config
    out = np.array(near, copy=True)
    ok = np.zeros(n, dtype=bool)
    for lo in range(0, n, CHUNK):
        hi = min(lo + CHUNK, n)
        out[lo:hi], ok[lo:hi] = _choose(model, T_face[lo:hi], near[lo:hi], wanted, cost, weights)
    return out, ok


def _choose(model, T_face, near, wanted, cost, weights):
    """Best branch per pose of one chunk (see ik_batch)."""
    raw, reach = ik_branches(model, T_face, ref=near)
    lower, upper = model.limits.lower, model.limits.upper
    ref = near[:, None, :]
    centre = raw + TWO_PI * np.round((ref - raw) / TWO_PI)
    candidates = centre[..., None] + TWO_PI * np.array([0.0, -1.0, 1.0])
    inside = (candidates >= lower[:, None] - 1e-9) & (candidates <= upper[:, None] + 1e-9)
    distance = np.where(inside, np.abs(candidates - ref[..., None]), np.inf)
    pick = np.argmin(distance, axis=-1)
    joints = np.take_along_axis(candidates, pick[..., None], axis=-1)[..., 0]
    valid = (reach <= REACH_TOL) & np.all(np.take_along_axis(inside, pick[..., None], -1)[..., 0], axis=-1)
    valid &= model.limits.within_coupled(joints)
    if wanted is not None:
        flip, up, front, turns = configs_of(model.geometry, joints)
        valid &= (flip == wanted.flip) & (up == wanted.up) & (front == wanted.front)
        if wanted.turns is not None:
            valid &= np.all(turns == np.array(wanted.turns), axis=-1)
    costs = np.where(valid, _costs(model, joints, ref, cost, weights), np.inf)
    best = np.argmin(costs, axis=1)
    rows = np.arange(len(best))
    ok = valid[rows, best]
    return np.where(ok[:, None], joints[rows, best], near), ok
