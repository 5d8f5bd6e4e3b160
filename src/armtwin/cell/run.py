"""The cell's main job: its whole cycle closed-loop on the virtual controller, the charge's temperature, the
line's takt, each limit judged; the metrics `make demo` writes and `armtwin cell run --json` prints."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from armtwin.cell.cell_io import Activity
from armtwin.cell.cycle import CELL_PROGRAM, Cycle, robot_times, run_cycle
from armtwin.cell.line import LineResult, simulate_line
from armtwin.cell.model import Cell
from armtwin.cell.program_results import CheckReport, LineTime, Tracking
from armtwin.cell.programs import Setting, builtin_program_path, check_files, default_io_path
from armtwin.model.robot import RobotModel

GRIP_PROGRAM = "GRIP_CHG"


@dataclass(frozen=True)
class Verdict:
    """One limit: the measured value against it, in the limit's unit; ok when the value is on the safe side
    (at most the limit, or at least it when `at_least`)."""

    name: str
    value: float
    limit: float
    unit: str
    ok: bool
    note: str = ""
    at_least: bool = False

    def __post_init__(self):
        object.__setattr__(self, "value", float(self.value))  # plain floats and bools: the metrics are JSON
        object.__setattr__(self, "limit", float(self.limit))
        object.__setattr__(self, "ok", bool(self.ok))

    def as_dict(self) -> dict:
        return {"name": self.name, "value": self.value, "limit": self.limit, "unit": self.unit, "ok": self.ok,
                "note": self.note, "at_least": self.at_least}


@dataclass(frozen=True)
class ChargeMetrics:
    """The charge at press close: its mean and skin temperature, the minimum skin temperature, the time budget
    from the grip (None: over an hour), the time from the grip to the close."""

    temperature_at_close_C: float
    surface_temperature_at_close_C: float
    min_close_temperature_C: float
    time_budget_s: float | None
    grip_to_close_s: float

    def as_dict(self) -> dict:
        return {"charge_temperature_at_close_C": self.temperature_at_close_C,
                "charge_surface_temperature_at_close_C": self.surface_temperature_at_close_C,
                "charge_min_close_temperature_C": self.min_close_temperature_C,
                "charge_time_budget_s": self.time_budget_s, "charge_grip_to_close_s": self.grip_to_close_s}


@dataclass(frozen=True)
class LineMetrics:
    """The line's good parts per hour, its bottleneck and each station's utilisation (a fraction)."""

    throughput_parts_per_h: float
    bottleneck: str
    utilisation: tuple[tuple[str, float], ...]

    def as_dict(self) -> dict:
        return {"line_throughput_parts_per_h": self.throughput_parts_per_h, "line_bottleneck": self.bottleneck,
                "line_utilisation": dict(self.utilisation)}


@dataclass(frozen=True)
class ClearanceMetrics:
    """Along the cycle: the motion lines that collide, the smallest clearance (m) with its pair, file line and
    program, and the cell's required clearance (m)."""

    collisions: int
    min_clearance_m: float
    min_clearance_pair: tuple[str, str]
    min_clearance_line: int
    min_clearance_program: str
    cell_clearance_m: float

    def as_dict(self) -> dict:
        return {"collisions": self.collisions, "min_clearance_mm": self.min_clearance_m * 1000.0,
                "min_clearance_pair": list(self.min_clearance_pair), "min_clearance_line": self.min_clearance_line,
                "min_clearance_program": self.min_clearance_program,
                "cell_clearance_mm": self.cell_clearance_m * 1000.0}


