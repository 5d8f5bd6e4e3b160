"""Where to put the robot: a reachability and manipulability map of the cell's positions over the floor, and the
base position and yaw within a floor area that minimise the cycle the robot runs, subject to reach (with the
cell's CONFIG), the joint limits, collision with the stations and the cell's clearance (the thesis placed its
robot by hand in Visual Components).

The search is coarse, then fine. Every candidate of the grid is measured on a stand-in: the sum of the
time-optimal synchronised joint moves (each joint's trapezoid at its datasheet speed and drive acceleration;
the slowest joint sets the time) through the cell's positions in the order of the file (the order the thesis's
program visits them), back to the first, with every position reachable and clear. The `refine` best of them
and the file's placement are then measured on the planned cycle (`planned_cycle`): the hot transfer as
`plan transfer` plans it (TOPP-RA under the joint, torque, TCP-speed and charge limits, collision-free around
the cell), and every other move of the tour timed by TOPP-RA under the same limits, each checked along its
motion against the cell's clearance; the best base is the one with the shortest planned cycle. A candidate base
is a transform T_world_robot of the robot's WORLD in the cell's WORLD (x, y on the floor, yaw about the
vertical); the cell is then seen from the moved robot (`moved_cell`), so every other part of armtwin works on
it unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import pinocchio as pin

from armtwin.cell.collision import compute_distances
from armtwin.cell.model import Cell
from armtwin.cell.spheres import sphere_clearance
from armtwin.cell.world import CollisionModel, cell_world
from armtwin.errors import ArmtwinError, InputError
from armtwin.kinematics import ik_batch, jacobian, manipulability
from armtwin.model.robot import RobotModel


@dataclass(frozen=True)
class Placement:
    """One candidate base: offset (m) and yaw (rad) from where the cell file has the robot; whether every
    position is reachable and clear; the stand-in cycle (s), the smallest manipulability over the positions,
    the smallest clearance over them (m, exact), and how many positions are reachable. A refined candidate also
    has its planned cycle and hot transfer (s) and the smallest clearance along the planned moves (m); `why`
    says what fails."""

    x_m: float
    y_m: float
    yaw_rad: float
    feasible: bool
    cycle_s: float
    min_manipulability: float
    min_clearance_m: float
    reachable: int
    why: str = ""
    planned_cycle_s: float | None = None
    transfer_s: float | None = None
    planned_clearance_m: float | None = None

    @property
    def refined(self) -> bool:
        return self.planned_cycle_s is not None

    def as_dict(self) -> dict:
        """JSON: mm and deg; a value that was not measured or cannot be (out of reach, no plan) is null."""
        def value(v, scale=1.0):
            return float(v) * scale if v is not None and np.isfinite(v) else None

        return {"x_mm": float(self.x_m) * 1000.0, "y_mm": float(self.y_m) * 1000.0,
                "yaw_deg": float(np.degrees(self.yaw_rad)), "feasible": self.feasible, "cycle_s": value(self.cycle_s),
                "min_manipulability": float(self.min_manipulability),
                "min_clearance_mm": value(self.min_clearance_m, 1000.0), "reachable": self.reachable, "why": self.why,
                "planned_cycle_s": value(self.planned_cycle_s), "transfer_s": value(self.transfer_s),
                "planned_min_clearance_mm": value(self.planned_clearance_m, 1000.0)}


def base_transform(x: float, y: float, yaw: float) -> np.ndarray:
    """T_world_robot: the robot's WORLD moved by (x, y) on the floor and turned by yaw about the vertical."""
    c, s = np.cos(yaw), np.sin(yaw)
    T = np.eye(4)
    T[:2, :2] = [[c, -s], [s, c]]
    T[:2, 3] = x, y
    return T


