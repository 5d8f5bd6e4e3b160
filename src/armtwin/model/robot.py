"""RobotModel: the immutable constants of one arm (geometry, limits, speeds, tools, inertials).

Working state never lives here; a model is shared freely between threads and calls.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np

JOINT_NAMES = ("J1", "J2", "J3", "J4", "J5", "J6")


def frozen_array(value) -> np.ndarray:
    """A read-only float copy: a frozen model's arrays cannot be changed in place either."""
    array = np.array(value, dtype=float)
    array.setflags(write=False)
    return array


def freeze_arrays(obj, *names: str) -> None:
    """Replace the named array fields of a frozen dataclass by read-only copies."""
    for name in names:
        object.__setattr__(obj, name, frozen_array(getattr(obj, name)))


@dataclass(frozen=True)
class Geometry:
    """Ortho-parallel arm lengths (m), in the notation of the OPW parameters (Brandstötter et al. 2014)."""

    world_height: float  # c1 from the floor; WORLD sits at this height
    a1: float  # shoulder offset, J1 axis to J2 axis
    c2: float  # upper arm, J2 axis to J3 axis
    a2: float  # elbow offset, perpendicular to the forearm
    c3: float  # forearm, to the wrist centre
    c4: float  # wrist centre to faceplate
    forearm_length: float = field(init=False)  # L = |J3 axis → wrist centre| = √(a2² + c3²)
    elbow_angle: float = field(init=False)  # β = atan2(a2, c3): the elbow is stretched at q3 = π/2 − β

    def __post_init__(self):
        object.__setattr__(self, "forearm_length", math.hypot(self.a2, self.c3))
        object.__setattr__(self, "elbow_angle", math.atan2(self.a2, self.c3))


@dataclass(frozen=True)
class CoupledLimit:
    """lower ≤ coefficients · J ≤ upper on pendant joints (rad); models e.g. the J2/J3 interference."""

    name: str
    coefficients: np.ndarray
    lower: float
    upper: float
    source: str = ""

    def __post_init__(self):
        freeze_arrays(self, "coefficients")


@dataclass(frozen=True)
class Limits:
    """Pendant joint limits (rad), datasheet speeds (rad/s) and linear coupled limits."""

    lower: np.ndarray
    upper: np.ndarray
    speed: np.ndarray
    coupled: tuple[CoupledLimit, ...] = ()
    #: Every combination of 0, ±2π on the joints whose range reaches past (−π, π], shape (V, 6).
    turn_offsets: np.ndarray = field(init=False)

    def __post_init__(self):
        freeze_arrays(self, "lower", "upper", "speed")
        wide = (self.lower < -math.pi - 1e-12) | (self.upper > math.pi + 1e-12)
        choices = [(-2.0 * math.pi, 0.0, 2.0 * math.pi) if w else (0.0,) for w in wide]
        object.__setattr__(self, "turn_offsets", frozen_array(list(itertools.product(*choices))))

    def within(self, J: np.ndarray, tol: float = 1e-9) -> np.ndarray:
        """Mask (...,) of pendant joint vectors inside every limit."""
        J = np.asarray(J, dtype=float)
        return np.all((J >= self.lower - tol) & (J <= self.upper + tol), axis=-1) & self.within_coupled(J, tol)

    def within_coupled(self, J: np.ndarray, tol: float = 1e-9) -> np.ndarray:
        """Mask (...,) of pendant joint vectors inside the coupled limits."""
        J = np.asarray(J, dtype=float)
        ok = np.ones(J.shape[:-1], dtype=bool)
        for c in self.coupled:
            s = J @ c.coefficients
            ok &= (s >= c.lower - tol) & (s <= c.upper + tol)
        return ok

    def violations(self, J: np.ndarray, tol: float = 1e-9) -> list[str]:
        """Human-readable list of the limits one joint vector breaks (degrees)."""
        J = np.asarray(J, dtype=float)
        out = []
        for i, name in enumerate(JOINT_NAMES):
            if J[i] < self.lower[i] - tol or J[i] > self.upper[i] + tol:
                out.append(f"{name} = {np.degrees(J[i]):.3f} deg outside "
                           f"[{np.degrees(self.lower[i]):.1f}, {np.degrees(self.upper[i]):.1f}]")
        for c in self.coupled:
            s = float(J @ c.coefficients)
            if s < c.lower - tol or s > c.upper + tol:
                out.append(f"{c.name}: {np.degrees(s):.3f} deg outside "
                           f"[{np.degrees(c.lower):.1f}, {np.degrees(c.upper):.1f}]")
        return out


@dataclass(frozen=True)
class Tool:
    """A tool (UT): TCP frame in the faceplate frame, and its mass properties (SI)."""

    name: str
    T_faceplate_tcp: np.ndarray
    mass: float = 0.0
    com: np.ndarray = field(default_factory=lambda: np.zeros(3))
    inertia: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))
    description: str = ""

    def __post_init__(self):
        freeze_arrays(self, "T_faceplate_tcp", "com", "inertia")


@dataclass(frozen=True)
class LinkInertial:
    """Mass (kg), centre of mass (m) and inertia about it (kg·m²) in a URDF link frame."""

    name: str
    mass: float
    com: np.ndarray
    inertia: np.ndarray

    def __post_init__(self):
        freeze_arrays(self, "com", "inertia")


@dataclass(frozen=True)
class Drives:
    """Per-joint drive constants on the pendant joints: motor torque limits (N·m), joint acceleration limits
    (rad/s²), reflected rotor inertia (armature, kg·m², on the serial joint as pinocchio adds it), and friction
    τ_f = F_c·tanh(J̇/v_s) + F_v·J̇ (N·m, N·m·s/rad, rad/s). FANUC publishes none of these: the shipped values
    are assumptions."""

    torque_limit: np.ndarray
    acceleration: np.ndarray
    armature: np.ndarray
    coulomb: np.ndarray
    viscous: np.ndarray
    smoothing_velocity: float
    source: str = "assumed"

    def __post_init__(self):
        freeze_arrays(self, "torque_limit", "acceleration", "armature", "coulomb", "viscous")


@dataclass(frozen=True)
class RobotModel:
    """One arm's constants. Joint arguments of every armtwin API are pendant joints in rad."""

    name: str
    title: str
    geometry: Geometry
    limits: Limits
    poses: dict[str, np.ndarray]
    tools: dict[str, Tool]
    T_mount: np.ndarray  # robot WORLD frame in the user's reference frame
    drives: Drives
    inertials: tuple[LinkInertial, ...] = ()
    payload_kg: float | None = None
    reach_m: float | None = None
    tcp_speed: float | None = None  # maximum TCP speed of L/C motion (m/s)
    source: str = ""
    inertia_source: str = ""  # where the link inertials come from, or the assumption they rest on
    mounted: bool = field(init=False)  # False when T_mount is the identity

    def __post_init__(self):
        freeze_arrays(self, "T_mount")
        object.__setattr__(self, "poses", {name: frozen_array(J) for name, J in self.poses.items()})
        object.__setattr__(self, "mounted", not np.array_equal(self.T_mount, np.eye(4)))

    def tool(self, name: str | None) -> Tool | None:
        """The named tool, or None for the bare faceplate."""
        if name is None:
            return None
        if name not in self.tools:
            known = ", ".join(sorted(self.tools)) or "none"
            raise KeyError(f"robot {self.name} has no tool {name!r} (known: {known})")
        return self.tools[name]
