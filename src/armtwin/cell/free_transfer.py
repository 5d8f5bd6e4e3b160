"""Collision-free and still time-optimal: the transfer's path is timed (TOPP-RA with the torque and charge
limits), checked along its samples with the spacing bound (collision.path_clearance's decision: the spheres
clear what they can, the meshes confirm the rest and the sphere-closest sample), and, when it collides or
passes closer than the cell's clearance, its free part (between the end of the straight retreat and the start of the straight
approach) is planned anew on the compiled checker (cell/planner.py), timed again and checked again on the
meshes. The straight parts stay the program's own: they are where the charge is picked and placed."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Callable

import numpy as np

from armtwin.cell.collision import CellCollision, PathClearance, accepted_clearance
from armtwin.cell.planner import PlannedPath, PlannerSettings, rrt_connect
from armtwin.cell.world import CollisionModel
from armtwin.trajectory import Trajectory

#: How many times the planner is asked again, each time with waypoints twice as dense (the timed spline then
#: stays closer to the certified path), when the timed motion comes closer than the clearance.
RETRIES = 3


@dataclass(frozen=True)
class FreeMotion:
    """The timed motion, its waypoints, its clearance along the way, and the planned path when the first one
    collided (None when the program's own path was clear)."""

    trajectory: Trajectory
    waypoints: np.ndarray
    clearance: PathClearance
    path: PlannedPath | None

    @property
    def replanned(self) -> bool:
        return self.path is not None

    def summary(self, clearance_m: float) -> TransferClearance:
        """The motion's clearance against the cell's `clearance_m`."""
        c = self.clearance
        return TransferClearance(bool(c.collision_free), c.min_clearance_m, bool(c.minimum_proven), tuple(c.pair),
                                 c.bound_m, clearance_m, bool(c.keeps(clearance_m)), self.replanned,
                                 self.path.samples if self.path is not None else 0)


@dataclass(frozen=True)
class TransferClearance:
    """What `plan transfer` reports of the motion's clearance: `min_clearance_m` the exact minimum on the meshes
    over the samples of the accepted motion (collision.accepted_clearance), `min_clearance_proven` whether it is
    proven the smallest (False only when the mesh budget ran out), `bound_m` what holds everywhere along it; the cell's required clearance and whether the
    motion keeps it (bound included); whether it was planned around the cell, and the planner's samples (0 when
    it was not)."""

    collision_free: bool
    min_clearance_m: float
    min_clearance_proven: bool
    pair: tuple[str, str]
    bound_m: float
    required_m: float
    keeps_required: bool
    replanned: bool
    planner_samples: int

    def as_dict(self) -> dict:
        return {"collision_free": self.collision_free, "min_clearance_mm": self.min_clearance_m * 1000.0,
                "min_clearance_proven": self.min_clearance_proven, "clearance_pair": list(self.pair),
                "clearance_bound_mm": self.bound_m * 1000.0, "clearance_required_mm": self.required_m * 1000.0,
                "clearance_ok": self.keeps_required, "replanned": self.replanned,
                "planner_samples": self.planner_samples}


def free_span(waypoints: np.ndarray, J_first: np.ndarray, J_last: np.ndarray) -> tuple[int, int]:
    """Indices of the waypoints nearest J_first and J_last: the free part lies between them."""
    a = int(np.argmin(np.linalg.norm(waypoints - J_first, axis=1)))
    b = int(np.argmin(np.linalg.norm(waypoints - J_last, axis=1)))
    return a, b


def collision_free_motion(world: CollisionModel, waypoints: np.ndarray, span: tuple[int, int],
                          timing: Callable[[np.ndarray], Trajectory],
                          settings: PlannerSettings | None = None) -> FreeMotion:
    """The time-optimal motion through `waypoints`, or, if it does not keep the cell's clearance, through a
    planned path in place of waypoints[span[0]:span[1] + 1]. Raises CellCollision when no plan keeps it. Each
    candidate is decided by the fast check (exact verdicts, cell/collision.py); the accepted motion's check
    carries on to the exact minimum over its samples, the figure the motion reports (accepted_clearance: the
    samples are screened once)."""
    data = world.create_data()
    trajectory = timing(waypoints)
    clearance = accepted_clearance(world, data, trajectory.J, t=trajectory.t)
    if clearance.keeps(world.clearance):
        return FreeMotion(trajectory, waypoints, clearance, None)
    settings = settings or PlannerSettings(margin_m=world.clearance)
    a, b = span
    for attempt in range(RETRIES):
        path = rrt_connect(world, waypoints[a], waypoints[b], settings)
        planned = np.vstack([waypoints[:a], path.J, waypoints[b + 1:]])
        trajectory = timing(planned)
        clearance = accepted_clearance(world, data, trajectory.J, t=trajectory.t)
        if clearance.keeps(world.clearance):
            return FreeMotion(trajectory, planned, clearance, path)
        settings = replace(settings, waypoint_m=0.5 * settings.waypoint_m, seed=settings.seed + 1)
    raise CellCollision(f"no timed path keeps the cell's {world.clearance * 1000:.0f} mm: the closest comes "
                        f"{clearance.min_clearance_m * 1000:.1f} mm from {' and '.join(clearance.pair)}",
                        clearance.pair, clearance.min_clearance_m)