def moved_cell(cell: Cell, T_world_robot: np.ndarray) -> Cell:
    """The cell as the robot placed at T_world_robot sees it: positions, obstacles, zones in its WORLD."""
    T_robot_world = np.linalg.inv(T_world_robot)
    positions = {k: T_robot_world @ v for k, v in cell.positions.items()}
    g = cell.geometry
    obstacles = tuple(replace(b, T_frame_body=T_robot_world @ b.T_frame_body) for b in g.obstacles)
    stations = tuple(replace(s, zone=replace(s.zone, T_frame_body=T_robot_world @ s.zone.T_frame_body))
                     if s.zone is not None else s for s in cell.stations)
    return replace(cell, positions=positions, geometry=replace(g, obstacles=obstacles), stations=stations,
                   T_uframe=T_robot_world @ cell.T_uframe)


def placed(world: CollisionModel, T_world_robot: np.ndarray) -> CollisionModel:
    """The collision world with the robot moved to T_world_robot: the obstacles' placements in the robot's
    frame change (exact and sphere model alike), the arm's do not."""
    delta = np.linalg.inv(T_world_robot) @ world.T_world_robot
    geom = world.geom.copy()
    n_obstacles = len(world.names) - world.n_arm
    move = pin.SE3(delta[:3, :3], delta[:3, 3])
    for k in range(world.n_arm, len(world.names)):
        geom.geometryObjects[k].placement = move * world.geom.geometryObjects[k].placement
    T_ow = world.spheres.T_obstacle_world.copy()
    T_ow[:n_obstacles] = T_ow[:n_obstacles] @ np.linalg.inv(delta)
    T_ow.setflags(write=False)
    return replace(world, geom=geom, T_world_robot=np.asarray(T_world_robot, float),
                   spheres=replace(world.spheres, T_obstacle_world=T_ow))


def move_time(distance: np.ndarray, speed: np.ndarray, accel: np.ndarray) -> np.ndarray:
    """Rest-to-rest trapezoid (triangle when short) time for each joint: d/v + v/a, or 2√(d/a)."""
    long = distance >= speed ** 2 / accel
    return np.where(long, distance / speed + speed / accel, 2.0 * np.sqrt(distance / accel))


def evaluate(cell: Cell, world: CollisionModel, x: float, y: float, yaw: float, names: list[str]) -> Placement:
    """One candidate base (module docstring)."""
    robot = world.robot
    tool = world.tool
    T = base_transform(x, y, yaw) @ world.T_world_robot
    T_robot_world = np.linalg.inv(T)
    poses = np.array([T_robot_world @ cell.positions[n] for n in names])
    J, ok = ik_batch(robot, poses, tool=tool, config=cell.config)
    reachable = int(np.sum(ok))
    if reachable < len(names):
        missing = ", ".join(n for n, good in zip(names, ok) if not good)
        return Placement(x, y, yaw, False, np.inf, 0.0, -np.inf, reachable, f"out of reach: {missing}")
    here = placed(world, T)
    d, _ = sphere_clearance(here.spheres, J)
    data = here.create_data()
    exact = [compute_distances(here, data, J[k]).distance_m if d[k] < world.clearance else d[k] for k in range(len(J))]
    clearance = float(np.min(exact))
    w = manipulability(jacobian(robot, J, tool))
    steps = np.abs(np.diff(np.vstack([J, J[:1]]), axis=0))
    cycle = float(np.sum(np.max(move_time(steps, robot.limits.speed, robot.drives.acceleration), axis=1)))
    if clearance < world.clearance:
        k = int(np.argmin(exact))
        return Placement(x, y, yaw, False, cycle, float(w.min()), clearance, reachable,
                         f"{names[k]} is {clearance * 1000:.1f} mm from the cell")
    return Placement(x, y, yaw, True, cycle, float(w.min()), clearance, reachable)


@dataclass(frozen=True)
class PlannedCycle:
    """The planned cycle at one base: its duration (s), the hot transfer's (s), the smallest clearance along
    the planned moves (m), or why it cannot be planned."""

    cycle_s: float
    transfer_s: float
    min_clearance_m: float
    why: str = ""


