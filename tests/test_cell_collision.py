"""Cell geometry, the collision world and its checks: meshes against the kinematics, the compiled sphere model
against the exact meshes, distances against geometry worked by hand, the spacing bound, the cell file's errors."""

import numpy as np
import pytest

from armtwin import load_robot
from armtwin.cell import load_cell
from armtwin.cell.collision import compute_collisions, compute_distances, path_clearance, segment_clear
from armtwin.cell.geometry import Body, Box, CellGeometry, Cylinder, Sphere, arm_meshes
from armtwin.cell.model import parse_cell
from armtwin.cell.spheres import link_frames_compiled, sphere_clearance
from armtwin.cell.stations import working_states
from armtwin.cell.world import WRIST_PAIRS, build_collision_model
from armtwin.conventions import pendant_to_serial
from armtwin.errors import InputError, RobotFileError
from armtwin.kinematics import fk, ik_batch
from armtwin.kinematics.fk import link_frames

ROBOT = load_robot()
TOOL = ROBOT.tool("gripper")


@pytest.fixture(scope="module")
def thesis():
    cell = load_cell()
    model = build_collision_model(ROBOT, TOOL, cell.geometry, working_states(cell.stations))
    return cell, model, model.create_data()


def _random_joints(n, seed=1):
    rng = np.random.default_rng(seed)
    J = rng.uniform(ROBOT.limits.lower, ROBOT.limits.upper, (4 * n, 6))
    J[:, 3] = rng.uniform(-np.pi, np.pi, len(J))
    J[:, 5] = rng.uniform(-np.pi, np.pi, len(J))
    return J[ROBOT.limits.within(J)][:n]


def test_meshes_sit_where_the_links_are():
    g = ROBOT.geometry
    m = arm_meshes(ROBOT.name)
    lo = {k: v.vertices.min(axis=0) for k, v in m.items()}
    hi = {k: v.vertices.max(axis=0) for k, v in m.items()}
    assert lo["base_link"][2] == pytest.approx(0.0, abs=1e-3) and hi["base_link"][2] < g.world_height
    assert np.all(lo["J1"] < [g.a1, 0, 0]) and np.all(hi["J1"] > [g.a1, 0, 0])  # J2 axis inside the turret
    assert hi["J2"][2] > g.c2 > lo["J2"][2]  # the upper arm reaches the elbow
    assert hi["J3"][0] < g.c3 < hi["J4"][0] and lo["J4"][0] < g.c3  # the wrist housing holds the wrist centre
    assert hi["J6"][0] == pytest.approx(g.c4, abs=1e-3)  # the flange face, 215 mm from the wrist centre


def test_compiled_chain_matches_fk(thesis):
    _, model, _ = thesis
    for J in _random_joints(20):
        assert np.allclose(link_frames_compiled(model.spheres, J), link_frames(ROBOT, J)[:7], atol=1e-12)


def test_spheres_never_report_more_than_the_meshes(thesis):
    _, model, data = thesis
    import pinocchio as pin

    J = _random_joints(40, seed=3)
    approx, _ = sphere_clearance(model.spheres, J)
    assert not any(model.pair_names(k) in WRIST_PAIRS for k in range(len(model.pairs)))
    for row, value in zip(J, approx):
        pin.computeDistances(model.pin_model, data.data, model.geom, data.gdata, pendant_to_serial(row))
        exact = min(r.min_distance for r in data.gdata.distanceResults)
        assert value <= max(exact, 0.0) + 1e-9  # overlap depths are not compared, only their sign


def test_wrist_pairs_are_kept_apart_by_the_joint_limits():
    model = build_collision_model(ROBOT, None, CellGeometry(), wrist_pairs=True)
    data = model.create_data()
    import pinocchio as pin

    wrist = [k for k in range(len(model.pairs)) if model.pair_names(k) in WRIST_PAIRS]
    assert len(wrist) == 3
    lower, upper = ROBOT.limits.lower[4], ROBOT.limits.upper[4]
    smallest = np.inf
    for J4 in np.radians(np.arange(-180, 180, 45)):
        for J5 in np.linspace(lower, upper, 21):
            for J6 in (0.0, np.pi / 2):
                q = pendant_to_serial(np.array([0, 0, 0, J4, J5, J6]))
                pin.computeDistances(model.pin_model, data.data, model.geom, data.gdata, q)
                smallest = min(smallest, min(data.gdata.distanceResults[k].min_distance for k in wrist))
    assert smallest > 0.015


