"""Identification proved on plants whose truth is known.

Independent references: pinocchio's RNEA through armtwin.dynamics (the regressor must reproduce it), the
closed-loop simulator (armtwin.simulation, whose compiled plant shares no code with the regressor), and a
computed-torque controller's tracking of the true plant.
"""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest
from typer.testing import CliRunner

from armtwin.cli.main import app
from armtwin.control import ComputedTorque, second_order_gains
from armtwin.dynamics import build_dynamics, inverse_dynamics
from armtwin.errors import InputError
from armtwin.identify import (
    FourierTrajectory,
    base_basis,
    differentiate,
    identified_dynamics,
    identified_robot,
    identify,
    ordinary_least_squares,
    parameters,
    read_log,
    regressor,
    validation_error,
    write_csv,
)
from armtwin.identify.consistency import is_consistent
from armtwin.identify.plant import Truth, record
from armtwin.model import load_robot, parse_robot
from armtwin.model.writer import robot_to_toml
from armtwin.simulation import PointToPoint, metrics, point_to_point, simulate

#: Encoder quantum of the simulated logs: a 20-bit motor encoder behind a 1:100 gear (rad at the joint).
RESOLUTION = 2.0 * np.pi / 2 ** 20 / 100
#: Current-sensor noise of the simulated logs: 0.5 % of each motor's torque limit (N·m, one sigma).
TORQUE_NOISE_FRACTION = 0.005


def _motion(seed: int, J0, period: float, harmonics: int = 5) -> FourierTrajectory:
    rng = np.random.default_rng(seed)
    shape = (6, harmonics)
    fall = np.arange(1, harmonics + 1)
    return FourierTrajectory(np.asarray(J0, dtype=float), rng.normal(0, 0.25, shape) / fall,
                             rng.normal(0, 0.25, shape) / fall, period)


FIT_MOTION = _motion(3, [0.0, 0.2, 0.1, 0.0, 0.3, 0.0], 10.0)
CHECK_MOTION = _motion(4, [0.3, 0.1, 0.2, 0.5, -0.3, 0.0], 8.0)


@pytest.fixture(scope="module")
def arm():
    robot = load_robot()
    nominal = build_dynamics(robot)
    truth = Truth.random(0)
    return robot, nominal, truth, truth.plant(robot), base_basis(nominal)


@pytest.fixture(scope="module")
def noisy(arm):
    """Identification from a simulated log with encoder quantisation and torque noise, and its validation log."""
    robot, nominal, truth, plant, basis = arm
    noise = TORQUE_NOISE_FRACTION * robot.drives.torque_limit
    fit_log = record(plant, nominal, FIT_MOTION, 20.0, RESOLUTION, noise, seed=0)
    check_log = record(plant, nominal, CHECK_MOTION, 16.0, RESOLUTION, noise, seed=7)
    samples = differentiate(fit_log.t, fit_log.J, fit_log.tau)
    return identify(nominal, samples, basis=basis), samples, differentiate(check_log.t, check_log.J, check_log.tau)


def test_regressor_reproduces_inverse_dynamics(arm):
    robot, _, _, plant, _ = arm
    rng = np.random.default_rng(1)
    J, J_dot, J_ddot = rng.normal(size=(3, 40, 6))
    W = regressor(plant, plant.create_data(), J, J_dot, J_ddot)
    tau = inverse_dynamics(plant, plant.create_data(), J, J_dot, J_ddot)
    assert np.abs(W @ parameters(plant) - tau).max() <= 1e-9 * np.abs(tau).max()


def test_base_parameters_are_the_visible_combinations(arm):
    _, nominal, _, plant, basis = arm
    assert basis.size == 52  # 40 rigid-body and armature combinations, 12 friction coefficients
    assert basis.gap > 1e6  # the rank is unambiguous
    rng = np.random.default_rng(2)
    W = regressor(nominal, nominal.create_data(), *rng.normal(size=(3, 30, 6))).reshape(-1, 78)
    theta = parameters(plant)  # parameters the basis was not computed with
    assert np.allclose(W @ theta, basis.columns(W) @ basis.base(theta), rtol=0, atol=1e-9 * np.abs(W @ theta).max())
    assert np.linalg.matrix_rank(basis.columns(W)) == basis.size


def test_physical_consistency_of_a_body():
    good = build_dynamics(load_robot()).pin.inertias[3].toDynamicParameters()
    assert is_consistent(good)
    negative_mass = good.copy()
    negative_mass[0] = -1.0
    assert not is_consistent(negative_mass)
    triangle = good.copy()  # I_xx > I_yy + I_zz about the frame origin breaks the triangle inequality
    triangle[4] = triangle[6] + triangle[9] + 1.0
    assert not is_consistent(triangle)