@dataclass(frozen=True)
class CellMetrics:
    """The flat metrics of metrics.json and `cell run --json` (full double precision): the program and cell, the
    cycle and motion time (s), the mode and control law (None in kinematic mode), the charge's peak acceleration
    while held, planned and closed-loop (None in kinematic mode), against its limit (m/s²); the closed loop's
    tracking, the charge, the line and the clearance where they were measured; the critical path, every
    verdict, the program check, and the time of every line."""

    program: str
    cell: str
    cycle_time_s: float
    motion_time_s: float
    mode: str
    control_law: str | None
    peak_payload_accel_m_s2: float
    measured_peak_payload_accel_m_s2: float | None
    payload_accel_limit_m_s2: float
    tracking: Tracking | None
    charge: ChargeMetrics | None
    line: LineMetrics | None
    clearance: ClearanceMetrics | None
    critical_path: tuple[Activity, ...]
    verdicts: tuple[Verdict, ...]
    check: CheckReport
    lines: tuple[LineTime, ...]

    @property
    def ok(self) -> bool:
        return all(v.ok for v in self.verdicts) and self.check.ok

    def as_dict(self) -> dict:
        m = {"program": self.program, "cell": self.cell, "cycle_time_s": self.cycle_time_s,
             "motion_time_s": self.motion_time_s, "mode": self.mode, "controller": self.control_law,
             "peak_payload_accel": self.peak_payload_accel_m_s2,
             "measured_peak_payload_accel": self.measured_peak_payload_accel_m_s2,
             "payload_accel_limit": self.payload_accel_limit_m_s2}
        if self.tracking is not None:
            tracked = self.tracking.metrics
            m.update({"max_error_mm": tracked.max_error_mm, "rms_error_mm": tracked.rms_error_mm,
                      "max_torque_ratio": tracked.max_torque_ratio})
        for part in (self.charge, self.line, self.clearance):
            if part is not None:
                m.update(part.as_dict())
        m["critical_path"] = [{"resource": a.resource, "activity": a.name, "start_s": a.start_s, "end_s": a.end_s}
                              for a in self.critical_path]
        m["verdicts"] = [v.as_dict() for v in self.verdicts]
        m["ok"] = self.ok
        m["check_ok"] = self.check.ok
        m["diagnostics"] = [d.as_dict() for d in self.check.diagnostics]
        m["points"] = [p.as_dict() for p in self.tracking.points] if self.tracking is not None else []
        m["lines"] = [e.as_dict() for e in self.lines]
        return m


@dataclass(frozen=True)
class CellRun:
    """Everything the report and the metrics are made of."""

    cell: Cell
    robot: RobotModel
    cycle: Cycle
    check: CheckReport
    line: LineResult | None
    verdicts: tuple[Verdict, ...]
    peak_charge_accel_m_s2: float
    measured_peak_charge_accel_m_s2: float | None
    control_law: str | None
    clearance: object | None = None

    @property
    def ok(self) -> bool:
        return all(v.ok for v in self.verdicts) and self.check.ok

    def metrics(self) -> CellMetrics:
        """The flat metrics of metrics.json."""
        charge, s = self.cycle.charge, self.cycle.run.summary
        charge_metrics = line_metrics = clearance_metrics = None
        if charge is not None:
            charge_metrics = ChargeMetrics(charge.at_close_C, charge.surface_at_close_C, charge.min_close_temperature_C,
                                           charge.budget_s, charge.close_s - charge.grip_s)
        if self.line is not None:
            line_metrics = LineMetrics(self.line.throughput_parts_per_h, self.line.bottleneck,
                                       tuple((st.name, st.utilisation) for st in self.line.stations))
        if self.clearance is not None:
            closest = self.clearance.closest
            clearance_metrics = ClearanceMetrics(self.clearance.collisions, float(closest.clearance.min_clearance_m),
                                                 tuple(closest.clearance.pair), closest.line, closest.program,
                                                 self.clearance.clearance_m)
        return CellMetrics(s.program, self.cell.name, self.cycle.cycle_time_s, s.motion_time_s, s.mode,
                           self.control_law, self.peak_charge_accel_m_s2, self.measured_peak_charge_accel_m_s2,
                           self.cell.charge_accel_limit, s.tracking, charge_metrics, line_metrics, clearance_metrics,
                           tuple(self.cycle.critical_path), self.verdicts, self.check, s.lines)


def _held(cycle: Cycle) -> tuple[float, float]:
    charge = cycle.charge
    if charge is not None:
        return charge.grip_s, charge.release_s
    return 0.0, cycle.cycle_time_s


def charge_acceleration_peaks(cycle: Cycle, dyn) -> tuple[float, float | None]:
    """Peak acceleration of the charge while it is held (grip to release): of the planned motion (the
    planner's J_v·J̈ + J̇_v·J̇) and, in a closed-loop run, of the simulated TCP (second differences)."""
    from armtwin.trajectory.feasibility import charge_acceleration

    grip, release = _held(cycle)
    planned = 0.0
    for start, traj in cycle.run.motions:
        if start + traj.duration > grip and start < release and traj.duration > 0:
            inside = (start + traj.t >= grip) & (start + traj.t <= release)
            if inside.any():
                planned = max(planned, float(charge_acceleration(dyn, traj)[inside].max()))
    measured = None
    log = cycle.run.log
    if log is not None:
        p = log.T[:, :3, 3]
        dt = log.t[1] - log.t[0]
        a = np.linalg.norm(p[2:] - 2 * p[1:-1] + p[:-2], axis=1) / dt ** 2
        inside = (log.t[1:-1] >= grip) & (log.t[1:-1] <= release)
        measured = float(a[inside].max()) if inside.any() else 0.0
    return planned, measured