def test_distance_to_a_sphere_worked_by_hand():
    # At the zero pose the tool points along +X: the charge box (150 x 150 x 60 mm, its 60 mm along the tool)
    # ends 30 mm past the TCP; a 50 mm sphere 60 mm beyond that face is 60 mm away.
    tcp = fk(ROBOT, np.zeros(6), TOOL)[:3, 3]
    T = np.eye(4)
    T[:3, 3] = tcp + [0.030 + 0.060 + 0.050, 0.0, 0.0]
    geometry = CellGeometry(obstacles=(Body("ball", Sphere(0.05), T),), charge=Body("charge", Box(np.array([0.15, 0.15, 0.06])), np.eye(4)))
    model = build_collision_model(ROBOT, TOOL, geometry)
    data = model.create_data()
    c = compute_distances(model, data, np.zeros(6))
    assert c.pair == ("charge", "ball")
    assert c.distance_m == pytest.approx(0.060, abs=1e-6)
    assert not compute_collisions(model, data, np.zeros(6))
    approx, _ = sphere_clearance(model.spheres, np.zeros((1, 6)))
    assert approx[0] <= 0.060 + 1e-9


def test_a_collision_between_two_free_samples_is_found():
    # A thin pillar in the way of a J1 swing: both ends are free, the middle hits it.
    T = np.eye(4)
    T[:3, 3] = [1.5, 0.0, 0.0]
    pillar = Body("pillar", Cylinder(0.05, 3.0), T)
    model = build_collision_model(ROBOT, TOOL, CellGeometry(obstacles=(pillar,)))
    data = model.create_data()
    a, b = np.radians([-60, 0, 0, 0, -90, 0]), np.radians([60, 0, 0, 0, -90, 0])
    assert compute_distances(model, data, a).distance_m > 0.05 and compute_distances(model, data, b).distance_m > 0.05
    along = path_clearance(model, data, np.stack([a, b]))
    assert along.samples > 10 and not along.collision_free and along.pair[1] == "pillar"
    assert not segment_clear(model, a, b, 0.0)
    c = np.radians([-60, 0, 0, 0, -90, 0])
    assert segment_clear(model, a, c, 0.02)


def test_thesis_positions_keep_the_clearance(thesis):
    cell, model, data = thesis
    assert model.clearance == pytest.approx(0.020)
    J = None
    for name, T in cell.positions.items():
        J, ok = ik_batch(ROBOT, T[None], near=J, tool=TOOL, config=cell.config)
        assert ok[0], name
        assert compute_distances(model, data, J[0]).distance_m >= model.clearance, name
        J = J[0]


def test_closed_press_is_an_obstacle_at_the_place_point(thesis):
    cell, _, _ = thesis
    closed = build_collision_model(ROBOT, TOOL, cell.geometry, {"press": "closed", "oven_buffer": "open"})
    J, _ = ik_batch(ROBOT, cell.pose("P7")[None], tool=TOOL, config=cell.config)
    c = compute_distances(closed, closed.create_data(), J[0])
    assert c.collides and "upper_mould_closed" in c.pair


CELL = """
[cell]
name = "t"
title = "t"
robot = "r2000ic_210f"
tool = "gripper"
uframe_xyzwpr = [0, 0, 0, 0, 0, 0]
config = "N U T, 0, 0, 0"
[charge]
mass_kg = 1.0
accel_limit_m_s2 = 5.0
[positions]
A = [1500, 0, 300, 180, 0, 180]
B = [1500, 500, 300, 180, 0, 180]
[transfer]
pick = "A"
place = "B"
tp_joint_percent = 80
tp_linear_mm_s = 1000
thesis_point_interval_s = 2
"""