def test_noise_free_log_gives_the_true_base_parameters(arm, tmp_path):
    """Positions alone through CSV, filter and differences: the base parameters to 1e-6."""
    robot, nominal, truth, plant, basis = arm
    t = np.arange(0.0, 20.0, 1e-3)
    J, J_dot, J_ddot = FIT_MOTION.at(t)
    write_csv(tmp_path / "log.csv", t, J, inverse_dynamics(plant, plant.create_data(), J, J_dot, J_ddot))
    log = read_log(tmp_path / "log.csv")
    ident = identify(nominal, differentiate(log.t, log.J, log.tau), basis=basis)
    beta = basis.base(parameters(plant))
    assert ident.fit.physically_consistent
    assert np.abs(ident.fit.base_parameters - beta).max() <= 1e-6 * np.abs(beta).max()
    assert ident.fit.fit_torque_rms_error_rel < 1e-6
    known = identify(nominal, differentiate(log.t, log.J, log.tau), payload=truth.payload, basis=basis)
    assert np.abs(known.fit.base_parameters - beta).max() <= 1e-6 * np.abs(beta).max()


def test_noisy_log_within_stated_bounds(arm, noisy):
    """Quantised encoders and 0.5 % torque noise: every base parameter within 3 % of the largest, the fit
    physically consistent and no worse than plain least squares, the unseen log within 5 % rms."""
    _, nominal, _, plant, basis = arm
    ident, samples, check = noisy
    beta = basis.base(parameters(plant))
    error = np.abs(ident.fit.base_parameters - beta).max() / np.abs(beta).max()
    W = samples.finish(regressor(nominal, nominal.create_data(), samples.J, samples.J_dot, samples.J_ddot))
    ols = ordinary_least_squares(W, samples.finish(samples.tau), basis)
    assert ident.fit.physically_consistent
    assert error <= 0.03
    assert error <= np.abs(ols - beta).max() / np.abs(beta).max()
    validation = validation_error(ident, check)
    assert validation.torque_rms_error_rel <= 0.05
    assert len(validation.per_joint_rms_Nm) == 6 and max(validation.per_joint_rms_Nm) > 0
    summary = replace(ident.summary(), validation=validation).as_dict()
    assert summary["validation_torque_rms_error_rel"] == validation.torque_rms_error_rel
    assert "robot_file" not in summary and "validation_torque_rms_error_rel" not in ident.summary().as_dict()


def test_identified_model_tracks_the_true_plant_better(arm, noisy):
    """Computed torque on the identified model against computed torque on the robot file's model (told the
    true payload): settle time and error on the thesis's point-to-point move."""
    robot, _, truth, plant, _ = arm
    ident, _, _ = noisy
    reference = point_to_point(robot, None, False, PointToPoint())
    goal = reference.T[-1, :3, 3]
    results = {}
    for name, model in (("identified", identified_dynamics(ident)),
                        ("nominal", build_dynamics(robot, payload=truth.payload))):
        results[name] = metrics(simulate(plant, ComputedTorque(model, second_order_gains(12.0)), reference), goal)
    identified, nominal = results["identified"], results["nominal"]
    assert identified.settle_time_s is not None and identified.settle_time_s < 1.2
    assert nominal.settle_time_s is None or nominal.settle_time_s > identified.settle_time_s
    assert identified.max_error_mm < 0.5 * nominal.max_error_mm
    assert identified.final_error_mm < 0.2 * nominal.final_error_mm


def test_identified_robot_file_round_trips(arm, noisy, tmp_path):
    robot, _, truth, _, _ = arm
    ident, _, _ = noisy
    path = tmp_path / "identified.toml"
    path.write_text(robot_to_toml(identified_robot(ident)), encoding="utf-8")
    again = build_dynamics(load_robot(str(path)))
    assert np.allclose(parameters(again), ident.fit.theta, rtol=1e-12, atol=1e-12)
    for link in load_robot(str(path)).inertials:
        assert link.mass > 0 and np.linalg.eigvalsh(link.inertia).min() > 0


