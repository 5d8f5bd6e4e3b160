"""Motion glue of the virtual controller: typed Motion instructions to trajectory Moves, with the active frames.

- Targets: P[] records are read in their own UF and UT, which must be the active UFRAME_NUM and UTOOL_NUM (a
  controller stops on a mismatch); PR[] values are taken in the active frames. An undefined frame is an error.
- INC: the target is an increment of the current position (joints, or X Y Z W P R in the user frame).
- Offset,PR[n] shifts the target in the user frame (T_uf_target ← T_offset · T_uf_target); Tool_Offset,PR[n] in
  the tool frame (T ← T · T_offset); `Offset` alone uses the PR of OFFSET CONDITION.
- Time-based speeds (J/L … 2sec, 500msec) are run with the speed that takes that time (J: the % of the
  synchronised profile; L: the TCP speed of the trapezoid), at most the arm's limits.
- TB/TA t sec,DO[n]=… run their I/O action t s before/after the end of the move.
- Every other option that changes a move (Skip, DB/DA, VOFFSET, ACC other than 100, Search, vision and
  palletizing targets, RTCP, Wjnt, …) stops the run with a message naming the line.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armtwin.conventions import deg_to_rad, pose_to_xyzwpr, rad_to_deg, xyzwpr_to_pose
from armtwin.errors import InputError
from armtwin.kinematics import Config, fk, ik_batch
from armtwin.model.robot import RobotModel, Tool
from armtwin.spatial import so3_log
from armtwin.tp.ast import Program
from armtwin.tp.expressions import Position, Registers
from armtwin.tp.faults import ProgramFault
from armtwin.tp.instructions import Motion, Number, Option, Ref
from armtwin.trajectory import LinearSpeed, Move
from armtwin.trajectory.profiles import Trapezoid, synchronized_profile

#: The TCP speed limit when the robot file gives none (FANUC's 2000 mm/sec for this arm class).
MAX_LINEAR_MM_S = 2000.0
#: Options that do not change where or how fast the arm moves (process signals of arc welding; ACC100 is
#: the default acceleration).
NEUTRAL_OPTIONS = {"Weld Start", "Weld End", "Arc Start", "Arc End"}


@dataclass
class FrameState:
    """The cell's user frames and tools by number and the active UFRAME_NUM / UTOOL_NUM."""

    uframes: dict[int, np.ndarray]
    utools: dict[int, Tool | None]
    uframe: int = 0
    utool: int = 1

    def T_uframe(self, n: int | None = None) -> np.ndarray:
        n = self.uframe if n is None else n
        if n not in self.uframes:
            raise ProgramFault(f"UFRAME {n} is not defined in this cell (defined: {sorted(self.uframes)})")
        return self.uframes[n]

    def tool(self, n: int | None = None) -> Tool | None:
        n = self.utool if n is None else n
        if n not in self.utools:
            raise ProgramFault(f"UTOOL {n} is not defined in this cell (defined: {sorted(self.utools)})")
        return self.utools[n]


@dataclass(frozen=True)
class Target:
    """A move's goal: pendant joints (rad) or a WORLD TCP pose, and the CONFIG to solve a pose with."""

    joints: np.ndarray | None = None
    pose: np.ndarray | None = None
    config: str | None = None


def position_of_record(program: Program, n: int) -> Position:
    """P[n] of /POS as a Position (group 1), in its own UF and UT."""
    record = program.position(n)
    if record is None:
        raise ProgramFault(f"P[{n}] is not in /POS")
    if not record.groups or not all(g.initialised for g in record.groups):
        raise ProgramFault(f"P[{n}] is not taught (its /POS record holds '*' values or UF/UT F)")
    others = [g.group for g in record.groups if g.group != 1]
    if others:
        raise ProgramFault(f"P[{n}] also moves motion group(s) {', '.join(map(str, others))}: the virtual "
                           "controller runs group 1 (this arm) only")
    g = record.groups[0]
    names = [v.name for v in g.values]
    if "RX" in names:
        raise ProgramFault(f"P[{n}] is a remote-TCP (RTCP) position, which the virtual controller does not run")
    if not g.cartesian:
        if names[:6] != [f"J{i}" for i in range(1, 7)]:
            raise ProgramFault(f"P[{n}] has no J1..J6 values for this six-axis arm")
        if len(names) > 6:
            raise ProgramFault(f"P[{n}] moves extended axes ({', '.join(names[6:])}) this cell does not have")
        return Position(np.array([g.value(f"J{i}") for i in range(1, 7)]), True)
    extra = [v for v in names if v.startswith("E")]
    if extra:
        raise ProgramFault(f"P[{n}] moves extended axes ({', '.join(extra)}) this cell does not have")
    return Position(np.array([g.value(k) for k in ("X", "Y", "Z", "W", "P", "R")]), False, g.config)


