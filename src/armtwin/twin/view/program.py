"""A TP program stepped on the twin: armtwin's TP interpreter executes one line at a time from where the arm
is; a motion line's planned motion goes to the arm as joint points (as `twin run` sends it), through the
commander and so the gate. The line running and the state are what the pendant highlights and OPC UA's
TaskControls shows.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from armtwin.errors import ArmtwinError
from armtwin.twin.bridges.opcua import ProgramState
from armtwin.twin.live import Commander

#: s between the joint points sampled from a motion line's planned motion (as `twin run --step`).
POINT_STEP_S = 0.25


class ProgramStepper:
    """One loaded program: `step()` runs its next line; a motion line is sent and waited for."""

    def __init__(self, path: Path, cell_name: str | None, commander: Commander, J_start: np.ndarray,
                 state: ProgramState, speed_pct: float, io_path: Path | None = None):
        from armtwin.cell import load_cell
        from armtwin.cell.cell_io import load_cell_io
        from armtwin.cell.programs import cell_frames, default_io_path
        from armtwin.model import load_robot
        from armtwin.tp.interpreter import VirtualController
        from armtwin.tp.parse import parse_file

        self.program = parse_file(path)
        cell = load_cell(cell_name)
        robot = load_robot(cell.robot)
        io = load_cell_io(cell, io_path if io_path is not None else default_io_path()).io_script()
        self.tp = VirtualController(self.program, robot, cell_frames(cell, robot), io, folder=path.parent,
                                    J_start=np.asarray(J_start, dtype=float))
        self.commander, self.state, self.speed_pct = commander, state, speed_pct
        self.lines = path.read_text(encoding="utf-8", errors="replace").splitlines()
        self.file_line = 0  # the line of the file last run (the TP line number goes to `state.line`)
        state.name, state.line, state.state = self.program.name, 0, "loaded"

    @property
    def finished(self) -> bool:
        return self.tp.finished

    def step(self, timeout_s: float = 60.0) -> str:
        """Run the next line; the line's text, or why it stopped."""
        if self.commander.busy:
            return "a motion is still running"
        motions = len(self.tp.motions)
        try:
            entry = self.tp.step()
        except ArmtwinError as exc:
            self.state.state = "fault"
            return f"fault: {exc}"
        if entry is None:
            self.state.state = "ended" if self.tp.finished else self.state.state
            return "returned"
        self.file_line = entry.line
        self.state.line, self.state.state = entry.number, "running"
        for _, trajectory in self.tp.motions[motions:]:
            t = np.append(np.arange(POINT_STEP_S, trajectory.duration, POINT_STEP_S), trajectory.duration)
            self.commander.submit(trajectory.at(t)[0], self.speed_pct, "view")
            self.commander.wait(timeout_s)
            last = self.commander.results[-1] if self.commander.results else None
            if last is None or not last.reached:
                self.state.state = "fault"
                return f"line {entry.number}: {last.message if last else 'no motion result'}"
        self.state.state = "ended" if self.tp.finished else "paused"
        return f"line {entry.number}: {entry.text}"