def test_robot_writer_round_trips_the_shipped_robots():
    for name in ("r2000ic_210f", "r2000ib_210f"):
        robot = load_robot(name)
        again = parse_robot(robot_to_toml(robot, comment="copy"), source="copy.toml")
        assert again.geometry == robot.geometry and again.tools.keys() == robot.tools.keys()
        assert np.allclose(again.limits.lower, robot.limits.lower, rtol=1e-14, atol=0)
        assert np.allclose(again.drives.acceleration, robot.drives.acceleration, rtol=1e-14, atol=0)
        for a, b in zip(again.inertials, robot.inertials):
            assert a.name == b.name and a.mass == b.mass and np.array_equal(a.inertia, b.inertia)


def test_bad_logs_are_refused_with_the_line(tmp_path):
    bad_header = tmp_path / "header.csv"
    bad_header.write_text("t,J1,J2\n0,0,0\n")
    with pytest.raises(InputError, match=r"header.csv:1: the header"):
        read_log(bad_header)
    bad_value = tmp_path / "value.csv"
    bad_value.write_text("t,J1,J2,J3,J4,J5,J6,tau1,tau2,tau3,tau4,tau5,tau6\n" + ",".join(["0"] * 13) + "\n"
                         + ",".join(["0.001"] + ["x"] * 12) + "\n")
    with pytest.raises(InputError, match=r"value.csv:3: every value must be a number"):
        read_log(bad_value)
    t = np.array([0.0, 0.001, 0.002, 0.004, 0.005])
    with pytest.raises(InputError, match="evenly spaced"):
        differentiate(t, np.zeros((5, 6)), np.zeros((5, 6)))
    with pytest.raises(InputError, match="too few"):
        differentiate(np.arange(100) * 1e-3, np.zeros((100, 6)), np.zeros((100, 6)))


def test_cli_identify_json_validate_and_write_robot(noisy, tmp_path):
    _, samples, check = noisy
    fit_csv, check_csv, out = tmp_path / "fit.csv", tmp_path / "check.csv", tmp_path / "identified.toml"
    for path, s in ((fit_csv, samples), (check_csv, check)):
        write_csv(path, s.t, s.J, s.tau)  # already filtered positions: a smooth log
    result = CliRunner().invoke(app, ["identify", str(fit_csv), "--validate", str(check_csv),
                                      "--write-robot", str(out), "--json"])
    assert result.exit_code == 0, result.output
    summary = json.loads(result.stdout)
    assert set(summary) >= {"base_parameters", "condition_number", "fit_torque_rms_error_rel", "per_joint_rms_Nm",
                            "validation_torque_rms_error_rel"}
    assert len(summary["base_parameters"]) == 52 and len(summary["per_joint_rms_Nm"]) == 6
    assert summary["validation_torque_rms_error_rel"] <= 0.05
    again = CliRunner().invoke(app, ["identify", str(check_csv), "--robot", str(out), "--json"])
    assert again.exit_code == 0, again.output
    assert json.loads(again.stdout)["fit_torque_rms_error_rel"] <= 0.05


def test_cli_identify_input_errors(tmp_path):
    missing = CliRunner().invoke(app, ["identify", str(tmp_path / "none.csv")])
    assert missing.exit_code == 2 and "no such log file" in missing.output
    still = tmp_path / "still.csv"
    t = np.arange(3000) * 1e-3
    write_csv(still, t, np.zeros((3000, 6)), np.zeros((3000, 6)) + 1.0)
    refused = CliRunner().invoke(app, ["identify", str(still)])
    assert refused.exit_code == 1 and "excitation" in refused.output
    payload = CliRunner().invoke(app, ["identify", str(still), "--payload", "ten"])
    assert payload.exit_code == 2 and "--payload" in payload.output


@pytest.fixture(scope="module")
def excitation(arm):
    from armtwin.identify.excitation import plan_excitation

    _, nominal, _, _, basis = arm
    return plan_excitation(nominal, period=10.0, harmonics=3, samples=40, iterations=6, basis=basis)


def test_excitation_is_better_conditioned_and_inside_every_limit(arm, excitation):
    robot, nominal, _, _, _ = arm
    assert excitation.condition_number < 0.2 * excitation.initial_condition_number
    t = np.arange(0.0, 10.0, 1e-3)
    J, J_dot, J_ddot = excitation.trajectory.at(t)
    assert np.all(robot.limits.within(J))
    assert np.all(np.abs(J_dot) <= robot.limits.speed) and np.all(np.abs(J_ddot) <= robot.drives.acceleration)
    tau = inverse_dynamics(nominal, nominal.create_data(), J, J_dot, J_ddot)
    assert np.all(np.abs(tau) <= robot.drives.torque_limit)
    from armtwin.kinematics import link_frames

    frames = link_frames(robot, J[::10])
    assert np.min(frames[:, 3:, 2, 3] - frames[:, :1, 2, 3]) >= 0.3 - 1e-9  # forearm and wrist above the floor
    _, v0, a0 = excitation.trajectory.at(0.0)
    assert np.abs(v0).max() < 1e-12 and np.abs(a0).max() < 1e-12  # starts (and, periodic, ends) at rest


