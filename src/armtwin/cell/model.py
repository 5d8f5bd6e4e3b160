"""Cell: the constants of a production cell, read from a TOML file (cells/*.toml).

Positions are given as the TP program gives them, X Y Z (mm) W P R (deg) in the cell's user frame, and held
here as WORLD poses (m) of the TCP: in [positions], or read from the /POS of the cell's program
(`[cell].positions_program`, P[n] as position Pn), so that a program's points are written once. Every field is
checked; a bad file raises RobotFileError naming the file and the field.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np

from armtwin.cell.geometry import CellGeometry, parse_geometry
from armtwin.cell.line import LineSpec, parse_line
from armtwin.cell.payloads import PayloadSchedule, parse_payloads
from armtwin.cell.stations import Station, parse_stations, validate_obstacle_stations
from armtwin.cell.thermal import ThermalModel, parse_thermal
from armtwin.conventions import xyzwpr_to_pose
from armtwin.errors import InputError, RobotFileError
from armtwin.kinematics import Config
from armtwin.model.loader import Fields, read_text, read_toml
from armtwin.model.robot import freeze_arrays, frozen_array

DEFAULT_CELL = "thesis_cell"


@dataclass(frozen=True)
class TransferSpec:
    """The hot transfer: position names for pick, retreat, vias, approach and place, and the TP program's
    own motion for it (J % and L mm/sec) and the thesis's point interval (s)."""

    pick: str
    retreat: str | None
    vias: tuple[str, ...]
    approach: str | None
    place: str
    tp_joint_percent: float
    tp_linear_mm_s: float
    thesis_point_interval_s: float

    @property
    def names(self) -> list[str]:
        """Every position on the way, in order."""
        return [self.pick, *([self.retreat] if self.retreat else []), *self.vias,
                *([self.approach] if self.approach else []), self.place]


@dataclass(frozen=True)
class Cell:
    """A cell: its robot and tool names, user frame, CONFIG, the charge, named positions (WORLD TCP poses)."""

    name: str
    title: str
    robot: str
    tool: str
    T_uframe: np.ndarray
    config: Config
    charge_kg: float
    charge_accel_limit: float
    positions: dict[str, np.ndarray]
    transfer: TransferSpec
    source: str = ""
    thermal: ThermalModel | None = None
    line: LineSpec | None = None
    geometry: CellGeometry = field(default_factory=CellGeometry)
    stations: tuple[Station, ...] = ()
    payloads: dict[int, PayloadSchedule] = field(default_factory=dict)  # PAYLOAD[n] schedules (cell/payloads.py)

    def station(self, name: str) -> Station:
        for s in self.stations:
            if s.name == name:
                return s
        raise KeyError(f"cell {self.name} has no station {name!r} (known: {', '.join(s.name for s in self.stations)})")

    def __post_init__(self):
        freeze_arrays(self, "T_uframe")
        object.__setattr__(self, "positions", {name: frozen_array(T) for name, T in self.positions.items()})

    def pose(self, name: str) -> np.ndarray:
        if name not in self.positions:
            raise KeyError(f"cell {self.name} has no position {name!r} (known: {', '.join(self.positions)})")
        return self.positions[name]


def builtin_cells() -> list[str]:
    """Names of the cell files shipped in the package (a cell's I/O script, NAME_io.toml, is not a cell)."""
    folder = resources.files("armtwin") / "cells"
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml") and not p.name.endswith("_io.toml"))


def program_positions(f: Fields, cell: dict, folder: Path | None, config: Config) -> dict[str, np.ndarray]:
    """The cartesian positions of `[cell].positions_program`'s /POS as X Y Z W P R (mm, deg) in UF 1, named Pn:
    a built-in program's name (programs/NAME.LS) or a .LS file relative to the cell file. Each must be in UF 1
    with the cell's CONFIG."""
    from armtwin.errors import ParseError
    from armtwin.tp.parse import parse_file

    field = "cell.positions_program"
    name = f.string(cell, field)
    builtin = Path(str(resources.files("armtwin") / "programs" / f"{name}.LS"))
    path = builtin if builtin.is_file() else (folder or Path(".")) / name
    if not path.is_file():
        f.fail(field, f"no built-in program {name!r} and no file {path}")
    try:
        program = parse_file(path)
    except (ParseError, OSError) as exc:
        f.fail(field, f"{path} does not parse: {exc}")
    positions = {}
    for record in program.positions:
        group = record.groups[0]
        where = f"{field} ({path.name} P[{record.index}])"
        if not (group.cartesian and group.initialised):
            f.fail(where, "expected an initialised cartesian position")
        if group.uf != 1:
            f.fail(where, f"expected UF : 1 (the cell's user frame), got UF : {group.uf}")
        try:
            same = Config.parse(group.config) == config
        except InputError as exc:
            f.fail(where, str(exc))
        if not same:
            f.fail(where, f"expected the cell's CONFIG '{config}', got '{group.config}'")
        positions[f"P{record.index}"] = np.array([group.value(k) for k in ("X", "Y", "Z", "W", "P", "R")])
    return positions