def record_frames(program: Program, n: int) -> tuple[int, int]:
    g = program.position(n).groups[0]
    return g.uf, g.ut


def read_target(ref: Ref, program: Program, regs: Registers, frames: FrameState) -> Position:
    """The position a motion names, checking a P[] record's UF/UT against the active frames."""
    if ref.kind == "P":
        n = int(regs.number(ref.index))
        pos = position_of_record(program, n)
        uf, ut = record_frames(program, n)
        if not pos.joints and (uf != frames.uframe or ut != frames.utool):
            raise ProgramFault(f"P[{n}] was taught in UF {uf}, UT {ut} but UFRAME_NUM={frames.uframe}, "
                               f"UTOOL_NUM={frames.utool} are active (a controller stops with a frame-number "
                               "mismatch alarm)")
        if pos.joints and ut != frames.utool:
            raise ProgramFault(f"P[{n}] was taught with UT {ut} but UTOOL_NUM={frames.utool} is active")
        return pos
    if ref.kind == "PR":
        value = regs.value(ref)
        return value
    raise ProgramFault(f"{ref.text()}: {ref.kind} targets (palletizing) are not run by the virtual controller")


def to_target(pos: Position, frames: FrameState) -> Target:
    if pos.joints:
        return Target(joints=deg_to_rad(pos.values))
    return Target(pose=frames.T_uframe() @ xyzwpr_to_pose(pos.values), config=pos.config)


def current_position(robot: RobotModel, J: np.ndarray, frames: FrameState, what: str) -> Position:
    """LPOS (X Y Z W P R in the active user frame with the active tool) or JPOS (deg) at joints J."""
    if what == "JPOS":
        return Position(np.asarray(rad_to_deg(J), dtype=float), True)
    T = np.linalg.inv(frames.T_uframe()) @ fk(robot, J, frames.tool())
    from armtwin.kinematics import config_of

    return Position(np.asarray(pose_to_xyzwpr(T), dtype=float), False, str(config_of(robot.geometry, J)))


def offset_pose(pos: Position) -> np.ndarray:
    if pos.joints:
        raise ProgramFault("a Cartesian offset needs a Cartesian PR[], this one holds joints")
    return xyzwpr_to_pose(pos.values)


def apply_options(m: Motion, target: Target, pos: Position, regs: Registers, frames: FrameState,
                  offset_condition: Ref | None) -> Target:
    """Offset, Tool_Offset; any option the virtual controller does not run raises ProgramFault."""
    for o in m.options:
        if o.name in NEUTRAL_OPTIONS or (o.name == "ACC" and isinstance(o.value, Number) and o.value.value == 100):
            continue
        if o.name in ("TB", "TA") and o.action is not None and type(o.action).__name__ == "IOSet":
            continue
        if o.name in ("Offset", "Tool_Offset"):
            source = next((r for r in o.refs if isinstance(r, Ref)), None) or offset_condition
            if source is None:
                raise ProgramFault(f"{o.text} without a PR[] needs an {o.name.upper()} CONDITION PR[n] first")
            off = offset_pose(regs.value(source))
            if target.pose is None:
                raise ProgramFault(f"{o.text} on a joint target is not run by the virtual controller")
            T_uf = frames.T_uframe()
            T = T_uf @ off @ np.linalg.inv(T_uf) @ target.pose if o.name == "Offset" else target.pose @ off
            target = Target(pose=T, config=target.config)
            continue
        if o.name == "INC":
            continue
        raise ProgramFault(f"the option {o.text} is not run by the virtual controller: the move would run "
                           "differently on a controller")
    return target


def incremental(pos: Position, robot: RobotModel, J_from: np.ndarray, frames: FrameState) -> Target:
    """INC: the target is the current position plus `pos` (joints, or X Y Z W P R in the user frame)."""
    now = current_position(robot, J_from, frames, "JPOS" if pos.joints else "LPOS")
    values = now.values + pos.values
    if pos.joints:
        return Target(joints=deg_to_rad(values))
    return Target(pose=frames.T_uframe() @ xyzwpr_to_pose(values), config=now.config)


def solve(robot: RobotModel, target: Target, near, tool: Tool | None) -> np.ndarray:
    if target.joints is not None:
        return target.joints
    try:
        wanted = Config.parse(target.config) if target.config else None
    except InputError as exc:
        raise ProgramFault(str(exc)) from None
    J, ok = ik_batch(robot, target.pose[None], near=near, tool=tool, config=wanted)
    if not ok[0]:
        raise ProgramFault("the target is out of reach" + (f" with CONFIG '{target.config}'" if target.config else ""))
    return J[0]


