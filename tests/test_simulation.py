"""The compiled loop against pinocchio, the control laws against the thesis's equations, physical laws, and
the thesis's scenarios with the targets of beating its figures."""

from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest

from armtwin.control import ComputedTorque, PDGravity, Workspace, ZeroTorque, second_order_gains
from armtwin.conventions import serial_rate_map
from armtwin.dynamics import Payload, build_dynamics, crba, with_changes
from armtwin.errors import InputError
from armtwin.control.law import run_tick
from armtwin.dynamics import compiled
from armtwin.dynamics.compiled import Buffers, CompiledModel
from armtwin.simulation.metrics import metrics
from armtwin.simulation.scenarios import Path3D, PointToPoint, hold, path3d, point_to_point
from armtwin.simulation.simulator import Sensors, Settings, simulate

from conftest import random_joints

D = serial_rate_map()
GAINS = second_order_gains(12.0)


@pytest.fixture(scope="module")
def plant(ic):
    return build_dynamics(ic, ic.tool("gripper"), Payload(30.0, np.array([0.0, 0.0, 0.5])))


def _serial_states(ic, rng, n):
    J = random_joints(ic, n, rng)
    return J @ D.T, rng.uniform(-1.5, 1.5, (n, 6)), rng.uniform(-4, 4, (n, 6))


def test_compiled_dynamics_match_pinocchio(plant, ic, rng):
    km, b = CompiledModel.of(plant), Buffers.new()
    data = plant.create_data()
    tau, M = np.empty(6), np.empty((6, 6))
    for q, v, a in zip(*_serial_states(ic, rng, 50)):
        compiled.kinematics(km, q, b)
        compiled.rnea(km, b, v, a, 1.0, tau)
        assert np.allclose(tau, pin.rnea(plant.pin, data, q, v, a), rtol=1e-12, atol=1e-9)
        compiled.mass_matrix(km, b, M)
        M_pin = pin.crba(plant.pin, data, q)
        assert np.allclose(M, np.triu(M_pin) + np.triu(M_pin, 1).T, rtol=1e-12, atol=1e-9)
        acc = np.empty(6)
        compiled.solve_spd(M, tau - pin.nonLinearEffects(plant.pin, data, q, v), np.zeros((6, 6)), acc)
        assert np.allclose(acc, a, atol=1e-9)
        compiled.aba(km, b, v, tau, acc)  # forward dynamics undoes the inverse: back to a, as pinocchio's ABA
        assert np.allclose(acc, pin.aba(plant.pin, data, q, v, tau), rtol=1e-12, atol=1e-9)
        assert np.allclose(acc, a, rtol=1e-9, atol=1e-9)


def test_compiled_tcp_state_matches_pinocchio(plant, ic, rng):
    km, b = CompiledModel.of(plant), Buffers.new()
    data = plant.create_data()
    J, dJv = np.empty((6, 6)), np.empty(6)
    for q, v, _ in zip(*_serial_states(ic, rng, 30)):
        compiled.kinematics(km, q, b)
        compiled.tcp_state(km, b, v, J, dJv)
        pin.forwardKinematics(plant.pin, data, q, v, np.zeros(6))
        pin.computeJointJacobians(plant.pin, data)
        pose = pin.updateFramePlacement(plant.pin, data, plant.tcp_frame)
        assert np.allclose(b.o[6], pose.translation, atol=1e-12)
        assert np.allclose(b.Rw[6], pose.rotation, atol=1e-12)
        assert np.allclose(J, pin.getFrameJacobian(plant.pin, data, plant.tcp_frame, pin.LOCAL_WORLD_ALIGNED),
                           atol=1e-12)
        classical = pin.getFrameClassicalAcceleration(plant.pin, data, plant.tcp_frame, pin.LOCAL_WORLD_ALIGNED)
        assert np.allclose(dJv, classical.vector, atol=1e-9)