@pytest.mark.parametrize("extra, field", [
    ('[[obstacle]]\nname = "p"\nshape = "cone"\nsize_mm = [1, 2]\npose = [0, 0, 0, 0, 0, 0]', "obstacle[1] (p).shape"),
    ('[[obstacle]]\nname = "p"\nshape = "box"\nsize_mm = [1, 2]\npose = [0, 0, 0, 0, 0, 0]', "obstacle[1] (p).size_mm"),
    ('[[obstacle]]\nname = "p"\nshape = "box"\nsize_mm = [1, 2, -3]\npose = [0, 0, 0, 0, 0, 0]', "obstacle[1] (p).size_mm"),
    ('[[obstacle]]\nname = "p"\nshape = "sphere"\nsize_mm = [10]', "obstacle[1] (p).pose"),
    ('[[obstacle]]\nname = "p"\nshape = "mesh"\nfile = "nowhere.stl"\npose = [0, 0, 0, 0, 0, 0]', "obstacle[1] (p).file"),
    ('[[obstacle]]\nname = "p"\nshape = "sphere"\nsize_mm = [10]\npose = [0, 0, 0, 0, 0, 0]\nstation = "x"',
     "obstacle[1] (p).station"),
    ('[[station]]\nname = "s"\nkind = "robot"', "station[1] (s).kind"),
    ('[[station]]\nname = "s"\nkind = "press"\nsignals = { close = "DX[1]" }', "station[1] (s).signals.close"),
    ('[[station]]\nname = "s"\nkind = "press"\npositions = ["Q"]', "station[1] (s).positions"),
    ('[[station]]\nname = "s"\nkind = "press"\nstates = ["open"]\nstate = "shut"', "station[1] (s).state"),
    # every array of tables counts its entries from 1: the second entry is [2]
    ('[[obstacle]]\nname = "p"\nshape = "sphere"\nsize_mm = [10]\npose = [0, 0, 0, 0, 0, 0]\n'
     '[[obstacle]]\nname = "q"\nshape = "box"\nsize_mm = [1, 2]\npose = [0, 0, 0, 0, 0, 0]', "obstacle[2] (q).size_mm"),
    ('[[obstacle]]\nname = "p"\nshape = "sphere"\nsize_mm = [10]\npose = [0, 0, 0, 0, 0, 0]\n'
     '[[obstacle]]\nname = "q"\nshape = "sphere"\nsize_mm = [10]\npose = [0, 0, 0, 0, 0, 0]\nstation = "x"',
     "obstacle[2] (q).station"),
    ('[[tool_shape]]\nname = "t"\nshape = "sphere"\nsize_mm = [10]\npose = [0, 0, 0, 0, 0, 0]\n'
     '[[tool_shape]]\nname = "u"\nshape = "cone"\nsize_mm = [10]\npose = [0, 0, 0, 0, 0, 0]', "tool_shape[2] (u).shape"),
    ('[[station]]\nname = "s"\nkind = "press"\n[[station]]\nname = "r"\nkind = "robot"', "station[2] (r).kind"),
])
def test_a_malformed_cell_names_the_entry_and_field(extra, field):
    with pytest.raises(RobotFileError) as info:
        parse_cell(CELL + extra, "c.toml")
    assert info.value.field == field


def test_a_cell_without_geometry_still_loads():
    cell = parse_cell(CELL, "c.toml")
    assert cell.geometry.obstacles == () and cell.stations == ()


def test_pruned_distances_equal_pinocchios(thesis):
    from armtwin.cell.collision import compute_all_distances

    _, model, data = thesis
    for J in _random_joints(15, seed=7):
        pruned, full = compute_distances(model, data, J), compute_all_distances(model, data, J)
        if full.distance_m > 0:
            assert pruned.distance_m == pytest.approx(full.distance_m, abs=1e-6)  # GJK tolerance
            assert pruned.pair == full.pair
        else:
            assert pruned.distance_m <= 0


def test_plan_transfer_json_reports_the_clearance(tmp_path):
    import json
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-m", "armtwin", "plan", "transfer", "--json"], capture_output=True,
                         text=True, check=True).stdout
    summary = json.loads(out)
    assert summary["collision_free"] is True and summary["clearance_ok"] is True
    assert summary["min_clearance_mm"] >= summary["clearance_bound_mm"] >= 20.0
    assert len(summary["clearance_pair"]) == 2