def percent_for_time(robot: RobotModel, J_from, J_to, seconds: float) -> float:
    """The J speed (%) whose synchronised profile takes `seconds` (100 % if even that is slower)."""
    if synchronized_profile(robot, J_from, J_to, 100.0).duration >= seconds:
        return 100.0
    lo, hi = 1e-6, 100.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if synchronized_profile(robot, J_from, J_to, mid).duration > seconds:
            lo = mid
        else:
            hi = mid
    return hi


def linear_speed_for_time(length_m: float, angle_rad: float, seconds: float, max_mm_s: float,
                          reference: LinearSpeed) -> float:
    """The TCP speed (mm/sec) whose L trapezoid (cartesian._timed) takes `seconds`, at most `max_mm_s`."""

    def duration(mm_s: float) -> float:
        s = LinearSpeed.mm_s(mm_s, float(rad_to_deg(reference.orientation_speed)), reference.accel_time)
        v = min(s.speed / length_m if length_m > 0 else np.inf, s.orientation_speed / angle_rad if angle_rad > 0 else np.inf)
        a = min(s.speed / s.accel_time / length_m if length_m > 0 else np.inf,
                s.orientation_speed / s.accel_time / angle_rad if angle_rad > 0 else np.inf)
        return Trapezoid(1.0, v, a).duration

    if duration(max_mm_s) >= seconds:
        return max_mm_s
    lo, hi = 1e-6, max_mm_s
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if duration(mid) > seconds:
            lo = mid
        else:
            hi = mid
    return hi


def termination_text(m: Motion, regs: Registers) -> str:
    t = m.termination
    if t.kind == "FINE":
        return "FINE"
    if t.kind != "CNT":
        raise ProgramFault(f"{t.kind} corner-distance termination is not run by the virtual controller")
    return f"CNT{int(regs.number(t.value))}"


def build_move(m: Motion, target: Target, J_from, J_to, robot: RobotModel, frames: FrameState, regs: Registers,
               override: float, via: Target | None, label: str) -> tuple[Move, str | None]:
    """The trajectory Move of one typed motion from J_from, at its speed (typed, with its unit) and OVERRIDE,
    and a note when the speed was limited to the arm's (as tp check warns)."""
    scale = override / 100.0
    term = termination_text(m, regs)
    speed = m.speed
    quantity = speed.quantity
    max_mm_s = MAX_LINEAR_MM_S if robot.tcp_speed is None else robot.tcp_speed * 1000.0
    if quantity in ("weld", "angular"):
        raise ProgramFault(f"{speed.unit} speeds are not run by the virtual controller")
    value = regs.number(speed.value) if speed.value is not None else None
    if m.kind == "J":
        if quantity == "percent":
            percent = value
        elif quantity == "time":
            percent = percent_for_time(robot, J_from, J_to, speed.si(value))
        else:
            raise ProgramFault(f"a J move takes %, sec or msec, not {speed.unit}")
        if not 0 < percent <= 100:
            raise ProgramFault(f"J speed {percent:g}% is outside 1..100 %")
        return Move("J", J_to, percent * scale, term, label=label), None
    if m.kind not in ("L", "C", "A"):
        raise ProgramFault(f"{m.kind} moves are not run by the virtual controller")
    pose = target.pose if target.pose is not None else fk(robot, J_to, frames.tool())
    if quantity == "linear":
        mm_s = speed.si(value) * 1000.0
    elif quantity == "max":
        mm_s = max_mm_s
    elif quantity == "time":
        T0 = fk(robot, J_from, frames.tool())
        length = float(np.linalg.norm(pose[:3, 3] - T0[:3, 3]))
        angle = float(np.linalg.norm(so3_log(T0[:3, :3].T @ pose[:3, :3])))
        mm_s = linear_speed_for_time(length, angle, speed.si(value), max_mm_s, LinearSpeed.mm_s(100.0))
    else:
        raise ProgramFault(f"an {m.kind} move takes mm/sec, cm/min, inch/min or sec, not {speed.unit}")
    note = None
    if mm_s > max_mm_s:
        note = f"{speed.text()} is above the arm's {max_mm_s:g} mm/sec: run at {max_mm_s:g} mm/sec"
        mm_s = max_mm_s
    kind = "C" if m.kind in "CA" and via is not None else "L"
    if m.kind in "CA" and via is None:
        raise ProgramFault(f"an {m.kind} move needs its via point")
    return Move(kind, pose, LinearSpeed.mm_s(mm_s * scale), term, via=via.pose if via is not None else None,
                label=label), note


def timed_actions(m: Motion) -> list[Option]:
    """The TB/TA options with an I/O action."""
    return [o for o in m.options if o.name in ("TB", "TA") and o.action is not None and type(o.action).__name__ == "IOSet"]
