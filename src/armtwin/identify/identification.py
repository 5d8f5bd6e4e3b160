"""From recorded motion to an identified model: samples → regressor → base parameters → consistent fit, and
the identified arm as a DynamicsModel and as a robot file's RobotModel."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import pinocchio as pin

from armtwin.dynamics.model import FLIP, DynamicsModel, Payload, build_dynamics, faceplate_placement
from armtwin.errors import InputError
from armtwin.identify.base import Basis, base_basis
from armtwin.identify.regressor import ARMATURE, COULOMB, N_PARAMETERS, VISCOUS, parameters, regressor
from armtwin.identify.signals import Samples
from armtwin.identify.solve import Fit, consistent_least_squares, torque_errors
from armtwin.model.chain import serial_chain
from armtwin.model.robot import JOINT_NAMES, LinkInertial, RobotModel


@dataclass(frozen=True)
class Identification:
    """A fit and what it was made from: the nominal model (prior and kinematics), the base-parameter basis,
    the payload the log was recorded with (known, so not fitted; Payload(0) when the J6 body absorbs it)."""

    fit: Fit
    basis: Basis
    nominal: DynamicsModel
    payload: Payload
    samples: int

    def summary(self) -> FitSummary:
        """What the fit says, for the CLI's table and JSON."""
        return FitSummary(dict(zip(self.basis.names(), self.fit.base_parameters.tolist())),
                          self.fit.condition_number, self.fit.fit_torque_rms_error_rel,
                          tuple(self.fit.per_joint_rms_Nm.tolist()), self.fit.physically_consistent, self.samples)


@dataclass(frozen=True)
class Validation:
    """The identified model on a log the fit never saw: ‖τ − τ̂‖/‖τ‖ and the rms torque error per joint, N·m."""

    torque_rms_error_rel: float
    per_joint_rms_Nm: tuple[float, ...]


@dataclass(frozen=True)
class FitSummary:
    """An identification as the user reads it: the base parameters by name, the regressor's condition number,
    the relative and per-joint (N·m) rms torque errors of the fit, whether the model is physically consistent,
    the samples used; with a validation log, its errors; with a written robot file, its path."""

    base_parameters: dict[str, float]
    condition_number: float
    fit_torque_rms_error_rel: float
    per_joint_rms_Nm: tuple[float, ...]
    physically_consistent: bool
    samples: int
    validation: Validation | None = None
    robot_file: str | None = None

    def as_dict(self) -> dict:
        """The JSON of `armtwin identify --json` (the validation and robot-file keys only when there are some)."""
        out = {"base_parameters": self.base_parameters, "condition_number": self.condition_number,
               "fit_torque_rms_error_rel": self.fit_torque_rms_error_rel,
               "per_joint_rms_Nm": list(self.per_joint_rms_Nm), "physically_consistent": self.physically_consistent,
               "samples": self.samples}
        if self.validation is not None:
            out.update(validation_torque_rms_error_rel=self.validation.torque_rms_error_rel,
                       validation_per_joint_rms_Nm=list(self.validation.per_joint_rms_Nm))
        if self.robot_file is not None:
            out["robot_file"] = self.robot_file
        return out


def payload_parameters(dyn: DynamicsModel, payload: Payload) -> np.ndarray:
    """θ (78,) of a payload on the faceplate alone (it adds to the J6 body)."""
    theta = np.zeros(N_PARAMETERS)
    if payload.mass > 0 or np.any(payload.inertia):
        body = faceplate_placement(dyn.robot).act(pin.Inertia(payload.mass, payload.com, payload.inertia))
        theta[50:60] = body.toDynamicParameters()
    return theta


def identify(nominal: DynamicsModel, samples: Samples, payload: Payload | None = None,
             basis: Basis | None = None) -> Identification:
    """Identify the arm of `nominal` (built without tool or payload) from `samples`; a known `payload` is
    taken out of the torques before the fit."""
    if nominal.tool is not None or nominal.payload.mass > 0:
        raise InputError("identify on a model built without tool or payload; give the payload separately")
    payload = Payload(0.0) if payload is None else payload
    basis = base_basis(nominal) if basis is None else basis
    W, tau = _filtered(nominal, samples)
    known = payload_parameters(nominal, payload)
    fit = consistent_least_squares(W, tau, basis, parameters(nominal), known if np.any(known) else None)
    return Identification(fit, basis, nominal, payload, len(samples))


def validation_error(ident: Identification, samples: Samples) -> Validation:
    """‖τ − τ̂‖/‖τ‖ and the rms per joint (N·m) of the identified model on samples it was not fitted on."""
    W, tau = _filtered(ident.nominal, samples)
    rel, per_joint = torque_errors(W, tau, ident.fit.theta)
    return Validation(rel, tuple(per_joint.tolist()))


def _filtered(dyn: DynamicsModel, samples: Samples) -> tuple[np.ndarray, np.ndarray]:
    """The regressor (n, 6, 78) and torques of the samples, parallel-filtered and trimmed (signals.py)."""
    W = regressor(dyn, dyn.create_data(), samples.J, samples.J_dot, samples.J_ddot)
    return samples.finish(W), samples.finish(samples.tau)


def identified_robot(ident: Identification, source: str = "identified") -> RobotModel:
    """The nominal robot with the identified link inertials (URDF link frames; J6 without the known payload)
    and the identified armature and friction."""
    robot = ident.nominal.robot
    theta = ident.fit.theta - payload_parameters(ident.nominal, ident.payload)
    links = {link.name: link for link in robot.inertials}
    for i, joint in enumerate(serial_chain(robot.geometry)):
        body = pin.Inertia.FromDynamicParameters(theta[10 * i:10 * i + 10])
        C = FLIP if np.any(joint.axis < 0) else np.eye(3)  # the joint frame of dynamics/model.py, _joint_frame
        link = pin.SE3(C, np.zeros(3)).act(body)
        links[joint.name] = LinkInertial(joint.name, float(link.mass), np.array(link.lever),
                                         0.5 * (link.inertia + link.inertia.T))
    order = [link.name for link in robot.inertials] or ["base", *JOINT_NAMES]
    inertials = tuple(links[name] for name in order if name in links)
    drives = replace(robot.drives, armature=theta[ARMATURE].copy(), coulomb=theta[COULOMB].copy(),
                     viscous=theta[VISCOUS].copy(), source=source)
    return replace(robot, inertials=inertials, drives=drives, source=source)


def identified_dynamics(ident: Identification, payload: Payload | None = None) -> DynamicsModel:
    """The identified arm as a DynamicsModel, carrying `payload` (default: the one the log was recorded with)."""
    robot = identified_robot(ident)
    return build_dynamics(robot, payload=ident.payload if payload is None else payload,
                          gravity=-float(ident.nominal.pin.gravity.linear[2]))
