"""Load and validate robot description files (TOML) into RobotModel.

Every field is checked; a bad file raises RobotFileError naming the file, the field and what was expected.
"""

from __future__ import annotations

import json
import math
import tomllib
from importlib import resources
from pathlib import Path

import numpy as np

from armtwin.conventions import deg_to_rad, mm_to_m, xyzwpr_to_pose
from armtwin.errors import RobotFileError
from armtwin.model.robot import (
    Drives,
    JOINT_NAMES,
    CoupledLimit,
    Geometry,
    LinkInertial,
    Limits,
    RobotModel,
    Tool,
)

DEFAULT_ROBOT = "r2000ic_210f"
INERTIAL_LINKS = ("base",) + JOINT_NAMES
GEOMETRY_KEYS = {
    "world_height_m": "world_height",
    "shoulder_offset_m": "a1",
    "upper_arm_m": "c2",
    "elbow_offset_m": "a2",
    "forearm_m": "c3",
    "wrist_to_faceplate_m": "c4",
}


def builtin_robots() -> list[str]:
    """Names of the robot files shipped in the package."""
    folder = resources.files("armtwin") / "robots"
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))


def load_robot(name_or_path: str | Path | None = None) -> RobotModel:
    """A shipped robot by name (default r2000ic_210f), or a user's own TOML file by path."""
    name = str(name_or_path or DEFAULT_ROBOT)
    if name in builtin_robots():
        text = (resources.files("armtwin") / "robots" / f"{name}.toml").read_text(encoding="utf-8")
        return parse_robot(text, source=f"{name}.toml")
    path = Path(name)
    if not path.is_file():
        raise RobotFileError(name, "file", f"no such robot file, and not a built-in robot "
                                           f"(built-in: {', '.join(builtin_robots())})")
    return parse_robot(read_text(path), source=str(path))


def read_text(path: Path) -> str:
    """The UTF-8 text of a data file, or a RobotFileError that names it (a binary file, another encoding)."""
    try:
        return path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise RobotFileError(str(path), "file", f"not UTF-8 text (byte {exc.start} is 0x{exc.object[exc.start]:02x}): "
                                                "is it a TOML file?") from None