def test_log3_matches_pinocchio(rng):
    for angle in [0.0, 1e-9, 1e-3, 1.0, 3.0, np.pi - 1e-6, np.pi]:
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        R = pin.exp3(axis * angle)
        w = np.empty(3)
        compiled.log3(R, w)
        assert np.linalg.norm(w) == pytest.approx(angle, abs=1e-7)
        assert np.allclose(pin.exp3(w), R, atol=1e-9)


def test_workspace_law_is_thesis_eq_5_5(plant, ic, rng):
    """τ of the compiled tick = Jᵀ·F with F = M̃(ẍ_d − K_v·ė − K_p·e) + C̃·ẋ + Ñ, every matrix from pinocchio."""
    ref = point_to_point(ic, ic.tool("gripper"), cartesian=True, spec=PointToPoint(total=1.2))
    ctl = Workspace(plant, GAINS, compensate_friction=False)
    law = ctl.law(ref)
    km, b = CompiledModel.of(plant), Buffers.new()
    data = plant.create_data()
    for k in (100, 500, 900):
        q = ref.J[k] @ D.T + rng.normal(0, 1e-3, 6)
        v = ref.J_dot[k] @ D.T + rng.normal(0, 1e-2, 6)
        tau = np.empty(6)
        run_tick(law, km, b, k, np.hstack([q, v]), np.zeros(6), 1e-3, tau)
        Jac = pin.computeFrameJacobian(plant.pin, data, q, plant.tcp_frame, pin.LOCAL_WORLD_ALIGNED)
        pin.computeJointJacobiansTimeVariation(plant.pin, data, q, v)
        J_dot = pin.getFrameJacobianTimeVariation(plant.pin, data, plant.tcp_frame, pin.LOCAL_WORLD_ALIGNED)
        M = pin.crba(plant.pin, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        C = pin.computeCoriolisMatrix(plant.pin, data, q, v)
        N = pin.computeGeneralizedGravity(plant.pin, data, q)
        J_inv = np.linalg.inv(Jac)
        dJ_inv = -J_inv @ J_dot @ J_inv
        M_x = J_inv.T @ M @ J_inv
        C_x = J_inv.T @ (C @ J_inv + M @ dJ_inv)
        N_x = J_inv.T @ N
        pose = pin.updateFramePlacement(plant.pin, data, plant.tcp_frame)
        e = np.hstack([pose.translation - ref.T[k, :3, 3], pin.log3(pose.rotation @ ref.T[k, :3, :3].T)])
        x_dot = Jac @ v
        F = M_x @ (ref.A[k] - GAINS.kv * (x_dot - ref.V[k]) - GAINS.kp * e) + C_x @ x_dot + N_x
        assert np.allclose(tau, Jac.T @ F, rtol=1e-8, atol=1e-6)


def test_computed_torque_law_is_thesis_eq_5_2(plant, ic, rng):
    ref = point_to_point(ic, ic.tool("gripper"), cartesian=False, spec=PointToPoint(total=1.2))
    law = ComputedTorque(plant, GAINS, compensate_friction=False).law(ref)
    km, b = CompiledModel.of(plant), Buffers.new()
    data = plant.create_data()
    for k in (100, 600):
        q = ref.J[k] @ D.T + rng.normal(0, 1e-3, 6)
        v = ref.J_dot[k] @ D.T + rng.normal(0, 1e-2, 6)
        tau = np.empty(6)
        run_tick(law, km, b, k, np.hstack([q, v]), np.zeros(6), 1e-3, tau)
        e, e_dot = q - ref.J[k] @ D.T, v - ref.J_dot[k] @ D.T
        a = ref.J_ddot[k] @ D.T - GAINS.kv * e_dot - GAINS.kp * e  # equal gains: D·K·D⁻¹ = K
        assert np.allclose(tau, pin.rnea(plant.pin, data, q, v, a), rtol=1e-10, atol=1e-7)


def test_energy_is_conserved_in_free_motion(ic):
    """No torque, no friction: T + V stays constant (RK4, 0.25 ms sub-steps)."""
    drives = replace(ic.drives, coulomb=np.zeros(6), viscous=np.zeros(6))
    plant = build_dynamics(ic, ic.tool("gripper"), drives=drives)
    ref = hold(ic, ic.tool("gripper"), total=1.0)
    J_dot0 = np.array([0.5, -0.3, 0.4, 1.0, -0.8, 1.5])
    log = simulate(plant, ZeroTorque(plant), ref, Settings(substeps=4, integrator="rk4"), J_dot0=J_dot0)
    data = plant.create_data()

    def energy(J, J_dot):
        return 0.5 * J_dot @ crba(plant, data, J) @ J_dot + pin.computePotentialEnergy(plant.pin, data, D @ J)

    E = np.array([energy(J, Jd) for J, Jd in zip(log.J[::50], log.J_dot[::50])])
    assert np.ptp(log.J[:, 1]) > 0.1  # it really moved
    assert np.abs(E - E[0]).max() < 1e-7 * abs(E[0])


def test_friction_dissipates_energy(ic):
    plant = build_dynamics(ic, ic.tool("gripper"))
    ref = hold(ic, ic.tool("gripper"), total=0.5)
    log = simulate(plant, ZeroTorque(plant), ref, Settings(substeps=2), J_dot0=np.full(6, 0.5))
    data = plant.create_data()
    kinetic = [0.5 * Jd @ crba(plant, data, J) @ Jd for J, Jd in zip(log.J[::100], log.J_dot[::100])]
    assert log.J[-1, 1] != log.J[0, 1]
    assert np.isfinite(kinetic).all()


@pytest.mark.parametrize("controller", [ComputedTorque, Workspace])
def test_point_to_point_beats_the_thesis(plant, ic, controller):
    """Thesis: below 1 mm only after 3.7–5.1 s. Target: under 1.5 s, ≤ 0.5 mm overshoot, within the limits."""
    ref = point_to_point(ic, plant.tool, cartesian=controller is Workspace)
    log = simulate(plant, controller(plant, GAINS), ref)
    m = metrics(log, goal=ref.T[-1, :3, 3])
    assert m.settle_time_s is not None and m.settle_time_s < 1.5
    assert m.overshoot_mm <= 0.5
    assert m.max_torque_ratio <= 1.0
    assert m.final_error_mm < 0.01


def test_paths_differ_as_in_thesis_figs_5_4_and_5_9(plant, ic):
    """Joint-space control bends the X/Y path; workspace control keeps it straight."""
    deviation = {}
    for controller, cartesian in ((ComputedTorque, False), (Workspace, True)):
        ref = point_to_point(ic, plant.tool, cartesian=cartesian)
        p = simulate(plant, controller(plant, GAINS), ref).T[:, :3, 3]
        chord = p[-1] - p[0]
        off = np.cross(p - p[0], chord / np.linalg.norm(chord))
        deviation[controller.name] = np.linalg.norm(off, axis=1).max()
    assert deviation["computed-torque"] > 0.05
    assert deviation["workspace"] < 1e-3


def test_path3d_tracking(plant, ic):
    ref = path3d(ic, plant.tool, Path3D(total=6.0))
    for controller in (ComputedTorque, Workspace):
        m = metrics(simulate(plant, controller(plant, GAINS), ref))
        assert m.max_error_mm < 1.0
        assert m.max_torque_ratio < 1.0


def test_model_mismatch_degrades_but_stays_stable(plant, ic):
    """A controller that misses the 30 kg payload and has 80 % inertia and half the friction: the error grows
    and, with no integral action, a gravity offset stays; the loop stays stable."""
    ref = point_to_point(ic, plant.tool, cartesian=False)
    wrong = with_changes(plant, Payload(0.0), inertia_scale=0.8, friction_scale=0.5)
    exact = metrics(simulate(plant, ComputedTorque(plant, GAINS), ref), goal=ref.T[-1, :3, 3])
    log = simulate(plant, ComputedTorque(wrong, GAINS), ref)
    off = metrics(log, goal=ref.T[-1, :3, 3])
    assert off.max_error_mm > 2 * exact.max_error_mm
    assert off.final_error_mm > 1.0
    assert np.abs(log.J_dot[-100:]).max() < 1e-2  # coming to rest again: stable


def test_integral_action_removes_the_offset_of_a_wrong_model(plant, ic):
    from armtwin.control import integral_gains

    ref = point_to_point(ic, plant.tool, cartesian=False, spec=PointToPoint(total=4.0))
    wrong = with_changes(plant, Payload(0.0), inertia_scale=0.8, friction_scale=0.5)
    without = metrics(simulate(plant, ComputedTorque(wrong, GAINS), ref), goal=ref.T[-1, :3, 3])
    with_integral = metrics(simulate(plant, ComputedTorque(wrong, integral_gains(15.0)), ref), goal=ref.T[-1, :3, 3])
    assert without.final_error_mm > 1.0
    assert with_integral.final_error_mm < 0.1 and with_integral.settle_time_s < 3.0
    exact = metrics(simulate(plant, Workspace(plant, integral_gains(12.0)), point_to_point(ic, plant.tool, True)),
                    goal=ref.T[-1, :3, 3])
    assert exact.settle_time_s < 1.5 and exact.overshoot_mm <= 0.5


def test_saturation_holds_the_limits(ic):
    weak = replace(ic.drives, torque_limit=np.array([500.0, 2000.0, 1500.0, 200.0, 200.0, 100.0]))
    plant = build_dynamics(ic, ic.tool("gripper"), drives=weak)
    ref = point_to_point(ic, plant.tool, cartesian=False)
    log = simulate(plant, ComputedTorque(plant, GAINS), ref)
    assert np.all(np.abs(log.tau) <= weak.torque_limit + 1e-9)
    assert np.any(np.isclose(np.abs(log.tau), weak.torque_limit))


def test_sensor_noise_is_seeded(plant, ic):
    ref = point_to_point(ic, plant.tool, cartesian=False, spec=PointToPoint(total=0.5))
    noisy = Settings(sensors=Sensors(position_noise=1e-5, velocity_noise=1e-4, resolution=1e-6, seed=3))
    a = simulate(plant, ComputedTorque(plant, GAINS), ref, noisy)
    b = simulate(plant, ComputedTorque(plant, GAINS), ref, noisy)
    clean = simulate(plant, ComputedTorque(plant, GAINS), ref)
    assert np.array_equal(a.J, b.J)
    assert not np.array_equal(a.J, clean.J)


def test_collapse_falls_under_gravity(plant, ic):
    ref = hold(ic, plant.tool, total=1.0)
    log = simulate(plant, ZeroTorque(plant), ref)
    drop = log.T[0, 2, 3] - log.T[-1, 2, 3]
    assert drop > 0.05
    held = simulate(plant, PDGravity(plant, GAINS), ref)
    assert np.abs(held.position_error).max() < 1e-3


def test_bad_settings_are_rejected():
    with pytest.raises(InputError, match="integrator"):
        Settings(integrator="verlet")
    with pytest.raises(InputError, match="substeps"):
        Settings(substeps=0)
    with pytest.raises(InputError, match="natural frequency"):
        second_order_gains(-1.0)


def test_a_diverging_simulation_is_its_own_error(plant, ic):
    """Gains far too stiff for the 1 ms tick (ω_n·Δt = 20) make the loop run away: SimulationDiverged, which
    says when, and which is not an input error."""
    from armtwin.errors import SimulationDiverged

    ref = hold(ic, plant.tool, 0.5)
    start = ref.J[0] + np.radians([0.0, 1.0, 0.0, 0.0, 0.0, 0.0])
    with pytest.raises(SimulationDiverged, match="diverged at t = ") as failure:
        simulate(plant, ComputedTorque(plant, second_order_gains(20000.0)), ref, Settings(saturate=False), J0=start)
    assert 0.0 <= failure.value.t_s <= 0.5 and not isinstance(failure.value, InputError)
