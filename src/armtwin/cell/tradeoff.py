"""Speed against acceleration against temperature: the hot transfer planned under a range of limits on the
charge's acceleration, each with the charge's temperature when the press closes (cell/thermal.py).

A gentler transfer loses less material (thesis §1.3) but takes longer, so the charge arrives cooler. The
exposure around the transfer (the dwell in the gripper before it, the time in the mould until the press has
closed after it) is the cell's cycle's (cell/cycle.py); only the transfer's own motion changes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armtwin.cell.model import Cell
from armtwin.cell.thermal import Exposure, cool
from armtwin.errors import InputError
from armtwin.kinematics import jacobian

#: Acceleration limits on the charge the curve is drawn at, m/s².
DEFAULT_LIMITS = (0.5, 0.75, 1.0, 1.5, 2.0, 3.0, 5.0, 7.5, 10.0, 15.0)


@dataclass(frozen=True)
class TradeoffPoint:
    accel_limit_m_s2: float
    duration_s: float
    peak_accel_m_s2: float
    close_temperature_C: float
    surface_close_temperature_C: float

    def as_dict(self) -> dict:
        return dict(self.__dict__)


@dataclass(frozen=True)
class Tradeoff:
    """The curve, the minimum press-close temperature it is judged against, the charge's acceleration limit,
    and the two choices on it: the fastest within the limit and the gentlest that still arrives hot enough."""

    points: tuple[TradeoffPoint, ...]
    min_close_temperature_C: float
    accel_limit_m_s2: float
    fastest: TradeoffPoint | None
    gentlest: TradeoffPoint | None

    def as_dict(self) -> dict:
        return {"points": [p.as_dict() for p in self.points], "min_close_temperature_C": self.min_close_temperature_C,
                "accel_limit_m_s2": self.accel_limit_m_s2,
                "fastest_within_limits": self.fastest.as_dict() if self.fastest else None,
                "gentlest_meeting_min_close": self.gentlest.as_dict() if self.gentlest else None}


@dataclass(frozen=True)
class Surroundings:
    """The exposure outside the transfer's motion, from the cycle: s in the gripper before the transfer moves,
    s in the mould from the release to the press closed."""

    before_s: float
    after_s: float


def cycle_surroundings(cycle) -> Surroundings:
    """From a run cycle: the grip to the first motion after it, and the release to the press closed."""
    charge = cycle.charge
    if charge is None:
        raise InputError("the cell has no [thermal] table: no charge temperature to trade against")
    first_move = min(a.start_s for a in cycle.activities if a.resource == "robot" and a.kind == "motion"
                     and a.start_s >= charge.grip_s)
    return Surroundings(first_move - charge.grip_s, charge.close_s - charge.release_s)


def transfer_exposure(traj, dyn, surroundings: Surroundings) -> Exposure:
    """Still in the gripper, then the transfer at its TCP speed, then still in the mould until the close."""
    jac = jacobian(dyn.robot, traj.J, dyn.tool)
    speed = np.linalg.norm(np.einsum("nij,nj->ni", jac, traj.J_dot)[:, :3], axis=1)
    b, d = surroundings.before_s, traj.duration
    t = np.concatenate([[0.0], b + traj.t, [b + d + surroundings.after_s]])
    v = np.concatenate([[0.0], speed, [0.0]])
    return Exposure(t, v, t >= b + d)


def transfer_tradeoff(cell: Cell, surroundings: Surroundings, limits=DEFAULT_LIMITS,
                      min_close_temperature_C: float | None = None) -> Tradeoff:
    """Plan the transfer at each acceleration limit (TOPP-RA, cell/transfer.py) and cool the charge along it."""
    from armtwin.cell.transfer import plan_hot_transfer

    if cell.thermal is None:
        raise InputError(f"cell {cell.name} has no [thermal] table: no charge temperature to trade against")
    t_min = cell.thermal.min_close_temperature_C if min_close_temperature_C is None else float(min_close_temperature_C)
    points = []
    for a in sorted(limits):
        plan = plan_hot_transfer(cell, a)
        cooling = cool(cell.thermal, transfer_exposure(plan.optimal, plan.dyn, surroundings))
        points.append(TradeoffPoint(a, plan.summary.duration_s, plan.summary.peak_payload_accel_m_s2,
                                    cooling.final_C, cooling.final_surface_C))
    within = [p for p in points if p.peak_accel_m_s2 <= cell.charge_accel_limit * (1 + 1e-6)]
    hot = [p for p in within if p.surface_close_temperature_C >= t_min]
    fastest = min(hot, key=lambda p: p.duration_s) if hot else None
    gentlest = min(hot, key=lambda p: p.peak_accel_m_s2) if hot else None
    return Tradeoff(tuple(points), t_min, cell.charge_accel_limit, fastest, gentlest)
