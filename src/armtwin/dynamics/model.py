"""DynamicsModel: a pinocchio Model of one arm built from its RobotModel, plus its drives and payload.

The model holds constants; working memory lives in pinocchio Data (`create_data`), as in pinocchio. The
chain is the serial (URDF) one (model/chain.py): joints at the joint origins about z, y, −y, −x, −y, −x; the
joints about −x and −y sit in frames turned by Rz(π) so that pinocchio's fast RX/RY joints serve them, and the
link inertials (given in the URDF frames, as FANUC's URDF gives them) are turned with them. The universe is the FANUC WORLD
frame (on the J1 axis at the J2 height), so frame poses match armtwin's FK. The payload is the one thing that
changes on a built model: `set_payload` rewrites the J6 body's inertia in place, so nothing is rebuilt.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
import pinocchio as pin

from armtwin.conventions import serial_rate_map, serial_rate_map_inverse
from armtwin.errors import InputError
from armtwin.model.chain import R_FLANGE_FACEPLATE, flange_offset, serial_chain
from armtwin.model.robot import JOINT_NAMES, Drives, LinkInertial, RobotModel, Tool, frozen_array

#: Standard gravity (m/s², CGPM 1901), pointing along −Z of WORLD.
STANDARD_GRAVITY = 9.80665


@dataclass(frozen=True)
class Payload:
    """A rigid load on the faceplate: mass (kg), centre of mass in the faceplate frame (m), inertia about the
    centre of mass in faceplate axes (kg·m²), as FANUC's PAYLOAD[] schedules give it."""

    mass: float
    com: np.ndarray = field(default_factory=lambda: np.zeros(3))
    inertia: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))

    def __post_init__(self):
        com = np.asarray(self.com, dtype=float)
        inertia = np.asarray(self.inertia, dtype=float)
        if not np.isfinite(self.mass) or self.mass < 0:
            raise InputError(f"payload mass must be a finite number >= 0 kg, got {self.mass}")
        if com.shape != (3,) or not np.all(np.isfinite(com)):
            raise InputError(f"payload centre of mass must be 3 finite numbers (m), got shape {com.shape}: "
                             f"{' '.join(f'{v:g}' for v in com.ravel())}")
        if inertia.shape != (3, 3) or not np.allclose(inertia, inertia.T) or np.linalg.eigvalsh(inertia).min() < -1e-12:
            raise InputError("payload inertia must be a symmetric positive semi-definite 3x3 matrix (kg·m²)")
        object.__setattr__(self, "com", frozen_array(com))
        object.__setattr__(self, "inertia", frozen_array(inertia))

    @classmethod
    def at_tcp(cls, mass: float, tool: Tool | None) -> "Payload":
        """A point mass held at the tool's TCP (the faceplate without a tool): how the charge is carried."""
        return cls(mass, tool.T_faceplate_tcp[:3, 3] if tool is not None else np.zeros(3))

    @classmethod
    def of_tool(cls, tool: Tool | None) -> "Payload":
        """The mass properties of a tool as a payload (none for the bare faceplate)."""
        return cls(0.0) if tool is None else cls(tool.mass, tool.com, tool.inertia)


def faceplate_placement(robot: RobotModel) -> pin.SE3:
    """SE3 of the FANUC faceplate frame in pinocchio's J6 frame (the URDF J6 frame turned by C = Rz(π)):
    flange offset c4, then Ry(−π/2)·Rx(π)."""
    _, C = _joint_frame(serial_chain(robot.geometry)[-1].axis)
    return pin.SE3(C.T @ R_FLANGE_FACEPLATE, C.T @ flange_offset(robot.geometry))