def _thesis_cell_with(tmp_path, extra: str, replace: tuple[str, str] | None = None):
    from importlib import resources

    text = (resources.files("armtwin") / "cells" / "thesis_cell.toml").read_text(encoding="utf-8")
    if replace is not None:
        assert replace[0] in text
        text = text.replace(*replace)
    path = tmp_path / "cell.toml"
    path.write_text(text + extra, encoding="utf-8")
    return path


def test_a_program_line_that_collides_is_an_error_and_the_controller_stops_there(tmp_path):
    from armtwin.cell.programs import builtin_program_path, check_files, default_io_path, resolve, run_program

    cell = _thesis_cell_with(tmp_path, '\n[[obstacle]]\nname = "pillar"\nshape = "cylinder"\n'
                                       'size_mm = [100.0, 1400.0]\npose = [1500.0, 0.0, 0.0, 0.0, 0.0, 0.0]\n')
    report = check_files([builtin_program_path()], resolve(None, str(cell)))
    assert not report.ok
    first = report.diagnostics[0].diagnostic
    assert first.code == "collision" and first.line == 47 and "pillar" in first.message
    run = run_program(builtin_program_path(), resolve(None, str(cell)), default_io_path())
    stop = run.summary.stopped_by_cell
    assert stop.line == 47 and stop.pair[1] == "pillar" and stop.distance_m < 0
    assert run.summary.lines[-1].line == 47  # nothing after the colliding line ran


def test_the_press_may_not_close_with_the_arm_in_its_withdrawal_zone(tmp_path):
    from armtwin.cell.programs import builtin_program_path, default_io_path, resolve, run_program

    # Widen the zone towards the robot so that it holds P9 (X 1650), where the program closes the press.
    zone = ("zone = { shape = \"box\", size_mm = [700.0, 700.0, 1380.0], pose = [2250.0, 0.0, 710.0, 0.0, 0.0, 0.0] }",
            "zone = { shape = \"box\", size_mm = [1400.0, 700.0, 1380.0], pose = [1900.0, 0.0, 710.0, 0.0, 0.0, 0.0] }")
    cell = _thesis_cell_with(tmp_path, "", zone)
    run = run_program(builtin_program_path(), resolve(None, str(cell)), default_io_path())
    zones = [v for v in run.summary.verdicts if v.code == "zone"]
    assert zones and zones[0].text.startswith("DO[101]=ON") and zones[0].pair[1] == "press"


def test_the_thesis_program_runs_clear_of_the_thesis_cell():
    from armtwin.cell.programs import builtin_program_path, default_io_path, resolve, run_program

    run = run_program(builtin_program_path(), resolve(), default_io_path())
    assert run.summary.verdicts == () and run.summary.stopped_by_cell is None


def test_placement_refines_on_the_planned_cycle_and_names_what_fails(thesis):
    from armtwin.cell.placement import base_transform, evaluate, moved_cell, optimise_placement, tour_moves
    from armtwin.cell.transfer import plan_hot_transfer

    cell, world, _ = thesis
    study = optimise_placement(cell, ROBOT, area_m=0.1, step_m=0.1, yaw_deg=0.0, refine=1)
    assert len(study.candidates) == 9 and study.current.feasible
    assert len(study.refined) == 2 and study.refined[0] is study.current
    # the refined measure is the planned cycle: at the file's base its hot transfer is plan transfer's own
    assert study.current.transfer_s == pytest.approx(plan_hot_transfer(cell, robot=ROBOT).summary.duration_s)
    # the hot transfer, plus the tour's other moves (each at least as long as nothing): longer than the transfer
    assert study.current.planned_cycle_s > study.current.transfer_s
    assert ("P1", "P2") in tour_moves(cell, list(cell.positions)) and ("P2", "P3") not in tour_moves(cell, list(cell.positions))
    assert study.best.feasible and study.best.planned_cycle_s <= study.current.planned_cycle_s
    assert study.current.planned_clearance_m >= cell.geometry.clearance
    # the stand-in ranks the grid; the refined best is chosen on the planned cycle, not on the stand-in
    ranked = min((c for c in study.candidates if c.feasible and (c.x_m, c.y_m) != (0.0, 0.0)),
                 key=lambda c: (round(c.cycle_s, 6), -c.min_manipulability))
    assert (study.refined[1].x_m, study.refined[1].y_m) == (ranked.x_m, ranked.y_m)
    d = study.as_dict()
    assert d["cell"] == cell.name and d["candidates"] == 9 and d["positions"] == list(cell.positions)
    assert d["cycle_gain_s"] == pytest.approx(study.current.planned_cycle_s - study.best.planned_cycle_s)
    assert d["best"]["x_mm"] == pytest.approx(study.best.x_m * 1000.0) and len(d["map"]["x_mm"]) == 9
    assert d["transfer_best_s"] == study.best.transfer_s
    far = evaluate(cell, world, -1.2, 0.0, 0.0, list(cell.positions))
    assert not far.feasible and far.why.startswith("out of reach")
    assert far.as_dict()["cycle_s"] is None  # no Infinity in the JSON
    with pytest.raises(InputError, match="refine"):
        optimise_placement(cell, ROBOT, refine=0)
    # The moved cell seen from a robot moved by T is the original moved by T⁻¹.
    T = base_transform(0.3, -0.2, 0.1)
    moved = moved_cell(cell, T)
    assert np.allclose(T @ moved.pose("P7"), cell.pose("P7"))
    assert np.allclose(T @ moved.geometry.obstacles[0].T_frame_body, cell.geometry.obstacles[0].T_frame_body)