def tour_moves(cell: Cell, names: list[str]) -> list[tuple[str, str]]:
    """The moves of the tour through `names` and back to the first, less those inside the hot transfer."""
    inside = set(zip(cell.transfer.names[:-1], cell.transfer.names[1:]))
    tour = list(zip(names, names[1:] + names[:1]))
    return [(a, b) for a, b in tour if (a, b) not in inside]


def planned_cycle(cell: Cell, robot: RobotModel, world: CollisionModel, T_world_robot: np.ndarray, dyn,
                  names: list[str]) -> PlannedCycle:
    """The cycle the robot runs at the base T_world_robot (module docstring): the planned hot transfer plus the
    other moves of the tour, each time-optimal under the joint, torque, TCP-speed and charge limits and planned
    around the cell where the straight joint move would not keep its clearance (cell/free_transfer.py)."""
    from armtwin.cell.collision import CellCollision
    from armtwin.cell.free_transfer import collision_free_motion
    from armtwin.cell.planner import NoPath
    from armtwin.cell.transfer import plan_hot_transfer
    from armtwin.trajectory.topp import MotionBounds, time_optimal

    moved = moved_cell(cell, T_world_robot)
    try:
        plan = plan_hot_transfer(moved, robot=robot)
    except (NoPath, ArmtwinError) as exc:
        return PlannedCycle(np.inf, np.inf, -np.inf, f"no hot transfer: {exc}")
    s = plan.summary
    if not (s.feasible and s.clearance.keeps_required):
        return PlannedCycle(np.inf, s.duration_s, s.clearance.min_clearance_m,
                            "the hot transfer breaks a limit or the cell's clearance")
    here = placed(world, T_world_robot)
    limits = MotionBounds(payload_accel=cell.charge_accel_limit, tcp_speed=robot.tcp_speed)
    tool = robot.tool(cell.tool)
    total, closest = s.duration_s, s.clearance.min_clearance_m
    for a, b in tour_moves(cell, names):
        Ja = ik_batch(robot, moved.pose(a)[None], tool=tool, config=cell.config)[0][0]
        Jb = ik_batch(robot, moved.pose(b)[None], near=Ja, tool=tool, config=cell.config)[0][0]
        if np.linalg.norm(Jb - Ja) < 1e-9:
            continue
        try:
            motion = collision_free_motion(here, np.vstack([Ja, Jb]), (0, 1),
                                           lambda w: time_optimal(dyn, w, limits))
        except (CellCollision, NoPath) as exc:
            return PlannedCycle(np.inf, s.duration_s, closest, f"no move {a} → {b} keeps the clearance: {exc}")
        closest = min(closest, motion.clearance.min_clearance_m)
        total += motion.trajectory.duration
    return PlannedCycle(total, s.duration_s, closest)


@dataclass(frozen=True)
class PlacementStudy:
    """The thesis's (the file's) placement, the best one found, every candidate of the grid (stand-in), and the
    refined ones (planned cycle), the file's first."""

    current: Placement
    best: Placement
    candidates: tuple[Placement, ...]
    positions: tuple[str, ...]
    refined: tuple[Placement, ...] = ()
    cell_name: str = ""

    @property
    def cycle_gain_s(self) -> float | None:
        """How much shorter the planned cycle is at the best base than at the file's (None: the file's fails)."""
        return self.current.planned_cycle_s - self.best.planned_cycle_s if self.current.feasible else None

    def as_dict(self) -> dict:
        """JSON of `cell place`: the placements (Placement.as_dict: mm, deg), the gain, and the map at yaw 0."""
        x, y, frac, w = reach_map(self)
        current = self.current.as_dict()
        return {"cell": self.cell_name, "positions": list(self.positions), "candidates": len(self.candidates),
                "current": current, "best": self.best.as_dict(),
                "refined": [p.as_dict() for p in self.refined], "cycle_gain_s": self.cycle_gain_s,
                "transfer_current_s": current["transfer_s"], "transfer_best_s": self.best.transfer_s,
                "map": {"x_mm": (x * 1000).tolist(), "y_mm": (y * 1000).tolist(), "reachable_share": frac.tolist(),
                        "min_manipulability": [None if np.isnan(v) else float(v) for v in w]}}


