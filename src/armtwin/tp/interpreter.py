"""A virtual controller: executes the /MN of TP programs in simulated time, from typed instructions.

- Registers, I/O and system variables (tp/expressions.py), with the controller's index ranges and alarms.
- Control flow: LBL/JMP, IF … JMP/CALL/assignment, IF … THEN/ELSE/ENDIF, SELECT, FOR/ENDFOR, CALL and RUN of
  programs in the same folder (RUN starts a task the virtual controller does not run: it is refused), END,
  ABORT, PAUSE.
- WAIT by time, by condition (with edges ON+/OFF-), with TIMEOUT,LBL[]; inputs come from an I/O script
  (tp/io_script.py). A WAIT nothing can satisfy ends after `wait_timeout` with a Deadlock that says why.
- Motion through tp/motion.py: active UFRAME_NUM/UTOOL_NUM, UFRAME[n]=/UTOOL[n]= set by the program, INC,
  Offset, time-based speeds, OVERRIDE, FINE/CNT blending; anything it cannot run faithfully stops the run
  with a ProgramFault naming the line. PAYLOAD[n] selections are recorded with their times; given the
  schedules the cell defines, selecting another is a ProgramFault naming the line.
- Every executed line is traced with its start and end time; breakpoints stop before a line, `step` runs one.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from armtwin.conventions import xyzwpr_to_pose
from armtwin.errors import InputError
from armtwin.kinematics import fk
from armtwin.model.robot import RobotModel, Tool
from armtwin.tp import instructions as ti
from armtwin.tp.ast import COMMENT_KINDS, Instruction, Program
from armtwin.tp.check import Frames
from armtwin.tp.expressions import Position, Registers
from armtwin.tp.faults import Deadlock, ProgramFault
from armtwin.tp.io_script import IORule, IOScript
from armtwin.tp.motion import (
    FrameState,
    Target,
    apply_options,
    build_move,
    current_position,
    incremental,
    position_of_record,
    read_target,
    solve,
    timed_actions,
    to_target,
)
from armtwin.tp.parse import parse_file
from armtwin.trajectory import Trajectory, plan_program

__all__ = ["Deadlock", "IORule", "IOScript", "ProgramFault", "TraceEntry", "VirtualController"]

#: Lines in a row without any simulated time passing after which a run is a busy loop.
BUSY_LOOP_LINES = 100_000
#: $WAITTMOUT as shipped: 3000 hundredths of a second (FANUC R-30iB operator manuals, WAIT instructions).
WAITTMOUT = 3000.0
#: The pulse width when DO[n]=PULSE names none ($DEFPULSE, 0.1 s as shipped).
DEFAULT_PULSE_S = 0.1


@dataclass(frozen=True)
class TraceEntry:
    """One executed line: program, file line, TP line number, text, start and end time (s), statement kind."""

    program: str
    line: int
    number: int
    text: str
    start: float
    end: float
    kind: str = ""


@dataclass
class Frame:
    """One program on the call stack, with its arguments (AR[])."""

    program: Program
    pc: int = 0
    loops: dict[int, float] = field(default_factory=dict)
    args: tuple = ()


def pendant_number(program: Program, k: int) -> int:
    """The line number the pendant shows for instruction k (its written number, or k + 1)."""
    ins = program.instructions[k]
    return ins.number if ins.number is not None else k + 1


class VirtualController:
    """Runs a TP program on a RobotModel with the cell's frames; kinematic timing through `trajectory`."""

    def __init__(self, program: Program, robot: RobotModel, frames: Frames, io: IOScript = IOScript(),
                 folder: Path | None = None, wait_timeout: float = 60.0, rate_hz: float = 1000.0,
                 J_start: np.ndarray | None = None, payload_schedules: frozenset[int] | None = None):
        if wait_timeout <= 0:
            raise InputError(f"the WAIT timeout must be positive, got {wait_timeout} s")
        self.robot, self.io_script = robot, io
        self.frames = FrameState(dict(frames.uframes), dict(frames.utools), frames.uframe, frames.utool)
        self.folder = folder if folder is not None else Path(program.source).parent
        self.wait_timeout, self.rate_hz = wait_timeout, rate_hz
        self.stack = [Frame(program)]
        self.time = 0.0
        self.regs = Registers(current=self._current, io=dict(io.initial), clock=lambda: self.time)
        self.events: list[tuple[float, int, tuple[str, int, float]]] = []
        self._event_count = 0
        self.payload, self.override = None, 100.0
        self.payload_schedules = payload_schedules  # the PAYLOAD[n] a program may select (None: not judged)
        self.payloads: list[tuple[float, int]] = []  # (time s, PAYLOAD[n]) as the program selects them
        self.offset_condition: ti.Ref | None = None
        self.trace: list[TraceEntry] = []
        self.motions: list[tuple[float, Trajectory]] = []
        self.breakpoints: set[int] = set()
        self.stopped_at: Instruction | None = None
        self.notes: list[str] = []  # what the run did differently from the text, as a controller would
        self.timed_out = False
        self.finished = False
        self._last_run: dict[tuple[str, int], float] = {}
        self._programs: dict[str, Program] = {program.name.upper(): program}
        self._check_group(program)
        self.J = np.asarray(J_start, dtype=float) if J_start is not None else self._first_joints(program)

    # ---- the state tests and the CLI read -----------------------------------------------------------------
    @property
    def R(self) -> dict[int, float]:
        return self.regs.R

    @property
    def io(self) -> dict[tuple[str, int], float]:
        return self.regs.io

    @property
    def sysvars(self) -> dict[str, float]:
        return self.regs.sysvars

    @property
    def PR(self) -> dict[int, Position]:
        return self.regs.PR

    def break_at(self, numbers) -> None:
        """Stop before the main program's lines with these pendant line numbers (as the listing shows them)."""
        program = self.stack[0].program
        by_number = {pendant_number(program, k): ins.line for k, ins in enumerate(program.instructions)}
        for n in numbers:
            if n not in by_number:
                raise InputError(f"--break {n}: {program.name} has no line {n} (its lines are 1..{len(by_number)})")
            self.breakpoints.add(by_number[n])

    # ---- public ---------------------------------------------------------------------------------------
    def run(self, cycles: int | None = 1, max_time: float = 3600.0) -> list[TraceEntry]:
        """Execute until END, a breakpoint (`stopped_at`), `max_time` of simulated time (`timed_out`), or —
        with `cycles` — until the main program has come back to its first line that many times."""
        if not (np.isfinite(max_time) and max_time > 0):
            raise InputError(f"the simulated-time cap must be positive, got {max_time} s")
        returns, started, first = 0, False, self._first_statement()
        idle, idle_since = 0, self.time
        self.stopped_at = None
        while not self.finished:
            if self.time > max_time:
                self.timed_out = True
                break
            frame = self.stack[-1]
            if frame.pc >= len(frame.program.instructions):
                self._return()
                continue
            ins = frame.program.instructions[frame.pc]
            if ins.line in self.breakpoints and len(self.stack) == 1 and not (
                    self.trace and self.trace[-1].line == ins.line and self.trace[-1].program == frame.program.name):
                self.stopped_at = ins
                break
            self.step()
            idle = idle + 1 if self.time == idle_since else 0
            idle_since = self.time
            if idle > BUSY_LOOP_LINES:
                raise ProgramFault(f"{frame.program.source}:{ins.line}: {BUSY_LOOP_LINES} lines ran without simulated "
                                   "time passing: a loop with no WAIT and no motion never ends")
            if len(self.stack) == 1 and self.stack[0].pc > first + 1:
                started = True
            if cycles is not None and started and len(self.stack) == 1 and self.stack[0].pc <= first:
                returns += 1
                started = False
                if returns >= cycles:
                    break
        return self.trace

    def step(self) -> TraceEntry | None:
        """Execute one line (or one blended group of CNT motions)."""
        frame = self.stack[-1]
        if frame.pc >= len(frame.program.instructions):
            self._return()
            return None
        ins = frame.program.instructions[frame.pc]
        start = self.time
        frame.pc += 1
        self.regs.args = frame.args
        try:
            op = ins.op
            if isinstance(op, ti.Motion):
                self._motion(frame, ins)
            else:
                self._execute(frame, ins, op)
        except ProgramFault as exc:
            if str(exc).startswith(f"{frame.program.source}:"):
                raise
            raise ProgramFault(f"{frame.program.source}:{ins.line}: line {pendant_number(frame.program, frame.pc - 1)} "
                               f"'{ins.text}': {exc}") from None
        entry = TraceEntry(frame.program.name, ins.line, ins.number or 0, ins.text, start, self.time, ins.kind)
        if not isinstance(ins.op, ti.Motion):
            self.trace.append(entry)
        return entry

    # ---- state --------------------------------------------------------------------------------------------
    def _check_group(self, program: Program):
        mask = program.attribute("DEFAULT_GROUP")
        if mask is None:
            return
        groups = [k + 1 for k, g in enumerate(mask.split(",")) if g.strip() == "1"]
        if groups and groups != [1]:
            others = ", ".join(str(g) for g in groups if g != 1)
            raise ProgramFault(f"{program.source}: {program.name} is for motion group(s) {', '.join(map(str, groups))} "
                               f"(DEFAULT_GROUP = {mask}); the virtual controller runs group 1 (this arm) only, not "
                               f"group(s) {others}")

    def _current(self, what: str) -> Position:
        return current_position(self.robot, self.J, self.frames, what)

    def _first_joints(self, program: Program) -> np.ndarray:
        """Where the arm stands before the run: the first move's target if it is absolute (in the frames that
        UFRAME_NUM=n / UTOOL_NUM=n lines before it select), else zeros."""
        frames = FrameState(dict(self.frames.uframes), dict(self.frames.utools), self.frames.uframe, self.frames.utool)
        for ins in program.instructions:
            op = ins.op
            if isinstance(op, ti.FrameSelect) and isinstance(op.value, ti.Number):
                if op.frame == "UFRAME":
                    frames.uframe = int(op.value.value)
                else:
                    frames.utool = int(op.value.value)
            if isinstance(op, ti.Motion):
                ref = op.targets[-1]
                if op.option("INC") or ref.kind != "P":
                    return np.zeros(6)
                try:
                    pos = read_target(ref, program, self.regs, frames)
                    target = to_target(pos, frames)
                    return solve(self.robot, target, np.zeros(6), frames.tool())
                except ProgramFault:
                    return np.zeros(6)
        return np.zeros(6)

    def _first_statement(self) -> int:
        for k, ins in enumerate(self.stack[0].program.instructions):
            if ins.kind not in COMMENT_KINDS:
                return k
        return 0

    def _return(self):
        self.stack.pop()
        if not self.stack:
            self.finished = True

    def _advance(self, until: float):
        """Let simulated time pass, applying the I/O events due on the way."""
        while self.events and self.events[0][0] <= until:
            t, _, (port, index, value) = heapq.heappop(self.events)
            self._set(port, index, value, t)
        self.time = max(self.time, until)

    def _schedule(self, t: float, signal: tuple[str, int, float]):
        self._event_count += 1
        heapq.heappush(self.events, (t, self._event_count, signal))

    def _set(self, port: str, index: int, value: float, t: float):
        before = self.regs.io.get((port, index), 0.0)
        self.regs.io[port, index] = value
        if before == value:
            return
        self.regs.changed[port, index] = t
        for rule in self.io_script.rules:
            if rule.when == (port, index, value):
                self._schedule(t + rule.after, rule.then)

    # ---- instructions -------------------------------------------------------------------------------------
    def _execute(self, frame: Frame, ins: Instruction, op):
        regs = self.regs
        if isinstance(op, (ti.NoOp, ti.Label, ti.EndIf, ti.Case)):
            return
        if isinstance(op, ti.Unfinished):
            raise ProgramFault("unfinished line: the pendant left a placeholder here")
        if isinstance(op, ti.Jump):
            self._jump(frame, op.label)
        elif isinstance(op, ti.Stop):
            if op.what == "END":
                self._return()
            else:
                self.finished = True  # ABORT ends the program; PAUSE waits for the operator: the run ends there
        elif isinstance(op, ti.Assign):
            self._assign(op)
        elif isinstance(op, ti.StringAssign):
            self._string_assign(op)
        elif isinstance(op, ti.IOSet):
            self._io_set(op)
        elif isinstance(op, ti.WaitTime):
            self._advance(self.time + regs.number(op.seconds))
        elif isinstance(op, ti.WaitCondition):
            self._wait(frame, ins, op)
        elif isinstance(op, ti.If):
            key = (frame.program.name, frame.pc)
            regs.edge_since = self._last_run.get(key, 0.0)
            self._last_run[key] = self.time
            if regs.truth(op.condition):
                self._action(frame, op.action)
        elif isinstance(op, ti.IfThen):
            if not regs.truth(op.condition):
                frame.pc = self._skip_block(frame.program, frame.pc, (ti.Else, ti.EndIf))
        elif isinstance(op, ti.Else):
            frame.pc = self._skip_block(frame.program, frame.pc, (ti.EndIf,))
        elif isinstance(op, ti.Select):
            self._select(frame, op)
        elif isinstance(op, ti.For):
            start, stop = regs.number(op.start), regs.number(op.stop)
            regs.assign(op.register, start)
            frame.loops[frame.pc - 1] = stop
            if (start < stop) if op.down else (start > stop):  # the body does not run at all
                frame.pc = self._after_endfor(frame.program, frame.pc)
        elif isinstance(op, ti.EndFor):
            self._endfor(frame)
        elif isinstance(op, ti.Call):
            self._call(op)
        elif isinstance(op, ti.FrameSelect):
            n = int(regs.number(op.value))
            if op.frame == "UFRAME":
                self.frames.T_uframe(n)
                self.frames.uframe = n
            else:
                self.frames.tool(n)
                self.frames.utool = n
        elif isinstance(op, ti.FrameSet):
            self._frame_set(op)
        elif isinstance(op, ti.PayloadSelect):
            n = int(regs.number(op.index))
            if self.payload_schedules is not None and n not in self.payload_schedules:
                defined = ", ".join(f"PAYLOAD[{k}]" for k in sorted(self.payload_schedules)) or "none"
                raise ProgramFault(f"PAYLOAD[{n}] is not defined in this cell (defined: {defined}; a [[payload]] "
                                   "table of the cell file defines one)")
            self.payload = n
            self.payloads.append((self.time, n))
        elif isinstance(op, ti.Override):
            value = regs.number(op.value)
            if not 0 < value <= 100:
                raise ProgramFault(f"OVERRIDE={value:g}% is outside 1..100 %")
            self.override = value
        elif isinstance(op, ti.Setting):
            self._setting(op)
        elif isinstance(op, ti.Application):
            self._application(op)
        elif isinstance(op, ti.Vision):
            raise ProgramFault("iRVision is not simulated: the virtual controller has no camera to run "
                               f"VISION {op.command}")
        else:
            raise ProgramFault(f"the virtual controller does not run {type(op).__name__} instructions")

    def _action(self, frame: Frame, action):
        if isinstance(action, ti.Jump):
            self._jump(frame, action.label)
        elif isinstance(action, ti.Call):
            self._call(action)
        elif isinstance(action, ti.Assign):
            self._assign(action)
        elif isinstance(action, ti.IOSet):
            self._io_set(action)
        else:
            raise ProgramFault(f"the virtual controller does not run {type(action).__name__} as a branch")

    def _setting(self, op: ti.Setting):
        if op.what == "timer":
            self.regs.timer(self.regs.index(ti.Ref("TIMER", op.args[0])), op.args[1].value)
        elif op.what == "condition_stmt":
            kind, condition = op.args
            if kind.value in ("OFFSET", "TOOL_OFFSET") and isinstance(condition, ti.Ref):
                self.offset_condition = condition
            else:
                raise ProgramFault(f"{kind.value} CONDITION is not run by the virtual controller (it cannot "
                                   "interrupt or shift moves by it)")
        elif op.what == "ualm":
            index = op.args[0] if op.args else None
            raise ProgramFault(f"UALM[{int(self.regs.number(index)) if index is not None else '?'}]: the program "
                               "raised a user alarm")
        elif op.what in ("message", "lock_stmt", "rsr", "prog_setting"):
            return
        elif op.what == "monitor":
            raise ProgramFault("MONITOR starts a condition monitor the virtual controller does not run")

    def _application(self, op: ti.Application):
        if not op.known:
            raise ProgramFault(f"'{op.name}' is an instruction or macro armtwin does not know: the virtual controller "
                               "cannot say what it does")
        base = next((name for name in ti.PATH_APPLICATIONS if op.name.startswith(name)), None)
        if base is not None:
            raise ProgramFault(f"{op.name} changes the path of the moves that follow; the virtual controller does "
                               "not run it")
        if op.name.startswith("PALLETIZING"):
            raise ProgramFault("palletizing is not run by the virtual controller")
        if op.name == "TC_ONLINE":
            raise ProgramFault("TC_ONLINE (servo-gun tooling) is not run by the virtual controller")

    def _jump(self, frame: Frame, label):
        n = int(self.regs.number(label))
        for k, other in enumerate(frame.program.instructions):
            if other.kind == "label" and other.op.index == n:
                frame.pc = k
                return
        raise ProgramFault(f"JMP to LBL[{n}], which is not defined")

    def _skip_block(self, program: Program, pc: int, stops: tuple[type, ...]) -> int:
        """Index after the matching ELSE/ENDIF of an IF … THEN whose body starts at pc."""
        depth = 0
        for k in range(pc, len(program.instructions)):
            op = program.instructions[k].op
            if isinstance(op, ti.IfThen):
                depth += 1
            elif isinstance(op, ti.EndIf) and depth:
                depth -= 1
            elif isinstance(op, stops) and depth == 0:
                return k + 1
        return len(program.instructions)

    def _select(self, frame: Frame, op: ti.Select):
        value = self.regs.value(op.register)
        k = frame.pc - 1
        cases = [(op.value, op.action)]
        while k + 1 < len(frame.program.instructions) and isinstance(frame.program.instructions[k + 1].op, ti.Case):
            k += 1
            case = frame.program.instructions[k].op
            cases.append((case.value, case.action))
        frame.pc = k + 1
        for case_value, action in cases:
            if case_value is None or self.regs.value(case_value) == value:
                self._action(frame, action)
                return

    def _after_endfor(self, program: Program, pc: int) -> int:
        """Index after the ENDFOR that closes the FOR whose body starts at pc."""
        depth = 0
        for k in range(pc, len(program.instructions)):
            op = program.instructions[k].op
            if isinstance(op, ti.For):
                depth += 1
            elif isinstance(op, ti.EndFor):
                if depth == 0:
                    return k + 1
                depth -= 1
        raise ProgramFault("FOR without ENDFOR")

    def _endfor(self, frame: Frame):
        depth = 0
        for k in range(frame.pc - 2, -1, -1):
            op = frame.program.instructions[k].op
            if isinstance(op, ti.EndFor):
                depth += 1
            elif isinstance(op, ti.For):
                if depth:
                    depth -= 1
                    continue
                value = self.regs.number(op.register) + (-1 if op.down else 1)
                self.regs.assign(op.register, value)
                stop = frame.loops[k]
                if (value >= stop) if op.down else (value <= stop):
                    frame.pc = k + 1
                return
        raise ProgramFault("ENDFOR without FOR")

    def _call(self, op: ti.Call):
        name = op.program if isinstance(op.program, str) else self.regs.value(op.program)
        if not isinstance(name, str) or not name:
            raise ProgramFault(f"{op.word} of a program named by {op.program.text()}, which holds no name")
        if op.run:
            raise ProgramFault(f"RUN {name} starts a task in parallel, which the virtual controller does not run")
        key = name.upper()
        if key not in self._programs:
            path = next((p for p in self.folder.glob("*") if p.stem.upper() == key and p.suffix.upper() == ".LS"), None)
            if path is None:
                raise ProgramFault(f"{op.word} {name}: no {name}.LS in {self.folder}")
            self._programs[key] = parse_file(path)
            self._check_group(self._programs[key])
        args = tuple(self.regs.value(a) for a in op.args)
        self.stack.append(Frame(self._programs[key], args=args))

    def _wait(self, frame: Frame, ins: Instruction, op: ti.WaitCondition):
        regs = self.regs
        regs.edge_since = self.time
        # TIMEOUT,LBL[] waits $WAITTMOUT hundredths of a second (3000 as shipped); a WAIT without one waits for ever,
        # so its search for a change ends after wait_timeout with a Deadlock
        limit = self.wait_timeout if op.timeout_label is None else regs.sysvars.get("$WAITTMOUT", WAITTMOUT) / 100.0
        deadline = self.time + limit
        while not regs.truth(op.condition):
            if not self.events or self.events[0][0] > deadline:
                self._advance(deadline)
                if op.timeout_label is not None:
                    self._jump(frame, op.timeout_label)
                    return
                raise Deadlock(self._deadlock_report(ins, op.condition))
            self._advance(self.events[0][0])

    def _deadlock_report(self, ins: Instruction, condition) -> str:
        signals = sorted({(r.kind, int(self.regs.number(r.index))) for r in _refs(condition) if r.kind in
                          ("DI", "DO", "RI", "RO", "UI", "UO", "SI", "SO", "GI", "GO", "AI", "AO", "F", "M")})
        states = ", ".join(f"{p}[{i}] is {'ON' if self.regs.io.get((p, i), 0.0) else 'OFF'}" for p, i in signals)
        rules = [r for r in self.io_script.rules if (r.then[0], r.then[1]) in signals]
        why = "no I/O rule sets it" if not rules else "the rules that set it are not triggered"
        return (f"{self.stack[-1].program.source}:{ins.line}: WAIT {ins.text[5:]} never became true in "
                f"{self.wait_timeout:g} s of simulated time (t = {self.time:.2f} s): {states or 'no signals'}; {why}")

    def _assign(self, op: ti.Assign):
        value = op.value
        if isinstance(value, ti.Ref) and value.kind == "P":
            pos = position_of_record(self.stack[-1].program, int(self.regs.number(value.index)))
            self.regs.assign(op.target, pos)
            return
        self.regs.assign(op.target, self.regs.value(value))

    def _string_assign(self, op: ti.StringAssign):
        args = [self.regs.value(a) for a in op.args]
        if op.function in ("STRLEN", "STR_LEN"):
            self.regs.assign(op.target, float(len(str(args[0]))))
        elif op.function == "SUBSTR":
            text, start, length = str(args[0]), int(args[1]), int(args[2])
            self.regs.assign(op.target, text[start - 1:start - 1 + length])
        else:
            found = str(args[0]).find(str(args[1]))
            self.regs.assign(op.target, float(found + 1))

    def _io_set(self, op: ti.IOSet, at: float | None = None):
        port, index = op.target.kind, self.regs.index(op.target)
        t = self.time if at is None else at
        if isinstance(op.value, ti.Pulse):
            self._set(port, index, 1.0, t) if at is None else self._schedule(t, (port, index, 1.0))
            self._schedule(t + (op.value.width_s if op.value.width_s is not None else DEFAULT_PULSE_S), (port, index, 0.0))
        else:
            value = self.regs.number(op.value)
            if at is None:
                self._set(port, index, value, t)
            else:
                self._schedule(t, (port, index, value))

    def _frame_set(self, op: ti.FrameSet):
        n = int(self.regs.number(op.index))
        pos = self.regs.value(op.source)
        if not isinstance(pos, Position) or pos.joints:
            raise ProgramFault(f"{op.frame}[{n}]= needs a Cartesian position")
        T = xyzwpr_to_pose(pos.values)
        if op.frame == "UFRAME":
            if n < 1:
                raise ProgramFault("UFRAME[0] is WORLD and cannot be set")
            self.frames.uframes[n] = T
        else:
            if n < 1:
                raise ProgramFault("UTOOL[0] is the faceplate and cannot be set")
            self.frames.utools[n] = Tool(f"UTOOL[{n}]", T)

    # ---- motion ---------------------------------------------------------------------------------------
    def _motion(self, frame: Frame, first: Instruction):
        """Plan the motion line and the CNT lines that follow it up to the next FINE, as one blended move."""
        group = [first]
        while group[-1].op.termination.kind != "FINE":
            k = frame.pc
            if k >= len(frame.program.instructions) or not isinstance(frame.program.instructions[k].op, ti.Motion):
                break
            group.append(frame.program.instructions[k])
            frame.pc += 1
        tool = self.frames.tool()
        moves, J = [], self.J
        for ins in group:
            try:
                move, J_next = self._move(ins.op, frame.program, J)
            except ProgramFault as exc:
                raise ProgramFault(f"{frame.program.source}:{ins.line}: line "
                                   f"{ins.number if ins.number is not None else '?'} '{ins.text}': {exc}") from None
            moves.append(move)
            J = J_next
        try:
            planned = plan_program(self.robot, tool, self.J, moves, self.rate_hz)
        except InputError as exc:
            raise ProgramFault(f"{frame.program.source}:{group[0].line}: {exc}") from None
        start = self.time
        self.motions.append((start, planned.trajectory))
        for ins, t0, t1 in zip(group, planned.starts, planned.ends):
            self.trace.append(TraceEntry(frame.program.name, ins.line, ins.number or 0, ins.text, start + t0,
                                         start + t1, ins.kind))
            for o in timed_actions(ins.op):
                seconds = self.regs.number(o.value) * (1e-3 if o.unit == "msec" else 1.0)
                at = start + (t1 - seconds if o.name == "TB" else t1 + seconds)
                self._io_set(o.action, at=max(start, at))
        self._advance(start + planned.trajectory.duration)
        self.J = planned.trajectory.J[-1].copy()

    def _move(self, m: ti.Motion, program: Program, J_from):
        regs = self.regs
        tool = self.frames.tool()
        pos = read_target(m.targets[-1], program, regs, self.frames)
        if not isinstance(pos, Position):
            raise ProgramFault(f"{m.targets[-1].text()} does not hold a position")
        target = incremental(pos, self.robot, J_from, self.frames) if m.option("INC") else to_target(pos, self.frames)
        target = apply_options(m, target, pos, regs, self.frames, self.offset_condition)
        via = None
        if len(m.targets) == 2:
            via_pos = read_target(m.targets[0], program, regs, self.frames)
            via = to_target(via_pos, self.frames)
            if via.pose is None:
                via = Target(pose=fk(self.robot, via.joints, tool))
        J_to = solve(self.robot, target, J_from, tool)
        broken = self.robot.limits.violations(J_to)
        if broken:
            raise ProgramFault(f"the target breaks a joint limit: {'; '.join(broken)}")
        move, note = build_move(m, target, J_from, J_to, self.robot, self.frames, regs, self.override, via,
                                f"line {m.targets[-1].text()}")
        if note is not None:
            self.notes.append(f"{program.source}: {m.text()}: {note}")
        return move, J_to


def _refs(e):
    """Every Ref in an expression."""
    if isinstance(e, ti.Ref):
        yield e
    for name in ("a", "b"):
        if hasattr(e, name):
            yield from _refs(getattr(e, name))