def run_cell(setting: Setting, program: Path | None = None, io_path: Path | None = None, mode: str = "dynamic",
             control_law: str = "workspace", line: bool = True, clearance: bool = True) -> CellRun:
    """Check the programs, run one cycle, cool the charge, run the line, judge every limit."""
    from armtwin.dynamics import Payload, build_dynamics

    cell, robot = setting.cell, setting.robot
    program = program if program is not None else builtin_program_path(CELL_PROGRAM)
    paths = [program] + ([builtin_program_path(GRIP_PROGRAM)] if program == builtin_program_path(CELL_PROGRAM) else [])
    check = check_files(paths, setting)
    cycle = run_cycle(setting, program, io_path if io_path is not None else default_io_path(), mode, control_law)
    tool = robot.tool(cell.tool)
    dyn = cycle.run.plant or build_dynamics(robot, tool, Payload.at_tcp(cell.charge_kg, tool))
    planned, measured = charge_acceleration_peaks(cycle, dyn)
    verdicts = [Verdict("charge acceleration while held (planned)", planned, cell.charge_accel_limit, "m/s²",
                        planned <= cell.charge_accel_limit * 1.001, "the program's motion, grip to release")]
    if cycle.run.log is not None:
        verdicts.append(Verdict("charge acceleration while held (closed loop)", measured, cell.charge_accel_limit,
                                "m/s²", measured <= cell.charge_accel_limit * 1.001, f"{control_law} control at 1 kHz"))
        ratio = cycle.run.summary.tracking.metrics.max_torque_ratio
        verdicts.append(Verdict("peak torque / motor limit", ratio, 1.0, "", ratio <= 1.0, "the whole cycle"))
    if cycle.charge is not None:
        c = cycle.charge
        verdicts.append(Verdict("charge skin temperature at press close", c.surface_at_close_C,
                                c.min_close_temperature_C, "°C", c.ok, f"mean {c.at_close_C:.1f} °C", at_least=True))
    checked = None
    if clearance and cell.geometry.obstacles:
        from armtwin.cell.cycle_clearance import cycle_clearance

        checked = cycle_clearance(cycle, cell)
        closest = checked.closest
        where = f"{closest.program} line {closest.line} {closest.text}: {' / '.join(closest.clearance.pair)}"
        verdicts.append(Verdict("no collision along the cycle", float(checked.collisions), 0.0, "motions",
                                checked.collisions == 0, "every motion line, the stations in their state then"))
        verdicts.append(Verdict("minimum clearance along the cycle", closest.clearance.min_clearance_m * 1000.0,
                                checked.clearance_m * 1000.0, "mm", closest.clearance.min_clearance_m >= checked.clearance_m,
                                where, at_least=True))
    result = None
    if line and cell.line is not None:
        result = simulate_line(cell.line, robot_times(cycle, cycle.io), cell.charge_kg)
    return CellRun(cell, robot, cycle, check, result, tuple(verdicts), planned, measured,
                   control_law if mode == "dynamic" else None, checked)


PLANNED_PROGRAM = "CELL_PLANNED"


def planned_transfer_cycle(folder: Path, setting: Setting, step_s: float = 0.1) -> Cycle:
    """The cell's cycle with task 1's transfer replaced by armtwin's time-optimal plan: the plan exported as
    TRANSFER.LS (L moves at the planned TCP speed, CNT100, `tp export`), written into `folder` with CELL_PLANNED
    and GRIP_CHG, and run there (kinematic timing)."""
    import shutil

    from armtwin.cell.transfer import plan_hot_transfer
    from armtwin.tp.export import trajectory_program
    from armtwin.tp.write import write

    cell, robot = setting.cell, setting.robot
    folder.mkdir(parents=True, exist_ok=True)
    plan = plan_hot_transfer(cell, robot=robot)
    exported = trajectory_program("TRANSFER", robot, robot.tool(cell.tool), plan.optimal, step_s, plan.dyn,
                                  plan.summary.payload_accel_limit_m_s2)
    text = write(exported.program)
    (folder / "TRANSFER.LS").write_text(text, encoding="latin-1")
    for name in (PLANNED_PROGRAM, GRIP_PROGRAM):
        shutil.copyfile(builtin_program_path(name), folder / f"{name}.LS")
    return run_cycle(setting, folder / f"{PLANNED_PROGRAM}.LS", default_io_path())
