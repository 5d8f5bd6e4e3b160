"""What the `tp` commands share: programs with the cell that judges them."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from armtwin.cell import Cell, load_cell
from armtwin.errors import ParseError
from armtwin.model import load_robot
from armtwin.tp.check import Frames, check
from armtwin.tp.parse import parse_file


def cell_frames(cell: Cell) -> Frames:
    """UF 0 = WORLD and the cell's UF; UT 0 = the faceplate and UT 1 = the cell's tool."""
    robot = load_robot(cell.robot)
    return Frames({0: np.eye(4), 1: cell.T_uframe}, {0: None, 1: robot.tool(cell.tool)})


def check_files(paths: list[Path], cell_name: str | None = None) -> dict:
    """{"ok", "diagnostics": [{"file", "line", "col", "severity", "code", "message"}]} over the files."""
    cell = load_cell(cell_name)
    robot = load_robot(cell.robot)
    frames = cell_frames(cell)
    diagnostics = []
    for path in paths:
        try:
            program = parse_file(path)
        except ParseError as exc:
            diagnostics.append({"file": str(path), "line": exc.line, "col": exc.col, "severity": "error",
                                "code": "parse-error", "message": exc.message + (f": {exc.text}" if exc.text else "")})
            continue
        diagnostics += [{"file": str(path), **d.as_dict()} for d in check(program, robot, frames)]
    return {"ok": not any(d["severity"] == "error" for d in diagnostics), "diagnostics": diagnostics}
