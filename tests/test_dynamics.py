"""Dynamics against an independent Lagrangian formulation (thesis §4.5.2), and physical laws.

The reference builds M = Σ Jᵢᵀ Mᵢ Jᵢ (thesis eq. 4.46) from its own product of joint rotations, takes C from
the Christoffel symbols (eq. 4.49) and G = ∂V/∂J, with derivatives by complex step (exact to rounding), so
it shares no code with pinocchio or with armtwin's kinematics.
"""

import dataclasses

import numpy as np
import pytest

from armtwin.conventions import serial_rate_map
from armtwin.dynamics import (
    STANDARD_GRAVITY,
    Payload,
    aba,
    build_dynamics,
    coriolis_matrix,
    crba,
    forward_dynamics,
    friction,
    gravity,
    inverse_dynamics,
    rnea,
    set_payload,
    thesis_inertials,
    with_changes,
)
from armtwin.dynamics.inertia import LinkShape
from armtwin.errors import InputError
from armtwin.kinematics import jacobian
from armtwin.model.chain import JOINT_AXES, R_FLANGE_FACEPLATE, flange_offset, joint_origins
from armtwin.model.robot import Tool
from armtwin.spatial import transform

from conftest import random_joints

D = serial_rate_map()
STEP = 1e-30  # complex step


def _rotation(axis, angle):
    """Rodrigues' formula, complex-safe."""
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]], dtype=complex)
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * (K @ K)


class Lagrangian:
    """Kinetic and potential energy of the arm from link bodies (mass, centre, tensor) in link frames."""

    def __init__(self, robot, bodies, armature):
        self.origins = joint_origins(robot.geometry)
        self.bodies = bodies  # per link: list of (mass, com (3,), inertia (3,3)) in the link frame
        self.armature = np.asarray(armature)

    def _frames(self, J):
        q = D @ J
        R, p, out = np.eye(3, dtype=complex), np.zeros(3, dtype=complex), []
        for i in range(6):
            p = p + R @ self.origins[i]
            R = R @ _rotation(JOINT_AXES[i], q[i])
            out.append((R, p, R @ JOINT_AXES[i]))
        return out

    def M(self, J):
        """Eq. 4.46 on pendant joints, with the armature on the serial joints."""
        frames = self._frames(J)
        M = np.zeros((6, 6), dtype=complex)
        for i, (R, p, _) in enumerate(frames):
            for mass, com, inertia in self.bodies[i]:
                c = p + R @ com
                Jv = np.zeros((3, 6), dtype=complex)
                Jw = np.zeros((3, 6), dtype=complex)
                for j in range(i + 1):
                    Rj, pj, zj = frames[j]
                    Jv[:, j] = np.cross(zj, c - pj)
                    Jw[:, j] = zj
                Jv, Jw = Jv @ D, Jw @ D
                M += mass * Jv.T @ Jv + Jw.T @ (R @ inertia @ R.T) @ Jw
        return M + D.T @ np.diag(self.armature) @ D

    def V(self, J):
        frames = self._frames(J)
        return sum(mass * STANDARD_GRAVITY * (p + R @ com)[2]
                   for (R, p, _), bodies in zip(frames, self.bodies) for mass, com, _ in bodies)

    def dM(self, J):
        """∂M/∂J_k, shape (6, 6, 6) with k last."""
        return np.stack([self.M(J + 1j * STEP * np.eye(6)[k]).imag / STEP for k in range(6)], axis=-1)

    def G(self, J):
        return np.array([self.V(J + 1j * STEP * np.eye(6)[k]).imag / STEP for k in range(6)])


def _christoffel(dM, J_dot):
    """C_ij = Σ_k ½(∂M_ij/∂J_k + ∂M_ik/∂J_j − ∂M_jk/∂J_i)·J̇_k."""
    c = 0.5 * (dM + np.einsum("ikj->ijk", dM) - np.einsum("jki->ijk", dM))
    return np.einsum("ijk,k->ij", c, J_dot)


