"""Shapes of the cell and the arm: obstacles, the tool and the charge as read from a cell file, and FANUC's
collision meshes of the arm's links.

A cell file gives shapes in WORLD in its own units (mm, deg); they are held here in SI. A shape's frame is its
centre: a box spans ±size/2 along its axes, a cylinder ±length/2 along its z axis, a mesh is given in its own
file's frame (metres, binary or ASCII STL). Errors name the entry and the field.
"""

from __future__ import annotations

import functools
import struct
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from armtwin.conventions import mm_to_m, xyzwpr_to_pose
from armtwin.model.loader import Fields

SHAPES = ("box", "cylinder", "sphere", "mesh")
#: The arm's links in chain order, as the meshes and the collision model name them.
LINKS = ("base_link", "J1", "J2", "J3", "J4", "J5", "J6")
MESH_FILES = dict(zip(LINKS, ("base", "j1", "j2", "j3", "j4", "j5", "j6")))


@dataclass(frozen=True)
class Box:
    size: np.ndarray  # (3,) full edge lengths along x y z, m


@dataclass(frozen=True)
class Cylinder:
    radius: float  # m
    length: float  # m, along the shape's z axis, centred


@dataclass(frozen=True)
class Sphere:
    radius: float  # m


@dataclass(frozen=True)
class Mesh:
    vertices: np.ndarray  # (V, 3) m, in the mesh's frame
    triangles: np.ndarray  # (F, 3) vertex indices
    file: str = ""


Shape = Box | Cylinder | Sphere | Mesh


@dataclass(frozen=True)
class Body:
    """A named shape placed in a frame: WORLD for obstacles, the faceplate for the tool and the charge."""

    name: str
    shape: Shape
    T_frame_body: np.ndarray
    station: str | None = None
    state: str | None = None  # present only while its station is in this state (e.g. the closed mould)


@dataclass(frozen=True)
class CellGeometry:
    """The cell's obstacles (WORLD), the tool's and the charge's shapes (faceplate frame), the clearance the
    arm must keep (m). A cell without geometry has none of them."""

    obstacles: tuple[Body, ...] = ()
    tool: tuple[Body, ...] = ()
    charge: Body | None = None
    clearance: float = 0.0
    floor_z: float | None = None  # WORLD z of the floor the base stands on (m); None: no floor check

    def obstacles_in(self, states: dict[str, str]) -> tuple[Body, ...]:
        """The obstacles present when each station is in the given state (stations not named: any state
        attached obstacle is left out)."""
        return tuple(b for b in self.obstacles if b.state is None or states.get(b.station) == b.state)


