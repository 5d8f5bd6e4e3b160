"""What `tp check` and `tp run` report, as types: a check's diagnostics and the cell's verdicts on a program, a
run's lines, where it stopped and how the closed loop tracked. Units are in the field names; `as_dict()` gives
the JSON the commands print (mm and degrees only where the pendant shows them)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from armtwin.cell.verdicts import LineVerdict, MotionClearance
from armtwin.tp.check import Diagnostic

if TYPE_CHECKING:
    from armtwin.simulation.metrics import TrackingMetrics


@dataclass(frozen=True)
class FileDiagnostic:
    """One diagnostic of one file: tp/check.py's, a parse error, or a cell verdict on a line."""

    file: str
    diagnostic: Diagnostic

    @property
    def is_error(self) -> bool:
        return self.diagnostic.severity == "error"

    def as_dict(self) -> dict:
        return {"file": self.file, **self.diagnostic.as_dict()}


@dataclass(frozen=True)
class CheckReport:
    """`tp check` over its files: the setting the programs were judged with and every diagnostic, in order."""

    setting: str
    diagnostics: tuple[FileDiagnostic, ...]

    @property
    def errors(self) -> int:
        return sum(d.is_error for d in self.diagnostics)

    @property
    def warnings(self) -> int:
        return len(self.diagnostics) - self.errors

    @property
    def ok(self) -> bool:
        return self.errors == 0

    def as_dict(self) -> dict:
        return {"ok": self.ok, "setting": self.setting, "diagnostics": [d.as_dict() for d in self.diagnostics]}


@dataclass(frozen=True)
class ProgramCheck:
    """The cell's verdicts on one cycle of a program: every motion's clearance and the lines it forbids (a
    collision, a pass closer than the cell's clearance, a station acting with the arm in its zone)."""

    clearances: tuple[MotionClearance, ...]
    verdicts: tuple[LineVerdict, ...]

    @property
    def ok(self) -> bool:
        return not self.verdicts


@dataclass(frozen=True)
class LineTime:
    """One executed line: its program, file line, TP line number (0 for a line without one), text, start and
    end (s of simulated time)."""

    program: str
    line: int
    number: int
    text: str
    start_s: float
    end_s: float

    def as_dict(self) -> dict:
        return {"program": self.program, "line": self.line, "number": self.number, "text": self.text,
                "start_s": self.start_s, "end_s": self.end_s}


@dataclass(frozen=True)
class StopState:
    """Where a run stopped before a line (a breakpoint, an alarm): the line, the registers and I/O set, the
    joints (pendant degrees) and LPOS in the active UF and UT (mm, deg), as the pendant shows them."""

    line: int
    number: int
    text: str
    registers: tuple[tuple[int, float], ...]
    io: tuple[tuple[str, float], ...]
    joints_deg: tuple[float, ...]
    lpos_xyzwpr_mm_deg: tuple[float, ...]
    uframe: int
    utool: int

    def as_dict(self) -> dict:
        return {"line": self.line, "number": self.number, "text": self.text,
                "R": {str(k): v for k, v in self.registers}, "io": dict(self.io),
                "joints_deg": list(self.joints_deg), "lpos_xyzwpr": list(self.lpos_xyzwpr_mm_deg),
                "uframe": self.uframe, "utool": self.utool}


@dataclass(frozen=True)
class PayloadChange:
    """The plant's payload from `t_s` on: PAYLOAD[number] of the cell's schedule, its mass."""

    t_s: float
    number: int
    mass_kg: float

    def as_dict(self) -> dict:
        return {"t_s": self.t_s, "number": self.number, "mass_kg": self.mass_kg}


@dataclass(frozen=True)
class PointError:
    """The TCP's tracking error when a motion line ends (its program, file line and target point)."""

    program: str
    line: int
    point: str
    error_mm: float

    def as_dict(self) -> dict:
        return {"program": self.program, "line": self.line, "point": self.point, "error_mm": self.error_mm}


@dataclass(frozen=True)
class Tracking:
    """A dynamic run's closed loop: the payload changes, simulation/metrics.py's figures over its log (a path
    has no settling), the control law, and the error at every motion line's end."""

    payloads: tuple[PayloadChange, ...]
    metrics: TrackingMetrics
    control_law: str
    points: tuple[PointError, ...]

    def as_dict(self) -> dict:
        """The payloads, the metrics' JSON without settling (a run is a path), the control law, the points."""
        tracked = {k: v for k, v in self.metrics.as_dict().items() if k not in ("settle_time_s", "overshoot_mm")}
        return {"payloads": [p.as_dict() for p in self.payloads], **tracked, "controller": self.control_law,
                "points": [p.as_dict() for p in self.points]}


@dataclass(frozen=True)
class RunSummary:
    """`tp run`'s report: the program, the setting, the controller's notes, the simulated cycle time and the time
    spent moving (s), every executed line, whether the time cap ended the run, where it stopped; in a cell with
    geometry the cell's verdicts (None when the motions were not judged); in dynamic mode the tracking."""

    program: str
    setting: str
    notes: tuple[str, ...]
    cycle_time_s: float
    mode: str
    motion_time_s: float
    lines: tuple[LineTime, ...]
    timed_out: bool
    stopped_at: StopState | None
    verdicts: tuple[LineVerdict, ...] | None
    tracking: Tracking | None

    @property
    def stopped_by_cell(self) -> LineVerdict | None:
        """The earliest of the cell's verdicts: the line the run stopped at."""
        return min(self.verdicts, key=lambda v: v.t_s) if self.verdicts else None

    def as_dict(self) -> dict:
        d = {"program": self.program, "setting": self.setting, "notes": list(self.notes),
             "cycle_time_s": self.cycle_time_s, "mode": self.mode, "motion_time_s": self.motion_time_s,
             "lines": [e.as_dict() for e in self.lines], "timed_out": self.timed_out,
             "stopped_at": self.stopped_at.as_dict() if self.stopped_at is not None else None}
        if self.verdicts is not None:
            stop = self.stopped_by_cell
            d["collisions"] = [v.as_dict() for v in self.verdicts]
            d["stopped_by_cell"] = stop.as_dict() if stop is not None else None
        if self.tracking is not None:
            d.update(self.tracking.as_dict())
        return d