def _bodies(dyn, payload):
    """The link bodies the reference sees: links from the inertials, tool and payload as bodies of their own."""
    g = dyn.robot.geometry
    out = [[(link.mass, link.com, link.inertia)] for link in dyn.inertials]
    R_fp, p_fp = R_FLANGE_FACEPLATE, flange_offset(g)
    for load in ([(dyn.tool.mass, dyn.tool.com, dyn.tool.inertia)] if dyn.tool else []) + \
            [(payload.mass, payload.com, payload.inertia)]:
        mass, com, inertia = load
        out[5].append((mass, p_fp + R_fp @ com, R_fp @ inertia @ R_fp.T))
    return out


PAYLOAD = Payload(120.0, np.array([0.02, -0.03, 0.25]), np.diag([3.0, 4.0, 2.5]))


@pytest.fixture(scope="module", params=["fanuc", "thesis"])
def case(request, ic):
    inertials = None if request.param == "fanuc" else thesis_inertials(ic.geometry)
    dyn = build_dynamics(ic, ic.tool("gripper"), PAYLOAD, inertials=inertials)
    return dyn, dyn.create_data(), Lagrangian(ic, _bodies(dyn, PAYLOAD), dyn.drives.armature)


def _rel(a, b):
    return np.linalg.norm(a - b) / np.linalg.norm(b)


def test_mass_matrix_matches_lagrangian(case, ic, rng):
    dyn, data, ref = case
    for J in random_joints(ic, 20, rng):
        assert _rel(crba(dyn, data, J), ref.M(J).real) < 1e-9


def test_coriolis_matches_christoffel(case, ic, rng):
    dyn, data, ref = case
    for J in random_joints(ic, 10, rng):
        J_dot = rng.uniform(-2, 2, 6)
        C_ref = _christoffel(ref.dM(J), J_dot)
        assert _rel(coriolis_matrix(dyn, data, J, J_dot), C_ref) < 1e-9


def test_gravity_is_gradient_of_potential(case, ic, rng):
    dyn, data, ref = case
    for J in random_joints(ic, 20, rng):
        assert _rel(gravity(dyn, data, J), ref.G(J)) < 1e-9


def test_rnea_is_m_c_g(case, ic, rng):
    dyn, data, _ = case
    J, J_dot, J_ddot = random_joints(ic, 30, rng), rng.uniform(-2, 2, (30, 6)), rng.uniform(-5, 5, (30, 6))
    expected = np.array([crba(dyn, data, a) @ c + coriolis_matrix(dyn, data, a, b) @ b + gravity(dyn, data, a)
                         for a, b, c in zip(J, J_dot, J_ddot)])
    assert _rel(rnea(dyn, data, J, J_dot, J_ddot), expected) < 1e-12


def test_mass_matrix_spd_and_passivity(case, ic, rng):
    """M = Mᵀ ≻ 0 and Ṁ − 2C is skew-symmetric (Ṁ from the reference's exact derivative)."""
    dyn, data, ref = case
    for J in random_joints(ic, 10, rng):
        M = crba(dyn, data, J)
        assert np.array_equal(M, M.T)
        assert np.linalg.eigvalsh(M).min() > 0
        J_dot = rng.uniform(-2, 2, 6)
        M_dot = np.einsum("ijk,k->ij", ref.dM(J), J_dot)
        N = M_dot - 2.0 * coriolis_matrix(dyn, data, J, J_dot)
        assert np.abs(N + N.T).max() < 1e-9 * np.abs(M_dot).max()


def test_forward_dynamics_inverts_inverse(case, ic, rng):
    dyn, data, _ = case
    J, J_dot, J_ddot = random_joints(ic, 30, rng), rng.uniform(-2, 2, (30, 6)), rng.uniform(-5, 5, (30, 6))
    W = rng.normal(0, 200, (30, 6))
    Q = inverse_dynamics(dyn, data, J, J_dot, J_ddot, W)
    assert np.allclose(forward_dynamics(dyn, data, J, J_dot, Q, W), J_ddot, atol=1e-8)
    tau = rnea(dyn, data, J, J_dot, J_ddot)
    assert np.allclose(aba(dyn, data, J, J_dot, tau), J_ddot, atol=1e-8)