@dataclass
class DynamicsModel:
    """pinocchio model (serial joints), drives on the pendant joints, tool and payload of one arm."""

    robot: RobotModel
    pin: pin.Model
    drives: Drives
    tool: Tool | None
    payload: Payload
    inertials: tuple[LinkInertial, ...]
    faceplate_frame: int
    tcp_frame: int
    wrist_body: pin.Inertia  # the J6 link alone, in the J6 frame; tool and payload are added to it
    #: The constants of `pin` as one read-only float array (`flat_constants`).
    flat: np.ndarray = field(init=False, repr=False, compare=False)
    #: The same memory, writeable, as the compiled calls (dynamics/calls.py) are given it; they only read it.
    #: numba's dispatcher types a writeable array on its fast path and a read-only one about 40 ns later (3 %
    #: of a single call).
    flat_for_calls: np.ndarray = field(init=False, repr=False, compare=False)

    def create_data(self) -> pin.Data:
        """Working memory for the algorithms (pinocchio Data)."""
        return self.pin.createData()


#: Where each constant sits in DynamicsModel.flat: joint placements (rotation, translation), joint axis index
#: (0 x, 1 y, 2 z), body mass, centre and inertia about it (joint frames), armature, gravity, D = ∂q/∂J, D⁻¹.
FLAT_LAYOUT = {"R_parent": (6, 3, 3), "p_parent": (6, 3), "axis": (6,), "mass": (6,), "com": (6, 3),
               "inertia": (6, 3, 3), "armature": (6,), "gravity": (3,), "D": (6, 6), "D_inv": (6, 6)}
FLAT_OFFSET = dict(zip(FLAT_LAYOUT, np.cumsum([0] + [int(np.prod(shape)) for shape in FLAT_LAYOUT.values()])))
_AXIS_INDEX = {"JointModelRX": 0.0, "JointModelRY": 1.0, "JointModelRZ": 2.0}


def flat_constants(model: pin.Model) -> np.ndarray:
    """The constants the compiled rnea, crba, gravity and aba read, in the order of FLAT_LAYOUT."""
    parts = {"R_parent": [model.jointPlacements[i].rotation for i in range(1, 7)],
             "p_parent": [model.jointPlacements[i].translation for i in range(1, 7)],
             "axis": [_AXIS_INDEX[joint.shortname()] for joint in model.joints[1:]],
             "mass": [model.inertias[i].mass for i in range(1, 7)],
             "com": [model.inertias[i].lever for i in range(1, 7)],
             "inertia": [model.inertias[i].inertia for i in range(1, 7)],
             "armature": model.armature, "gravity": model.gravity.linear,
             "D": serial_rate_map(), "D_inv": serial_rate_map_inverse()}
    return np.concatenate([np.asarray(parts[name], dtype=float).ravel() for name in FLAT_LAYOUT])


def _body(link: LinkInertial) -> pin.Inertia:
    return pin.Inertia(link.mass, np.asarray(link.com, dtype=float), np.asarray(link.inertia, dtype=float))


#: Rz(π) turns −x into +x and −y into +y: a joint about −x or −y becomes pinocchio's fast RX or RY in a frame
#: C = Rz(π) of the URDF joint frame (q keeps its sign, since a rotation by q about −y is C·Ry(q)·Cᵀ).
FLIP = np.diag([-1.0, -1.0, 1.0])


def _joint_frame(axis: np.ndarray):
    """(pinocchio joint model, C): the joint about +axis in the frame URDF-frame·C."""
    flip = bool(np.any(axis < 0))
    positive = np.abs(axis)
    joint = (pin.JointModelRX() if positive[0] else pin.JointModelRY() if positive[1] else pin.JointModelRZ())
    return joint, FLIP if flip else np.eye(3)