def test_the_cell_picture_is_drawn(tmp_path, thesis):
    from armtwin.report.cell_figures import cell_figure

    cell, world, _ = thesis
    path = cell_figure(cell, world, np.zeros(6), tmp_path / "cell.png")
    assert path.stat().st_size > 10_000


@pytest.fixture(scope="module")
def pillar():
    """A pillar in the way of a J1 swing with the TCP low (benchmarks/cell_problem.py's problem)."""
    T = np.eye(4)
    T[:3, 3] = [1.9, 0.0, -0.5]
    T_tube = np.eye(4)
    T_tube[2, 3] = 0.30
    geometry = CellGeometry(obstacles=(Body("pillar", Cylinder(0.1, 1.6), T),),
                            tool=(Body("tube", Cylinder(0.06, 0.56), T_tube),), clearance=0.02)
    model = build_collision_model(ROBOT, TOOL, geometry)
    return model, model.create_data()


def _full_verdict(model, data, J, clearance):
    from armtwin.cell.collision import Verdict, compute_all_distances

    d = compute_all_distances(model, data, J).distance_m
    return Verdict.COLLIDES if d <= 0.0 else Verdict.TOO_CLOSE if d < clearance else Verdict.CLEAR


def test_the_screened_verdicts_equal_the_full_mesh_check(pillar):
    from armtwin.cell.collision import Verdict, classify

    model, data = pillar
    near = [[j1, j2, np.radians(-30), 0.0, np.radians(-60), 0.0] for j2 in np.radians([20, 30, 40, 50])
            for j1 in np.radians(np.linspace(-20, 20, 9))]
    J = np.vstack([near, _random_joints(60, seed=11)])
    full = np.array([_full_verdict(model, data, row, model.clearance) for row in J])
    assert set(full) == {Verdict.CLEAR, Verdict.TOO_CLOSE, Verdict.COLLIDES}
    np.testing.assert_array_equal(classify(model, data, J, model.clearance), full)


@pytest.mark.parametrize("J2, J3", [(0, -30), (5, -30), (10, -30), (0, -10), (20, -30)])
def test_the_decision_along_a_path_equals_the_full_mesh_check(pillar, J2, J3):
    from armtwin.cell.collision import compute_all_distances, resample

    model, data = pillar
    path = np.radians([[-40, J2, J3, 0, -60, 0], [40, J2, J3, 0, -60, 0]])
    spacing = 0.05
    kept, _ = resample(model, path, spacing)
    exact = [compute_all_distances(model, data, q) for q in kept]
    d = np.array([e.distance_m for e in exact])
    closest = exact[int(np.argmin(d))]
    c = path_clearance(model, data, path, spacing=spacing, exact_minimum=False)
    assert c.keeps(model.clearance) == (d.min() - spacing / 2 >= model.clearance)
    assert c.collision_free == (d.min() - spacing / 2 > 0.0)
    assert c.bound_m <= d.min() + 1e-6 and c.exact_checks < len(kept) / 4
    if d.min() <= 0.0:
        assert c.min_clearance_m <= 0.0 and c.pair == closest.pair
    elif c.minimum_proven or not c.keeps(model.clearance):
        assert c.pair == closest.pair and c.min_clearance_m == pytest.approx(d.min(), abs=1e-5)  # GJK tolerance
    else:
        assert c.min_clearance_m >= d.min() - 1e-6  # the exact distance at the sphere-closest sample
        assert np.any(np.isclose(d, c.min_clearance_m, atol=1e-5))