def read_stl(path: str | Path) -> Mesh:
    """A triangle mesh from a binary or ASCII STL file, vertices merged (m as stored)."""
    data = Path(path).read_bytes()
    if len(data) >= 84:
        count = struct.unpack("<I", data[80:84])[0]
        if 84 + 50 * count == len(data):
            record = np.dtype([("normal", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")])
            corners = np.frombuffer(data, dtype=record, count=count, offset=84)["v"].reshape(-1, 3)
            return _merged(corners.astype(float), str(path))
    text = data.decode("ascii", errors="replace")
    corners = [line.split()[1:4] for line in text.splitlines() if line.strip().startswith("vertex")]
    if not corners or len(corners) % 3:
        raise ValueError(f"{path}: not an STL file (no binary header that fits, no ASCII facets)")
    return _merged(np.array(corners, dtype=float), str(path))


def _merged(corners: np.ndarray, file: str) -> Mesh:
    vertices, index = np.unique(np.round(corners, 9), axis=0, return_inverse=True)
    return Mesh(vertices, index.reshape(-1, 3), file)


def arm_meshes(robot_name: str) -> dict[str, Mesh]:
    """FANUC's collision meshes of the R-2000iC/210F, one per link in its URDF frame (meshes/NOTICE); the iB has
    none published, so every R-2000i/210F variant uses the iC's."""
    return {link: _shipped_mesh(mesh_file(robot_name, link)) for link in LINKS}


@functools.lru_cache(maxsize=None)
def _shipped_mesh(path: Path) -> Mesh:
    """A mesh shipped with armtwin, read once per process (its arrays read-only: every collision world shares it)."""
    mesh = read_stl(path)
    mesh.vertices.setflags(write=False)
    mesh.triangles.setflags(write=False)
    return mesh


def mesh_file(robot_name: str, link: str) -> Path:
    """The STL file of a link's collision mesh (every R-2000i/210F variant uses the iC's)."""
    return Path(str(resources.files("armtwin") / "meshes" / "r2000ic_210f" / f"{MESH_FILES[link]}.stl"))


def surface_points(mesh: Mesh, spacing: float) -> np.ndarray:
    """Points on the mesh's surface no farther than `spacing` (m) from any surface point: the vertices, and
    a barycentric grid on every triangle whose longest edge is longer than the spacing."""
    corners = mesh.vertices[mesh.triangles]
    a, b, c = corners[:, 0], corners[:, 1], corners[:, 2]
    longest = np.max(np.stack([np.linalg.norm(b - a, axis=1), np.linalg.norm(c - a, axis=1),
                               np.linalg.norm(c - b, axis=1)]), axis=0)
    n_of = np.ceil(longest / spacing).astype(int)
    points = [mesh.vertices]
    for n in np.unique(n_of[n_of > 1]):
        i, j = np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij")
        keep = i + j <= n
        u, v = (i[keep] / n)[None, :, None], (j[keep] / n)[None, :, None]
        sel = n_of == n
        points.append((a[sel][:, None] + u * (b[sel] - a[sel])[:, None] + v * (c[sel] - a[sel])[:, None]).reshape(-1, 3))
    return np.vstack(points)


def shape_points(shape: Shape, spacing: float) -> np.ndarray:
    """Surface points of any shape in its own frame (for fitting spheres and for drawing)."""
    if isinstance(shape, Mesh):
        return surface_points(shape, spacing)
    if isinstance(shape, Sphere):
        return np.array([[0.0, 0.0, 0.0]])
    if isinstance(shape, Cylinder):
        n = max(8, int(np.ceil(2 * np.pi * shape.radius / spacing)))
        m = max(2, int(np.ceil(shape.length / spacing)) + 1)
        a = 2 * np.pi * np.arange(n) / n
        z = np.linspace(-shape.length / 2, shape.length / 2, m)
        ring = np.stack([shape.radius * np.cos(a), shape.radius * np.sin(a)], axis=1)
        return np.vstack([np.column_stack([np.tile(ring, (m, 1)), np.repeat(z, n)]), [[0, 0, -shape.length / 2],
                                                                                      [0, 0, shape.length / 2]]])
    half = shape.size / 2
    axes = [np.linspace(-h, h, max(2, int(np.ceil(2 * h / spacing)) + 1)) for h in half]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    return grid[np.any(np.isclose(np.abs(grid), half), axis=1)]


def parse_shape(f: Fields, entry: dict, where: str, folder: Path | None) -> Shape:
    """A shape from its cell-file entry: `shape` and `size_mm` (box: x y z; cylinder: radius, length;
    sphere: radius) or `file` (mesh, metres, relative to the cell file)."""
    kind = f.string(entry, f"{where}.shape")
    if kind not in SHAPES:
        f.fail(f"{where}.shape", f"expected one of {', '.join(SHAPES)}, got {kind!r}")
    if kind == "mesh":
        name = f.string(entry, f"{where}.file")
        path = (folder / name) if folder is not None else Path(name)
        try:
            return read_stl(path)
        except (OSError, ValueError) as exc:
            f.fail(f"{where}.file", f"cannot read mesh {path}: {exc}")
    length = {"box": 3, "cylinder": 2, "sphere": 1}[kind]
    size = mm_to_m(f.vector(entry, f"{where}.size_mm", length))
    if np.any(size <= 0):
        f.fail(f"{where}.size_mm", "every dimension must be positive (mm)")
    if kind == "box":
        return Box(size)
    if kind == "cylinder":
        return Cylinder(float(size[0]), float(size[1]))
    return Sphere(float(size[0]))


def parse_body(f: Fields, entry, where: str, folder: Path | None, pose_key: str = "pose") -> Body:
    if not isinstance(entry, dict):
        f.fail(where, f"expected a table, got {type(entry).__name__}")
    name = f.string(entry, f"{where}.name")
    where = f"{where} ({name})"
    shape = parse_shape(f, entry, where, folder)
    T = xyzwpr_to_pose(f.vector(entry, f"{where}.{pose_key}", 6))
    station = f.string(entry, f"{where}.station") if "station" in entry else None
    state = f.string(entry, f"{where}.state") if "state" in entry else None
    if state is not None and station is None:
        f.fail(f"{where}.state", "a state needs the station it belongs to (station = ...)")
    return Body(name, shape, T, station, state)


def parse_geometry(f: Fields, data: dict, folder: Path | None) -> CellGeometry:
    """[[obstacle]] (WORLD), [[tool_shape]] (faceplate frame), [charge].size_mm (a box centred on the TCP),
    [cell].clearance_mm and [cell].floor_z_mm."""
    obstacles = _bodies(f, data, "obstacle", folder)
    tool = _bodies(f, data, "tool_shape", folder)
    names = [b.name for b in obstacles + tool]
    for name in names:
        if names.count(name) > 1:
            f.fail("obstacle", f"the name {name!r} is used twice")
    cell, charge_table = data.get("cell", {}), data.get("charge", {})
    charge = None
    if "size_mm" in charge_table:
        size = mm_to_m(f.vector(charge_table, "charge.size_mm", 3))
        if np.any(size <= 0):
            f.fail("charge.size_mm", "every dimension must be positive (mm)")
        charge = Body("charge", Box(size), np.eye(4))
    clearance = mm_to_m(f.number(cell, "cell.clearance_mm", nonnegative=True)) if "clearance_mm" in cell else 0.0
    floor = mm_to_m(f.number(cell, "cell.floor_z_mm")) if "floor_z_mm" in cell else None
    return CellGeometry(obstacles, tool, charge, clearance, floor)


def _bodies(f: Fields, data: dict, key: str, folder: Path | None) -> tuple[Body, ...]:
    entries = data.get(key, [])
    if not isinstance(entries, list):
        f.fail(key, f"expected an array of tables ([[{key}]]), got {type(entries).__name__}")
    return tuple(parse_body(f, e, f"{key}[{number}]", folder)
                 for number, e in enumerate(entries, start=1))