def test_payload_gravity_is_static_jacobian_transpose(ic, rng):
    """G(with payload) − G(without) = Jᵀ W for the payload's weight W = (0, 0, m·g) held at its centre."""
    dyn = build_dynamics(ic, ic.tool("gripper"))
    data = dyn.create_data()
    J = random_joints(ic, 20, rng)
    bare = gravity(dyn, data, J)
    set_payload(dyn, PAYLOAD)
    loaded = gravity(dyn, data, J)
    at_com = Tool("payload centre", transform(np.eye(3), PAYLOAD.com))
    jac = jacobian(ic, J, at_com)
    weight = np.array([0, 0, PAYLOAD.mass * STANDARD_GRAVITY, 0, 0, 0])
    assert np.allclose(loaded - bare, np.einsum("nji,j->ni", jac, weight), rtol=1e-10, atol=1e-8)


def test_external_wrench_enters_as_jacobian_transpose(ic, rng):
    dyn = build_dynamics(ic, ic.tool("gripper"))
    data = dyn.create_data()
    J = random_joints(ic, 5, rng)
    W = np.array([100.0, -50.0, 300.0, 10.0, 20.0, -5.0])
    still = np.zeros((5, 6))
    diff = inverse_dynamics(dyn, data, J, still, still, W) - inverse_dynamics(dyn, data, J, still, still)
    jac = jacobian(ic, J, ic.tool("gripper"))
    assert np.allclose(diff, np.einsum("nji,j->ni", jac, W), rtol=1e-10, atol=1e-8)


def test_friction_is_smooth_odd_and_dissipative(ic):
    v = np.linspace(-2, 2, 401)[:, None] * np.ones(6)
    F = friction(ic.drives, v)
    assert np.array_equal(F, -friction(ic.drives, -v))
    assert np.all(F * v >= 0)
    assert np.all(np.diff(F, axis=0) > 0)  # monotone, no step at rest
    assert np.allclose(friction(ic.drives, np.full(6, 10.0)), ic.drives.coulomb + 10.0 * ic.drives.viscous)


def test_thesis_inertials_share_total_mass_by_volume(ic):
    links = thesis_inertials(ic.geometry)
    assert sum(link.mass for link in links) == pytest.approx(1170.0)
    assert links[3].com == pytest.approx([ic.geometry.c3 / 2, 0, 0])
    cube = LinkShape("cuboid", "z", length=2.0, width=1.0, depth=0.5)
    assert np.allclose(np.diag(cube.inertia(12.0)), [2.0 ** 2 + 0.5 ** 2, 2.0 ** 2 + 1.0 ** 2, 1.0 ** 2 + 0.5 ** 2])
    rod = LinkShape("cylinder", "x", length=1.0, radius=0.1)
    assert np.allclose(np.diag(rod.inertia(2.0)), [0.01, (0.03 + 1.0) / 6, (0.03 + 1.0) / 6])


def test_mismatch_model_is_independent(ic):
    dyn = build_dynamics(ic, ic.tool("gripper"), Payload(50.0))
    other = with_changes(dyn, Payload(80.0), inertia_scale=1.2, friction_scale=0.5)
    assert other.pin is not dyn.pin and dyn.payload.mass == 50.0
    assert other.pin.inertias[2].mass == pytest.approx(1.2 * dyn.pin.inertias[2].mass)
    assert np.allclose(other.drives.coulomb, 0.5 * dyn.drives.coulomb)


