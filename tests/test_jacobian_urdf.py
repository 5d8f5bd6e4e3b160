"""Jacobian against finite differences and pinocchio; force maps by virtual work; URDF export."""

import numpy as np
import pinocchio as pin
import pytest

from armtwin.conventions import pendant_to_serial, serial_rate_map
from armtwin.kinematics import (
    fk,
    inverse_condition,
    jacobian,
    manipulability,
    singularity_distances,
    static_torques,
    tcp_twist,
)
from armtwin.model.urdf import serial_limits, to_urdf

from conftest import random_joints


def numeric_jacobian(model, J, tool, eps=1e-6):
    """Central differences of the TCP position and of the rotation (ω from Ṙ Rᵀ)."""
    cols = []
    R = fk(model, J, tool)[:3, :3]
    for i in range(6):
        d = np.zeros(6)
        d[i] = eps
        Tp, Tm = fk(model, J + d, tool), fk(model, J - d, tool)
        v = (Tp[:3, 3] - Tm[:3, 3]) / (2 * eps)
        W = (Tp[:3, :3] - Tm[:3, :3]) / (2 * eps) @ R.T
        cols.append(np.concatenate([v, [W[2, 1], W[0, 2], W[1, 0]]]))
    return np.array(cols).T


def test_jacobian_matches_finite_differences(ic, rng):
    tool = ic.tool("gripper")
    for J in random_joints(ic, 20, rng):
        assert np.allclose(jacobian(ic, J, tool), numeric_jacobian(ic, J, tool), atol=1e-7)


def test_tool_frame_jacobian_is_the_rotated_world_one(ic, rng):
    J = random_joints(ic, 5, rng)
    R = fk(ic, J)[:, :3, :3]
    world, tool = jacobian(ic, J), jacobian(ic, J, frame="tool")
    assert np.allclose(R @ tool[:, :3], world[:, :3]) and np.allclose(R @ tool[:, 3:], world[:, 3:])


@pytest.mark.parametrize("robot", ["ic", "ib"])
def test_urdf_export_loads_in_pinocchio_and_agrees(request, robot, rng):
    model = request.getfixturevalue(robot)
    tool = model.tool("gripper")
    pm = pin.buildModelFromXML(to_urdf(model, tool))
    data = pm.createData()
    tcp, world = pm.getFrameId("tcp"), pm.getFrameId("wbase")
    for J in random_joints(model, 50, rng):
        q = pendant_to_serial(J)
        pin.framesForwardKinematics(pm, data, q)
        T = (data.oMf[world].inverse() * data.oMf[tcp]).homogeneous
        assert np.abs(T - fk(model, J, tool)).max() < 1e-12
        pin.computeJointJacobians(pm, data, q)
        J_pin = pin.getFrameJacobian(pm, data, tcp, pin.LOCAL_WORLD_ALIGNED) @ serial_rate_map()
        assert np.abs(J_pin - jacobian(model, J, tool)).max() < 1e-12


def test_urdf_carries_fanucs_inertials_and_limits(ic):
    pm = pin.buildModelFromXML(to_urdf(ic))
    assert sum(pm.inertias[i].mass for i in range(1, 7)) == pytest.approx(1090.582 - 201.0)
    lower, upper = serial_limits(ic)
    assert np.degrees(lower[2]) == pytest.approx(-79.0) and np.degrees(upper[2]) == pytest.approx(180.0)
    assert np.allclose(pm.lowerPositionLimit, lower) and np.allclose(pm.velocityLimit, ic.limits.speed)


def test_virtual_work_links_the_velocity_and_force_maps(ic, rng):
    tool = ic.tool("gripper")
    J = random_joints(ic, 10, rng)
    J_dot, wrench = rng.normal(size=(10, 6)), rng.normal(size=(10, 6))
    power_tcp = np.einsum("ni,ni->n", tcp_twist(ic, J, J_dot, tool), wrench)
    power_joints = np.einsum("ni,ni->n", static_torques(ic, J, wrench, tool), J_dot)
    assert np.allclose(power_tcp, power_joints)


def test_weight_torque_is_the_potential_gradient(ic, rng):
    """τ = Jᵀ (0, 0, −m g, 0, 0, 0) equals −∂V/∂J of a point mass at the TCP, V = m g z."""
    tool, m, g = ic.tool("gripper"), 25.0, 9.81
    for J in random_joints(ic, 5, rng):
        tau = static_torques(ic, J, [0, 0, -m * g, 0, 0, 0], tool)
        grad = []
        for i in range(6):
            d = np.zeros(6)
            d[i] = 1e-6
            grad.append(m * g * (fk(ic, J + d, tool)[2, 3] - fk(ic, J - d, tool)[2, 3]) / 2e-6)
        assert np.allclose(tau, -np.array(grad), atol=1e-5)


def test_singularity_measures_vanish_at_the_singularities(ic):
    g = ic.geometry
    wrist = np.radians([10.0, 20.0, 10.0, 30.0, 0.0, 0.0])
    assert manipulability(jacobian(ic, wrist)) < 1e-12
    assert singularity_distances(ic, wrist)["wrist"] < 1e-15
    stretched = np.array([0.0, 0.2, np.pi / 2 - g.elbow_angle - 0.2, 0.0, 0.5, 0.0])
    assert singularity_distances(ic, stretched)["elbow"] < 1e-12
    assert inverse_condition(jacobian(ic, stretched)) < 1e-9
    regular = np.radians([0.0, 10.0, -10.0, 20.0, -60.0, 0.0])
    assert manipulability(jacobian(ic, regular)) > 0.05 and inverse_condition(jacobian(ic, regular)) > 0.01