def build_dynamics(robot: RobotModel, tool: Tool | None = None, payload: Payload | None = None,
                   inertials: tuple[LinkInertial, ...] | None = None,
                   drives: Drives | None = None, gravity: float = STANDARD_GRAVITY) -> DynamicsModel:
    """The pinocchio model of `robot` (FANUC's link inertials unless `inertials` is given, e.g. from
    `thesis_inertials`), with the tool's mass on the faceplate and an extra `payload` (a workpiece)."""
    links = {link.name: link for link in (robot.inertials if inertials is None else inertials)}
    missing = [name for name in JOINT_NAMES if name not in links]
    if missing:
        raise InputError(f"robot {robot.name} has no inertial for link(s) {', '.join(missing)}: "
                         "give inertials (for example armtwin.dynamics.thesis_inertials)")
    drives = robot.drives if drives is None else drives
    model = pin.Model()
    model.name = robot.name
    model.gravity = pin.Motion(np.array([0.0, 0.0, -gravity]), np.zeros(3))
    parent, C_parent = 0, np.eye(3)
    world_in_base = np.array([0.0, 0.0, robot.geometry.world_height])
    for i, joint in enumerate(serial_chain(robot.geometry)):
        lower, upper = -4.0 * np.pi, 4.0 * np.pi
        origin = joint.origin - world_in_base if i == 0 else joint.origin
        joint_model, C = _joint_frame(joint.axis)
        placement = pin.SE3(C_parent.T @ C, C_parent.T @ origin)
        parent = model.addJoint(parent, joint_model, placement, joint.name,
                                np.full(1, drives.torque_limit[i]), np.full(1, robot.limits.speed[i]),
                                np.full(1, lower), np.full(1, upper))
        model.appendBodyToJoint(parent, pin.SE3(C, np.zeros(3)).actInv(_body(links[joint.name])), pin.SE3.Identity())
        C_parent = C
    model.armature = np.asarray(drives.armature, dtype=float).copy()
    faceplate = faceplate_placement(robot)
    faceplate_frame = model.addFrame(pin.Frame("faceplate", parent, 0, faceplate, pin.FrameType.OP_FRAME))
    T_tcp = np.eye(4) if tool is None else tool.T_faceplate_tcp
    tcp_frame = model.addFrame(pin.Frame("tcp", parent, faceplate_frame, faceplate * pin.SE3(T_tcp[:3, :3], T_tcp[:3, 3]),
                                         pin.FrameType.OP_FRAME))
    dyn = DynamicsModel(robot=robot, pin=model, drives=drives, tool=tool, payload=Payload(0.0),
                        inertials=tuple(links[name] for name in JOINT_NAMES), faceplate_frame=faceplate_frame,
                        tcp_frame=tcp_frame, wrist_body=model.inertias[6].copy())
    set_payload(dyn, Payload(0.0) if payload is None else payload)
    return dyn


def set_payload(dyn: DynamicsModel, payload: Payload) -> None:
    """Change the workpiece on a built model in place: J6 body = J6 link + tool + payload (both in faceplate
    coordinates, moved into the J6 frame)."""
    faceplate = faceplate_placement(dyn.robot)
    body = dyn.wrist_body.copy()
    for load in (Payload.of_tool(dyn.tool), payload):
        if load.mass > 0 or np.any(load.inertia):
            body += faceplate.act(pin.Inertia(load.mass, load.com, load.inertia))
    dyn.pin.inertias[6] = body
    dyn.payload = payload
    dyn.flat_for_calls = flat_constants(dyn.pin)
    dyn.flat = dyn.flat_for_calls.view()
    dyn.flat.flags.writeable = False


def with_changes(dyn: DynamicsModel, payload: Payload | None = None, inertia_scale: float = 1.0,
                 friction_scale: float = 1.0) -> DynamicsModel:
    """A second, independent model that differs from `dyn` the way an uncertain controller model does:
    another payload, link inertials scaled by `inertia_scale` (mass and tensor), friction by `friction_scale`."""
    for name, value in (("inertia_scale", inertia_scale), ("friction_scale", friction_scale)):
        if not np.isfinite(value) or value <= 0:
            raise InputError(f"{name} must be a positive finite number, got {value}")
    links = tuple(replace(link, mass=link.mass * inertia_scale, inertia=link.inertia * inertia_scale)
                  for link in dyn.inertials)
    drives = replace(dyn.drives, coulomb=dyn.drives.coulomb * friction_scale,
                     viscous=dyn.drives.viscous * friction_scale)
    return build_dynamics(dyn.robot, dyn.tool, dyn.payload if payload is None else payload, links, drives,
                          gravity=-float(dyn.pin.gravity.linear[2]))