def read_toml(text: str, source: str) -> dict:
    """The tables of a TOML text, or a RobotFileError that names the file."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise RobotFileError(source, "syntax", f"not valid TOML: {exc}") from None


def parse_robot(text: str, source: str = "<robot>") -> RobotModel:
    """Parse and validate the text of a robot file."""
    data = read_toml(text, source)
    f = Fields(source)
    robot = f.table(data, "robot")
    name = f.string(robot, "robot.name")
    geometry = _geometry(f, f.table(data, "geometry"))
    limits = _limits(f, f.table(data, "limits"))
    poses = {key: deg_to_rad(f.vector(data["poses"], f"poses.{key}", 6))
             for key in f.table(data, "poses")}
    for required in ("qz", "qr", "qs", "qn"):
        if required not in poses:
            raise RobotFileError(source, f"poses.{required}", "missing standard pose (qz, qr, qs, qn are required)")
    tools = {key: _tool(f, key, value) for key, value in f.table(data, "tools", optional=True).items()}
    inertials = _inertials(f, data.get("inertia"))
    drives = _drives(f, f.table(data, "drives"))
    mount = f.table(data, "mount", optional=True)
    T_mount = xyzwpr_to_pose(f.vector(mount, "mount.xyzwpr", 6)) if "xyzwpr" in mount else np.eye(4)
    return RobotModel(
        name=name,
        title=f.string(robot, "robot.title") if "title" in robot else name,
        geometry=geometry,
        limits=limits,
        poses=poses,
        tools=tools,
        T_mount=T_mount,
        drives=drives,
        inertials=inertials,
        payload_kg=f.number(robot, "robot.payload_kg", positive=True) if "payload_kg" in robot else None,
        reach_m=f.number(robot, "robot.reach_m", positive=True) if "reach_m" in robot else None,
        tcp_speed=(float(mm_to_m(f.number(robot, "robot.tcp_speed_mm_s", positive=True)))
                   if "tcp_speed_mm_s" in robot else None),
        source=source,
        inertia_source=str(data["inertia"].get("source", "")) if inertials else "",
    )


def shown(value) -> str:
    """A TOML value as the file writes it (a table by name), not as Python prints it."""
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, list):
        return "[" + ", ".join(shown(v) for v in value) + "]"
    return str(value)


class Fields:
    """Typed field access that names the field in every error."""

    def __init__(self, source: str):
        self.source = source

    def fail(self, field: str, message: str):
        raise RobotFileError(self.source, field, message)

    def _get(self, table: dict, dotted: str):
        key = dotted.rsplit(".", 1)[-1]
        if key not in table:
            self.fail(dotted, "missing required key")
        return table[key]

    def table(self, table: dict, dotted: str, optional: bool = False) -> dict:
        if optional and dotted.rsplit(".", 1)[-1] not in table:
            return {}
        value = self._get(table, dotted)
        if not isinstance(value, dict):
            self.fail(dotted, f"expected a table, got {type(value).__name__}")
        return value

    def string(self, table: dict, dotted: str) -> str:
        value = self._get(table, dotted)
        if not isinstance(value, str) or not value:
            self.fail(dotted, f"expected a non-empty string, got {shown(value)}")
        return value

    def number(self, table: dict, dotted: str, positive: bool = False, nonnegative: bool = False) -> float:
        value = self._get(table, dotted)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            self.fail(dotted, f"expected a finite number, got {shown(value)}")
        if positive and value <= 0:
            self.fail(dotted, f"expected a positive number, got {shown(value)}")
        if nonnegative and value < 0:
            self.fail(dotted, f"expected a number >= 0, got {shown(value)}")
        return float(value)

    def vector(self, table: dict, dotted: str, length: int) -> np.ndarray:
        value = self._get(table, dotted)
        if not isinstance(value, list):
            self.fail(dotted, f"expected a list of {length} numbers, got {type(value).__name__}")
        if len(value) != length:
            self.fail(dotted, f"expected {length} numbers, got {len(value)}")
        for i, item in enumerate(value):
            if isinstance(item, bool) or not isinstance(item, (int, float)) or not math.isfinite(item):
                self.fail(f"{dotted}[{i}]", f"expected a finite number, got {shown(item)}")
        return np.array(value, dtype=float)


def _geometry(f: Fields, table: dict) -> Geometry:
    values = {attr: f.number(table, f"geometry.{key}", nonnegative=True) for key, attr in GEOMETRY_KEYS.items()}
    for key in ("upper_arm_m", "forearm_m"):
        if values[GEOMETRY_KEYS[key]] == 0:
            f.fail(f"geometry.{key}", "must be positive")
    return Geometry(**values)


def _limits(f: Fields, table: dict) -> Limits:
    lower = f.vector(table, "limits.lower_deg", 6)
    upper = f.vector(table, "limits.upper_deg", 6)
    for i, joint in enumerate(JOINT_NAMES):
        if lower[i] >= upper[i]:
            f.fail(f"limits.lower_deg[{i}]", f"{joint} lower limit {lower[i]} is not below its upper limit {upper[i]}")
    speed = f.vector(table, "limits.speed_deg_s", 6)
    for i, joint in enumerate(JOINT_NAMES):
        if speed[i] <= 0:
            f.fail(f"limits.speed_deg_s[{i}]", f"{joint} speed must be positive, got {speed[i]}")
    coupled = []
    entries = table.get("coupled", [])
    if not isinstance(entries, list):
        f.fail("limits.coupled", "expected an array of tables ([[limits.coupled]])")
    for k, entry in enumerate(entries):
        where = f"limits.coupled[{k}]"
        if not isinstance(entry, dict):
            f.fail(where, "expected a table")
        coefficients = f.vector(entry, f"{where}.coefficients", 6)
        if not np.any(coefficients):
            f.fail(f"{where}.coefficients", "all coefficients are zero")
        lo = f.number(entry, f"{where}.lower_deg")
        hi = f.number(entry, f"{where}.upper_deg")
        if lo >= hi:
            f.fail(f"{where}.lower_deg", f"lower {lo} is not below upper {hi}")
        coupled.append(CoupledLimit(
            name=f.string(entry, f"{where}.name") if "name" in entry else f"coupled limit {k}",
            coefficients=coefficients, lower=float(deg_to_rad(lo)), upper=float(deg_to_rad(hi)),
            source=entry.get("source", "")))
    return Limits(lower=deg_to_rad(lower), upper=deg_to_rad(upper), speed=deg_to_rad(speed),
                  coupled=tuple(coupled))


def _drives(f: Fields, table: dict) -> Drives:
    vectors = {}
    for key, strictly in (("torque_limit_nm", True), ("acceleration_deg_s2", True), ("armature_kgm2", False),
                          ("coulomb_nm", False), ("viscous_nms_rad", False)):
        v = f.vector(table, f"drives.{key}", 6)
        bad = np.flatnonzero(v <= 0 if strictly else v < 0)
        if bad.size:
            i = int(bad[0])
            f.fail(f"drives.{key}[{i}]", f"{JOINT_NAMES[i]} must be {'positive' if strictly else 'zero or more'}, "
                                         f"got {v[i]}")
        vectors[key] = v
    return Drives(torque_limit=vectors["torque_limit_nm"], acceleration=deg_to_rad(vectors["acceleration_deg_s2"]),
                  armature=vectors["armature_kgm2"],
                  coulomb=vectors["coulomb_nm"], viscous=vectors["viscous_nms_rad"],
                  smoothing_velocity=float(deg_to_rad(f.number(table, "drives.smoothing_velocity_deg_s",
                                                               positive=True))),
                  source=str(table.get("source", "assumed")))


def _tool(f: Fields, name: str, table) -> Tool:
    where = f"tools.{name}"
    if not isinstance(table, dict):
        f.fail(where, "expected a table")
    inertia = f.vector(table, f"{where}.inertia_kgm2", 6) if "inertia_kgm2" in table else np.zeros(6)
    return Tool(
        name=name,
        T_faceplate_tcp=xyzwpr_to_pose(f.vector(table, f"{where}.xyzwpr", 6)),
        mass=f.number(table, f"{where}.mass_kg", nonnegative=True) if "mass_kg" in table else 0.0,
        com=mm_to_m(f.vector(table, f"{where}.com_mm", 3)) if "com_mm" in table else np.zeros(3),
        inertia=_inertia_matrix(f, f"{where}.inertia_kgm2", inertia),
        description=str(table.get("description", "")),
    )


def _inertia_matrix(f: Fields, where: str, v: np.ndarray) -> np.ndarray:
    """Symmetric tensor from (ixx, iyy, izz, ixy, ixz, iyz); must be positive semi-definite."""
    ixx, iyy, izz, ixy, ixz, iyz = v
    inertia = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    if np.linalg.eigvalsh(inertia).min() < -1e-9:
        f.fail(where, "inertia tensor is not positive semi-definite")
    return inertia


def _inertials(f: Fields, table) -> tuple[LinkInertial, ...]:
    if table is None:
        return ()
    if not isinstance(table, dict):
        f.fail("inertia", "expected a table")
    links = []
    for link in INERTIAL_LINKS:
        v = f.vector(table, f"inertia.{link}", 10)
        if v[0] <= 0:
            f.fail(f"inertia.{link}[0]", f"mass must be positive, got {v[0]}")
        links.append(LinkInertial(link, float(v[0]), v[1:4], _inertia_matrix(f, f"inertia.{link}", v[4:])))
    return tuple(links)
