"""The collision world: the arm's links (FANUC's meshes), the tool and the charge, the cell's obstacles, and
the pairs of bodies that are checked, as constants (CollisionModel) apart from the working state
(CollisionData), in pinocchio's shape: `compute_distances(model, data, J)` as pinocchio's
`computeDistances(model, data, geom, gdata, q)`.

The exact model is a pinocchio GeometryModel of coal shapes (the link meshes as OBBRSS trees, the cell's boxes,
cylinders, spheres and meshes). Beside it, `spheres` holds the approximate model (spheres that cover every
body, cell/spheres.py) that the compiled kernels screen with.

Pairs: every arm body against every obstacle (the base link not against the floor it stands on), and the arm
against itself between non-adjacent bodies: links two or more apart in the chain (but the wrist's own pairs, WRIST_PAIRS), the tool and the charge
against every link but J5 and J6 (the wrist they are mounted on); pairs already touching at the zero pose are
left out (the meshes' housings overlap at J1/J2 and J2/J3 there by construction).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin

from armtwin.cell.geometry import LINKS, Body, Box, CellGeometry, Cylinder, Shape, Sphere, arm_meshes
from armtwin.cell.spheres import SphereModel, fit_sphere_model
from armtwin.conventions import pendant_to_serial
from armtwin.dynamics import build_dynamics
from armtwin.dynamics.model import _joint_frame
from armtwin.model.chain import serial_chain
from armtwin.model.robot import RobotModel, Tool

#: The wrist's own pairs: they depend on J4..J6 alone, and the joint limits keep them apart (a sweep of J4, J5,
#: J6 over their ranges keeps at least 17 mm on the meshes, tests/test_cell_collision.py), so they are left out
#: unless asked for (`wrist_pairs=True`); the sphere model, too coarse for a gap that small, never screens them.
WRIST_PAIRS = frozenset({("J3", "J5"), ("J3", "J6"), ("J4", "J6")})
#: Size of the floor slab (m) put under the floor height: larger than any reach of the arm.
FLOOR_SLAB = np.array([20.0, 20.0, 1.0])


@dataclass(frozen=True)
class CollisionModel:
    """Constants of one collision world.

    `names` are the bodies of the GeometryModel in order (arm first, then obstacles); `arm_link[k]` is the
    chain index (0 = base_link … 6 = J6) of arm body k; `pairs` lists (a, b) body indices that are checked,
    self pairs first (`n_self`); `clearance` the distance (m) the cell asks the arm to keep.
    `T_world_robot` places the robot's WORLD frame in the cell's WORLD (identity: where the cell file has it);
    `shapes` are the bodies' armtwin shapes (for drawing).
    """

    robot: RobotModel
    tool: Tool | None
    pin_model: pin.Model
    geom: pin.GeometryModel
    names: tuple[str, ...]
    arm_link: tuple[int, ...]
    pairs: tuple[tuple[int, int], ...]
    n_self: int
    clearance: float
    T_world_robot: np.ndarray
    spheres: SphereModel
    shapes: tuple[Shape, ...] = ()

    @property
    def n_arm(self) -> int:
        return len(self.arm_link)

    def pair_names(self, k: int) -> tuple[str, str]:
        a, b = self.pairs[k]
        return self.names[a], self.names[b]

    def create_data(self) -> "CollisionData":
        return CollisionData(self.pin_model.createData(), pin.GeometryData(self.geom))


@dataclass
class CollisionData:
    """Working state: pinocchio Data and GeometryData (placements, collision and distance results)."""

    data: pin.Data
    gdata: pin.GeometryData


def coal_shape(shape: Shape) -> coal.CollisionGeometry:
    """The coal geometry of a shape (a mesh becomes an OBBRSS bounding-volume tree)."""
    if isinstance(shape, Box):
        return coal.Box(*shape.size)
    if isinstance(shape, Cylinder):
        return coal.Cylinder(shape.radius, shape.length)
    if isinstance(shape, Sphere):
        return coal.Sphere(shape.radius)
    bvh = coal.BVHModelOBBRSS()
    bvh.beginModel(len(shape.triangles), len(shape.vertices))
    bvh.addVertices(np.asarray(shape.vertices, dtype=float))
    bvh.addTriangles(np.asarray(shape.triangles, dtype=np.int64))
    bvh.endModel()
    return bvh


@functools.lru_cache(maxsize=None)
def link_bvh(robot_name: str, link: str) -> coal.CollisionGeometry:
    """The OBBRSS tree of a link's mesh, built once per process and shared by every collision world (coal
    only reads it)."""
    return coal_shape(arm_meshes(robot_name)[link])


def _se3(T: np.ndarray) -> pin.SE3:
    return pin.SE3(np.asarray(T[:3, :3]), np.asarray(T[:3, 3]))


def arm_bodies(robot: RobotModel, tool: Tool | None, geometry: CellGeometry, charge: bool) -> list[tuple[Body, int]]:
    """(body in its link's URDF frame, chain index) of the links, the tool's pieces and the charge."""
    meshes = arm_meshes(robot.name)
    bodies = [(Body(link, meshes[link], np.eye(4)), i) for i, link in enumerate(LINKS)]
    T_j6_faceplate = faceplate_in_j6(robot)
    for piece in geometry.tool:
        bodies.append((Body(f"tool:{piece.name}", piece.shape, T_j6_faceplate @ piece.T_frame_body), 6))
    if charge and geometry.charge is not None:
        T_tcp = np.eye(4) if tool is None else tool.T_faceplate_tcp
        bodies.append((Body("charge", geometry.charge.shape, T_j6_faceplate @ T_tcp @ geometry.charge.T_frame_body), 6))
    return bodies


def faceplate_in_j6(robot: RobotModel) -> np.ndarray:
    """The FANUC faceplate frame in the URDF J6 frame (flange c4 along x, then Ry(−π/2)·Rx(π))."""
    from armtwin.model.chain import R_FLANGE_FACEPLATE, flange_offset

    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R_FLANGE_FACEPLATE, flange_offset(robot.geometry)
    return T


def build_collision_model(robot: RobotModel, tool: Tool | None, geometry: CellGeometry,
                          states: dict[str, str] | None = None, charge: bool = True,
                          T_world_robot: np.ndarray | None = None, wrist_pairs: bool = False,
                          self_collision: bool = True) -> CollisionModel:
    """The collision world of an arm with `tool` (and the charge, when `charge`) in a cell whose stations are
    in `states` (default: none of the state-dependent obstacles). `T_world_robot` moves the robot in the cell;
    `wrist_pairs` adds the wrist's own pairs (WRIST_PAIRS); without `self_collision` only arm-cell pairs."""
    T_world_robot = np.eye(4) if T_world_robot is None else np.asarray(T_world_robot, dtype=float)
    T_robot_world = np.linalg.inv(T_world_robot)
    dyn = build_dynamics(robot, tool)
    model = dyn.pin
    geom = pin.GeometryModel()
    arm = arm_bodies(robot, tool, geometry, charge)
    chain = serial_chain(robot.geometry)
    T_world_base = np.eye(4)
    T_world_base[2, 3] = -robot.geometry.world_height
    names, links = [], []
    for body, link in arm:
        if link == 0:
            joint, T = 0, T_world_base @ body.T_frame_body
        else:
            _, C = _joint_frame(chain[link - 1].axis)
            joint, T = link, np.block([[C.T, np.zeros((3, 1))], [np.zeros((1, 3)), np.ones((1, 1))]]) @ body.T_frame_body
        shape = link_bvh(robot.name, body.name) if body.name in LINKS else coal_shape(body.shape)
        geom.addGeometryObject(pin.GeometryObject(body.name, joint, _se3(T), shape))
        names.append(body.name)
        links.append(link)
    obstacles = list(geometry.obstacles_in(states or {}))
    if geometry.floor_z is not None:
        T_floor = np.eye(4)
        T_floor[2, 3] = geometry.floor_z - FLOOR_SLAB[2] / 2
        obstacles.append(Body("floor", Box(FLOOR_SLAB), T_floor))
    for body in obstacles:
        geom.addGeometryObject(pin.GeometryObject(body.name, 0, _se3(T_robot_world @ body.T_frame_body),
                                                  coal_shape(body.shape)))
        names.append(body.name)
    n_arm = len(arm)
    self_pairs = [(a, b) for a in range(n_arm) for b in range(a + 1, n_arm) if _non_adjacent(names, links, a, b)
                  and (wrist_pairs or (names[a], names[b]) not in WRIST_PAIRS)] if self_collision else []
    cell_pairs = [(a, n_arm + k) for k, body in enumerate(obstacles) for a in range(n_arm)
                  if not (body.name == "floor" and links[a] == 0)]
    for a, b in self_pairs + cell_pairs:
        geom.addCollisionPair(pin.CollisionPair(a, b))
    world = CollisionModel(robot, tool, model, geom, tuple(names), tuple(links), (), 0, geometry.clearance,
                           T_world_robot, None)
    touching = set(_touching_at_zero(world, self_pairs))
    self_pairs = [p for p in self_pairs if p not in touching]
    pairs = tuple(self_pairs + cell_pairs)
    geom.removeAllCollisionPairs()
    for a, b in pairs:
        geom.addCollisionPair(pin.CollisionPair(a, b))
    skip = frozenset(k for k, (a, b) in enumerate(pairs) if (names[a], names[b]) in WRIST_PAIRS)
    spheres = fit_sphere_model(robot, [b for b, _ in arm], links, [T_robot_world @ b.T_frame_body for b in obstacles],
                               [b.shape for b in obstacles], pairs, len(self_pairs), skip)
    shapes = tuple(b.shape for b, _ in arm) + tuple(b.shape for b in obstacles)
    return CollisionModel(robot, tool, model, geom, tuple(names), tuple(links), pairs, len(self_pairs),
                          geometry.clearance, T_world_robot, spheres, shapes)


def _non_adjacent(names, links, a, b) -> bool:
    la, lb = links[a], links[b]
    if names[a].startswith(("tool:", "charge")) or names[b].startswith(("tool:", "charge")):
        attached_a = names[a].startswith(("tool:", "charge"))
        attached_b = names[b].startswith(("tool:", "charge"))
        if attached_a and attached_b:
            return False
        other = lb if attached_a else la
        return other < 5
    return abs(la - lb) >= 2


def _touching_at_zero(world: CollisionModel, pairs) -> list[tuple[int, int]]:
    """The self pairs that already touch at the zero pose."""
    data = world.create_data()
    q = pendant_to_serial(np.zeros(6))
    pin.updateGeometryPlacements(world.pin_model, data.data, world.geom, data.gdata, q)
    touching = []
    for a, b in pairs:
        request, result = coal.CollisionRequest(), coal.CollisionResult()
        oa, ob = data.gdata.oMg[a], data.gdata.oMg[b]
        hit = coal.collide(world.geom.geometryObjects[a].geometry, coal.Transform3s(oa.rotation, oa.translation),
                           world.geom.geometryObjects[b].geometry, coal.Transform3s(ob.rotation, ob.translation),
                           request, result)
        if hit:
            touching.append((a, b))
    return touching


def cell_world(cell, robot: RobotModel, states: dict[str, str] | None = None, charge: bool = True,
               T_world_robot: np.ndarray | None = None) -> CollisionModel:
    """The collision world of a cell with its robot (the model of the robot the cell names) and tool, the
    charge, its obstacles with the stations in their working states (or `states`)."""
    from armtwin.cell.stations import working_states

    return build_collision_model(robot, robot.tool(cell.tool), cell.geometry,
                                 working_states(cell.stations) if states is None else states, charge, T_world_robot)


def zone_world(cell, robot: RobotModel, zone: Body, charge: bool = False) -> CollisionModel:
    """The arm (tool, and the charge when `charge`) against one volume alone, e.g. a station's withdrawal zone."""
    from dataclasses import replace

    geometry = replace(cell.geometry, obstacles=(zone,), floor_z=None)
    return build_collision_model(robot, robot.tool(cell.tool), geometry, {}, charge, self_collision=False)