def test_the_exact_minimum_is_the_full_mesh_checks(pillar):
    from armtwin.cell.collision import compute_all_distances, resample

    model, data = pillar
    path = np.radians([[-40, 5, -30, 0, -60, 0], [40, 5, -30, 0, -60, 0]])
    kept, _ = resample(model, path, 0.05)
    exact = [compute_all_distances(model, data, q) for q in kept]
    k = int(np.argmin([e.distance_m for e in exact]))
    c = path_clearance(model, data, path, spacing=0.05)
    assert c.minimum_proven and c.pair == exact[k].pair
    assert c.min_clearance_m == pytest.approx(exact[k].distance_m, abs=1e-5)


@pytest.mark.parametrize("J2, J3", [(0, -30), (5, -30), (10, -30), (0, -10), (20, -30), (-10, -30)])
def test_the_accepted_clearance_carries_the_decision_on_to_the_exact_minimum(pillar, J2, J3):
    """accepted_clearance screens the samples once: a path the decision refuses gets the decision itself, a path
    it accepts the exact minimum path_clearance gives (the full mesh check at every sample, independently)."""
    from armtwin.cell.collision import accepted_clearance, compute_all_distances, resample

    model, data = pillar
    path = np.radians([[-40, J2, J3, 0, -60, 0], [40, J2, J3, 0, -60, 0]])
    spacing = 0.05
    decided = path_clearance(model, data, path, spacing=spacing, exact_minimum=False)
    exact = path_clearance(model, data, path, spacing=spacing)
    c = accepted_clearance(model, data, path, spacing=spacing)
    if not decided.keeps(model.clearance):
        assert c == decided
        return
    kept, _ = resample(model, path, spacing)
    d = np.array([compute_all_distances(model, data, q).distance_m for q in kept])
    assert c.minimum_proven and c.keeps(model.clearance)
    assert (c.min_clearance_m, c.pair, c.index, c.bound_m) == (exact.min_clearance_m, exact.pair, exact.index,
                                                                exact.bound_m)
    assert c.min_clearance_m == pytest.approx(d.min(), abs=1e-5)  # GJK tolerance
    assert decided.exact_checks <= c.exact_checks <= decided.exact_checks + exact.exact_checks  # no mesh work twice


def test_compiled_cos_sin_matches_libm():
    import numba

    from armtwin.cell.spheres import _cos_sin

    @numba.njit
    def both(q, c, s):
        for i in range(q.shape[0]):
            c[i], s[i] = _cos_sin(q[i])

    q = np.concatenate([np.linspace(-20.0, 20.0, 200_001), np.arange(-16, 17) * np.pi / 4])
    c, s = np.empty_like(q), np.empty_like(q)
    both(q, c, s)
    assert np.max(np.abs(c - np.cos(q))) < 1e-15 and np.max(np.abs(s - np.sin(q))) < 1e-15


def test_advancement_refuses_what_the_samples_refuse(pillar):
    from armtwin.cell.spheres import segment_clear_advancing

    model, data = pillar
    a, b = np.radians([-40, 20, -30, 0, -60, 0]), np.radians([40, 20, -30, 0, -60, 0])
    assert not segment_clear_advancing(model.spheres, a, b, 0.02)  # it passes through the pillar
    far = np.radians([-40, -20, -30, 0, -60, 0]), np.radians([-10, -20, -30, 0, -60, 0])
    assert segment_clear_advancing(model.spheres, *far, 0.02)
    J = far[0] + np.linspace(0, 1, 200)[:, None] * (far[1] - far[0])
    assert min(compute_distances(model, data, row).distance_m for row in J[::20]) > 0.02