def test_excitation_keeps_clear_of_an_obstacle_on_its_unconstrained_path(arm, excitation):
    """A ball put where the unconstrained excitation takes the faceplate: planned in that cell, the motion keeps
    the cell's clearance, confirmed on the meshes at 1 kHz (the unconstrained one collides with the ball)."""
    from armtwin.cell.collision import compute_distances, path_clearance
    from armtwin.cell.geometry import Body, CellGeometry, Sphere
    from armtwin.cell.world import build_collision_model
    from armtwin.identify.excitation import plan_excitation
    from armtwin.kinematics import fk

    robot, nominal, _, _, basis = arm
    t = np.arange(0.0, 10.0, 1e-3)
    J, _, _ = excitation.trajectory.at(t)
    p = fk(robot, J)[:, :3, 3]
    k = int(np.argmax(np.linalg.norm(p - p[0], axis=1)))  # where the faceplate is farthest from its start
    ball = np.eye(4)
    ball[:3, 3] = p[k]
    world = build_collision_model(robot, None, CellGeometry(obstacles=(Body("ball", Sphere(0.1), ball),),
                                                            clearance=0.02))
    data = world.create_data()
    assert compute_distances(world, data, J[0]).distance_m > 0.1  # the start is clear of it
    assert path_clearance(world, data, J[::10]).min_clearance_m <= 0.0  # the unconstrained motion hits it
    clear = plan_excitation(nominal, period=10.0, harmonics=3, samples=40, iterations=6, basis=basis, world=world)
    J_clear, _, _ = clear.trajectory.at(t)
    check = path_clearance(world, world.create_data(), J_clear, t=t)
    assert check.keeps(0.02) and check.min_clearance_m >= 0.02
    assert clear.min_clearance_m == pytest.approx(check.min_clearance_m) and clear.clearance_bound_m >= 0.02
    assert clear.clearance_required_m == 0.02 and clear.condition_number < clear.initial_condition_number


def test_cli_plan_excitation_writes_a_program_and_a_trajectory(tmp_path):
    from armtwin.tp import parse_file

    program = tmp_path / "EXCITE.LS"
    result = CliRunner().invoke(app, ["identify", "plan-excitation", "-o", str(program), "--harmonics", "3",
                                      "--iterations", "2", "--json"])
    assert result.exit_code == 0, result.output
    summary = json.loads(result.stdout)
    assert summary["condition_number"] < summary["initial_condition_number"]
    # In the thesis cell by default: the clearance on the meshes, at least the cell's 20 mm everywhere.
    assert summary["cell"] == "thesis" and summary["clearance_required_mm"] == 20.0
    assert summary["min_clearance_mm"] >= summary["clearance_bound_mm"] >= 20.0 and len(summary["clearance_pair"]) == 2
    parsed = parse_file(program)
    assert len(parsed.positions) == 101 and parsed.instructions[-1].text.endswith("FINE")
    first = [v.value for v in parsed.positions[0].groups[0].values]
    csv = tmp_path / "excite.csv"
    result = CliRunner().invoke(app, ["identify", "plan-excitation", "-o", str(csv), "--harmonics", "3",
                                      "--iterations", "2"])
    assert result.exit_code == 0, result.output
    data = np.loadtxt(csv, delimiter=",", skiprows=1)
    assert data.shape == (10001, 7)
    assert np.allclose(np.degrees(data[0, 1:]), first, atol=1e-3)  # the same motion, the same start
    bad = CliRunner().invoke(app, ["identify", "plan-excitation", "-o", str(tmp_path / "x.txt")])
    assert bad.exit_code == 2 and ".LS" in bad.output


def test_a_twin_log_is_refused_with_the_reason(tmp_path):
    import sqlite3

    path = tmp_path / "twin.db"
    db = sqlite3.connect(path)
    db.execute("CREATE TABLE samples (id INTEGER PRIMARY KEY, t_s REAL, j1 REAL, tau1 REAL)")
    db.commit()
    db.close()
    with pytest.raises(InputError, match="predicted torques"):
        read_log(path)
    with pytest.raises(InputError, match="must be a .csv"):
        read_log(tmp_path / "other.txt")