def load_cell(name_or_path: str | Path | None = None) -> Cell:
    """A built-in cell by name (default: the thesis's) or a cell file by path."""
    name = DEFAULT_CELL if name_or_path is None else str(name_or_path)
    if name in builtin_cells():
        folder = resources.files("armtwin") / "cells"
        return parse_cell((folder / f"{name}.toml").read_text(encoding="utf-8"), f"{name}.toml", Path(str(folder)))
    path = Path(name)
    if not path.is_file():
        raise RobotFileError(name, "file", f"no such cell file, and not a built-in cell ({', '.join(builtin_cells())})")
    return parse_cell(read_text(path), str(path), path.parent)


def parse_cell(text: str, source: str = "<cell>", folder: Path | None = None) -> Cell:
    """A cell from the text of its file; mesh files are found relative to `folder`."""
    data = read_toml(text, source)
    f = Fields(source)
    cell = f.table(data, "cell")
    charge = f.table(data, "charge")
    T_uframe = xyzwpr_to_pose(f.vector(cell, "cell.uframe_xyzwpr", 6))
    try:
        config = Config.parse(f.string(cell, "cell.config"))
    except InputError as exc:
        raise RobotFileError(source, "cell.config", str(exc)) from None
    table = f.table(data, "positions", optional="positions_program" in cell)
    written = {key: f.vector(table, f"positions.{key}", 6) for key in table}
    if "positions_program" in cell:
        read = program_positions(f, cell, folder, config)
        for key in sorted(set(read) & set(written)):
            f.fail(f"positions.{key}", f"{key} is also P[{key[1:]}] of {cell['positions_program']}'s /POS: "
                                       "keep one (the program's)")
        written = {**read, **written}
    positions = {key: T_uframe @ xyzwpr_to_pose(xyzwpr) for key, xyzwpr in written.items()}
    table = f.table(data, "transfer")
    vias = table.get("vias", [])
    if not isinstance(vias, list) or not all(isinstance(v, str) for v in vias):
        f.fail("transfer.vias", "expected a list of position names")
    spec = TransferSpec(
        pick=f.string(table, "transfer.pick"),
        retreat=f.string(table, "transfer.retreat") if "retreat" in table else None,
        vias=tuple(vias),
        approach=f.string(table, "transfer.approach") if "approach" in table else None,
        place=f.string(table, "transfer.place"),
        tp_joint_percent=f.number(table, "transfer.tp_joint_percent", positive=True),
        tp_linear_mm_s=f.number(table, "transfer.tp_linear_mm_s", positive=True),
        thesis_point_interval_s=f.number(table, "transfer.thesis_point_interval_s", positive=True))
    for name in spec.names:
        if name not in positions:
            f.fail("transfer", f"position {name!r} is not in [positions]")
    charge_kg = f.number(charge, "charge.mass_kg", nonnegative=True)
    thermal = parse_thermal(f, f.table(data, "thermal"), charge_kg) if "thermal" in data else None
    line = parse_line(f, f.table(data, "line")) if "line" in data else None
    geometry = parse_geometry(f, data, folder)
    stations = parse_stations(f, data, positions, folder)
    validate_obstacle_stations(f, geometry.obstacles, stations)
    return Cell(name=f.string(cell, "cell.name"), title=f.string(cell, "cell.title"), robot=f.string(cell, "cell.robot"),
                tool=f.string(cell, "cell.tool"), T_uframe=T_uframe, config=config,
                charge_kg=charge_kg,
                charge_accel_limit=f.number(charge, "charge.accel_limit_m_s2", positive=True),
                positions=positions, transfer=spec, source=source, geometry=geometry, stations=stations,
                thermal=thermal, line=line, payloads=parse_payloads(f, data))