def optimise_placement(cell: Cell, robot: RobotModel, area_m: float = 0.4, step_m: float = 0.1,
                       yaw_deg: float = 20.0, yaw_step_deg: float = 10.0, refine: int = 4) -> PlacementStudy:
    """Every base on a grid of ±area_m around the file's placement (step_m apart) and yaw within ±yaw_deg
    (yaw_step_deg apart) on the stand-in; the `refine` feasible ones with the shortest stand-in cycle and the
    file's on the planned cycle; the best is the refined one with the shortest planned cycle (ties: the larger
    manipulability)."""
    from armtwin.dynamics import Payload, build_dynamics

    for name, value in (("area", area_m), ("step", step_m), ("yaw step", yaw_step_deg)):
        if not (np.isfinite(value) and value > 0):
            raise InputError(f"the placement {name} must be a positive number, got {value}")
    if not (np.isfinite(yaw_deg) and yaw_deg >= 0):
        raise InputError(f"the placement yaw range must be >= 0 deg, got {yaw_deg}")
    if isinstance(refine, bool) or not isinstance(refine, int) or refine < 1:
        raise InputError(f"the number of candidates to refine must be a whole number >= 1, got {refine}")
    world = cell_world(cell, robot)
    names = list(cell.positions)
    offsets = np.arange(-area_m, area_m + 1e-9, step_m)
    yaws = np.radians(np.arange(-yaw_deg, yaw_deg + 1e-9, yaw_step_deg)) if yaw_deg > 0 else np.zeros(1)
    candidates = tuple(evaluate(cell, world, x, y, yaw, names) for x in offsets for y in offsets for yaw in yaws)
    current = evaluate(cell, world, 0.0, 0.0, 0.0, names)
    ranked = sorted((c for c in candidates if c.feasible and not _same_base(c, current)),
                    key=lambda c: (round(c.cycle_s, 6), -c.min_manipulability))
    tool = robot.tool(cell.tool)
    dyn = build_dynamics(robot, tool, Payload.at_tcp(cell.charge_kg, tool))
    refined = tuple(_refined(cell, robot, world, dyn, c, names) for c in ([current] if current.feasible else [])
                    + ranked[:refine])
    current = next((r for r in refined if _same_base(r, current)), current)
    feasible = [r for r in refined if r.feasible]
    best = min(feasible, key=lambda c: (round(c.planned_cycle_s, 6), -c.min_manipulability)) if feasible else current
    return PlacementStudy(current, best, candidates, tuple(names), refined, cell.name)


def _same_base(a: Placement, b: Placement) -> bool:
    return abs(a.x_m - b.x_m) < 1e-9 and abs(a.y_m - b.y_m) < 1e-9 and abs(a.yaw_rad - b.yaw_rad) < 1e-9


def _refined(cell, robot, world, dyn, p: Placement, names) -> Placement:
    """The candidate with its planned cycle; infeasible (with why) when that cannot be planned."""
    T = base_transform(p.x_m, p.y_m, p.yaw_rad) @ world.T_world_robot
    c = planned_cycle(cell, robot, world, T, dyn, names)
    return replace(p, feasible=not c.why, why=c.why, planned_cycle_s=float(c.cycle_s), transfer_s=float(c.transfer_s),
                   planned_clearance_m=float(c.min_clearance_m))


def reach_map(study: PlacementStudy, yaw_rad: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(x (m), y (m), reachable fraction, min manipulability) of the grid's candidates at one yaw, for a map."""
    rows = [c for c in study.candidates if abs(c.yaw_rad - yaw_rad) < 1e-9]
    x = np.array([c.x_m for c in rows])
    y = np.array([c.y_m for c in rows])
    frac = np.array([c.reachable / len(study.positions) for c in rows])
    w = np.array([c.min_manipulability if c.feasible else np.nan for c in rows])
    return x, y, frac, w