def test_bad_input_is_rejected(ic):
    dyn = build_dynamics(ic)
    data = dyn.create_data()
    with pytest.raises(InputError, match="shaped"):
        gravity(dyn, data, np.zeros(5))
    with pytest.raises(InputError, match="finite"):
        rnea(dyn, data, np.full(6, np.nan), np.zeros(6), np.zeros(6))
    with pytest.raises(InputError, match="mass"):
        Payload(-1.0)
    with pytest.raises(InputError, match="no inertial"):
        build_dynamics(dataclasses.replace(ic, inertials=()))


def test_compiled_calls_match_pinocchio_single_and_batch(ic, rng):
    """rnea, crba, gravity and aba (one compiled call each, dynamics/calls.py) against pinocchio on the serial
    joints; a single call gives its batch row; a payload change reaches them."""
    import pinocchio as pin

    dyn = build_dynamics(ic, ic.tool("gripper"), Payload(30.0, np.array([0.0, 0.0, 0.3])))
    data = dyn.create_data()
    J = random_joints(ic, 20, rng)
    J_dot, J_ddot = rng.uniform(-1.5, 1.5, (20, 6)), rng.uniform(-4.0, 4.0, (20, 6))

    def expected(dyn):
        rows = list(zip(J @ D.T, J_dot @ D.T, J_ddot @ D.T))
        tau = np.array([pin.rnea(dyn.pin, data, q, v, a) for q, v, a in rows]) @ D
        M = D.T @ np.array([pin.crba(dyn.pin, data, q) for q, _, _ in rows]) @ D
        G = np.array([pin.computeGeneralizedGravity(dyn.pin, data, q) for q, _, _ in rows]) @ D
        return tau, M, G

    tau, M, G = expected(dyn)
    assert _rel(rnea(dyn, data, J, J_dot, J_ddot), tau) < 1e-12
    assert _rel(crba(dyn, data, J), M) < 1e-12
    assert _rel(gravity(dyn, data, J), G) < 1e-12
    assert _rel(aba(dyn, data, J, J_dot, tau), J_ddot) < 1e-10
    for k in (0, 7, 19):
        assert np.array_equal(rnea(dyn, data, J[k], J_dot[k], J_ddot[k]), rnea(dyn, data, J, J_dot, J_ddot)[k])
        assert np.array_equal(crba(dyn, data, J[k]), crba(dyn, data, J)[k])
        assert np.array_equal(gravity(dyn, data, J[k]), gravity(dyn, data, J)[k])
        assert np.array_equal(aba(dyn, data, J[k], J_dot[k], tau[k]), aba(dyn, data, J, J_dot, tau)[k])
    set_payload(dyn, Payload(120.0, np.array([0.1, 0.0, 0.4])))
    tau_heavy, _, G_heavy = expected(dyn)
    assert _rel(rnea(dyn, data, J[3], J_dot[3], J_ddot[3]), tau_heavy[3]) < 1e-12
    assert _rel(gravity(dyn, data, J), G_heavy) < 1e-12 and _rel(G_heavy, G) > 1e-3
    # the model's constants are read-only; the calls' writeable array is the same memory, rebuilt with them
    assert not dyn.flat.flags.writeable and np.shares_memory(dyn.flat, dyn.flat_for_calls)
    with pytest.raises(ValueError, match="read-only"):
        dyn.flat[0] = 1.0


def test_a_non_finite_single_call_names_the_argument(ic):
    dyn = build_dynamics(ic)
    data = dyn.create_data()
    zero, bad = np.zeros(6), np.array([0.0, np.inf, 0.0, 0.0, 0.0, 0.0])
    with pytest.raises(InputError, match="J_dot must be finite"):
        rnea(dyn, data, zero, bad, zero)
    with pytest.raises(InputError, match="tau must be finite"):
        aba(dyn, data, zero, zero, bad * np.nan)
    with pytest.raises(InputError, match="J must be finite"):
        crba(dyn, data, bad)
    with pytest.raises(InputError, match="shaped"):
        rnea(dyn, data, zero, zero, np.zeros(5))
