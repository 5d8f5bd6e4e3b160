"""FANUC CONFIG strings, e.g. 'N U T, 0, 0, 0', and the rules that label joint vectors with them.

These are the only rules armtwin uses for configurations (docs: ik-anchors §4, onerobotics.com):
- wrist: N (no flip) when J5 < 0, else F;
- elbow: U when cos(q3 + β) > 0 with q3 = J3 + J2 the serial joint and β = atan2(a2, c3); the zero pose is U;
- base: T (front) when the wrist centre lies in front of the J1 axis, B (back) otherwise;
- turns of J1, J4, J6: 0 for (−180°, 180°], +1 for (180°, 540°], −1 for (−540°, −180°].
At a boundary (J5 = 0, a stretched elbow, the wrist centre on the J1 axis) both labels name the same pose;
the rules give F, U and T there. FANUC's documents do not confirm the U/D and J5 = 0 edges.
"""

from __future__ import annotations

import math
import re
from typing import NamedTuple

import numpy as np

from armtwin.errors import InputError
from armtwin.kinematics._xp import SCALAR, VECTOR
from armtwin.model.robot import Geometry

#: Joints whose turn numbers a CONFIG string carries (0-based indices of J1, J4, J6).
TURN_JOINTS = (0, 3, 5)
#: Values within this of a label boundary take the boundary's label (F, U, T).
BOUNDARY_EPS = 1e-9
#: The elbow angle is only √ε-conditioned at a stretched elbow, so its boundary is wider.
ELBOW_EPS = 1e-7

_CONFIG_RE = re.compile(
    r"^\s*'?\s*([NF])\s*([UD])\s*([TB])\s*(?:,?\s*(-?\d+)\s*,?\s*(-?\d+)\s*,?\s*(-?\d+))?\s*'?\s*$", re.I)


class Config(NamedTuple):
    """A FANUC configuration: wrist flip, elbow, base side and the turn numbers of J1, J4, J6."""

    flip: bool
    up: bool
    front: bool
    turns: tuple[int, int, int] | None = (0, 0, 0)

    def __str__(self) -> str:
        flags = f"{'F' if self.flip else 'N'} {'U' if self.up else 'D'} {'T' if self.front else 'B'}"
        return flags if self.turns is None else f"{flags}, {self.turns[0]}, {self.turns[1]}, {self.turns[2]}"

    @classmethod
    def parse(cls, text: str) -> "Config":
        """Parse 'N U T, 0, 0, 0', 'NUT 0 0 0' or just 'N U T' (any turns)."""
        m = _CONFIG_RE.match(text)
        if not m:
            raise InputError(f"CONFIG {text!r} not understood: expected e.g. 'N U T, 0, 0, 0' "
                             "(N|F, U|D, T|B, then the turn numbers of J1, J4, J6)")
        flip, elbow, base = (g.upper() for g in m.groups()[:3])
        turns = None if m.group(4) is None else tuple(int(m.group(i)) for i in (4, 5, 6))
        return cls(flip == "F", elbow == "U", base == "T", turns)


def turn_number(xp, angle):
    """0 for (−π, π], +1 for (π, 3π], −1 for (−3π, −π]."""
    return xp.ceil((angle - math.pi) / (2.0 * math.pi) - 1e-12)


def flags(J5, cos_elbow, radial):
    """(flip, up, front) from J5, cos(q3 + β) and the wrist centre's signed distance from the J1 axis."""
    return J5 >= -BOUNDARY_EPS, cos_elbow > -ELBOW_EPS, radial > -BOUNDARY_EPS


def labels(xp, g: Geometry, J1, J2, J3, J4, J5, J6):
    """(flip, up, front, t1, t4, t6) of pendant joints, for floats (xp=SCALAR) or arrays (xp=VECTOR)."""
    return (*flags(J5, xp.cos(J3 + J2 + g.elbow_angle), wrist_radial(xp, g, J2, J3)),
            turn_number(xp, J1), turn_number(xp, J4), turn_number(xp, J6))


def config_of(g: Geometry, J) -> Config:
    """The CONFIG of one pendant joint vector (rad)."""
    flip, up, front, t1, t4, t6 = labels(SCALAR, g, *(float(x) for x in J))
    return Config(flip, up, front, (int(t1), int(t4), int(t6)))


def configs_of(g: Geometry, J: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Batch labels of (N, 6) pendant joints: flip, up, front masks (N,) and turns (N, 3)."""
    J = np.asarray(J, dtype=float)
    flip, up, front, t1, t4, t6 = labels(VECTOR, g, *np.moveaxis(J, -1, 0))
    return flip, up, front, np.stack([t1, t4, t6], axis=-1).astype(int)


def wrist_radial(xp, g: Geometry, J2, J3):
    """Signed distance (m) of the wrist centre from the J1 axis, in the arm's plane (positive in front)."""
    return g.a1 + g.c2 * xp.sin(J2) + g.c3 * xp.cos(J3) - g.a2 * xp.sin(J3)
