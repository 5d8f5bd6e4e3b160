"""Planning speed: a 9-waypoint TOPP-RA problem with joint, torque and charge-acceleration limits (armtwin's
compiled TOPP-RA, the whole time_optimal call), against toppra alone on the same path and grid with joint
limits only; the TOPP-RA solve alone, compiled and by toppra with armtwin's constraints (the former path, the
same rows from pinocchio); the thesis cell's transfer (dense waypoints, TCP speed limit) the same way; and a
ruckig jerk-limited point-to-point move, against armtwin's synchronised trapezoid (FANUC J) on the same joints.

The headline pair is also timed on the CPU time of this process (`*_cpu_ms`): on a shared machine the wall
time also counts the time other jobs hold the cores, and a call of a few ms is interrupted more often the longer
it runs.

Run: make bench, or python benchmarks/trajectory.py [--json] [--repeats N].
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np
import toppra
import toppra.algorithm
import toppra.constraint
from ruckig import InputParameter, Ruckig, Trajectory as RuckigTrajectory

from common import best_cpu_time, best_time, print_table

from armtwin import load_robot
from armtwin.cell import load_cell
from armtwin.dynamics import Payload, build_dynamics
from armtwin.dynamics.compiled import Buffers, CompiledModel
from armtwin.trajectory import MotionBounds, synchronized_profile, time_optimal
from armtwin.trajectory.topp import optimal_law, path_bounds, path_grid, spline_path
from armtwin.trajectory.topp_reference import toppra_law
from armtwin.trajectory.transfer import transfer_waypoints


def toppra_alone(robot, waypoints):
    """The bare toppra call: the same spline and grid as time_optimal (200 intervals; with more than 10
    waypoints also the knots and their midpoints), joint speed and acceleration limits."""
    path, knots = spline_path(waypoints)
    path = toppra.SplineInterpolator(knots, waypoints)
    v, a = robot.limits.speed, robot.drives.acceleration
    constraints = [toppra.constraint.JointVelocityConstraint(np.stack([-v, v], axis=1)),
                   toppra.constraint.JointAccelerationConstraint(np.stack([-a, a], axis=1))]
    solver = toppra.algorithm.TOPPRA(constraints, path, gridpoints=path_grid(knots))
    return solver.compute_parameterization(0.0, 0.0)


def solvers(dyn, waypoints, limits):
    """The TOPP-RA solve alone on time_optimal's grid: compiled, and by toppra with the same constraints."""
    path, knots = spline_path(waypoints)
    grid, bounds = path_grid(knots), path_bounds(dyn, limits)
    return (lambda: optimal_law(CompiledModel.of(dyn), Buffers.new(), path, grid, bounds),
            lambda: toppra_law(dyn, knots, waypoints, grid, bounds))


def cell_transfer(robot):
    """The thesis cell's transfer waypoints, its charge on the gripper and its limits (cell/transfer.py)."""
    cell = load_cell()
    tool, spec = robot.tool(cell.tool), cell.transfer
    waypoints = transfer_waypoints(robot, tool, cell.pose(spec.pick), cell.pose(spec.place), cell.config,
                                   cell.pose(spec.retreat), [cell.pose(v) for v in spec.vias], cell.pose(spec.approach))
    dyn = build_dynamics(robot, tool, Payload.at_tcp(cell.charge_kg, tool))
    return dyn, waypoints, MotionBounds(payload_accel=cell.charge_accel_limit, tcp_speed=robot.tcp_speed)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--json", action="store_true", help="print one JSON line")
    parser.add_argument("--repeats", type=int, default=10)
    args = parser.parse_args()
    robot = load_robot()
    tool = robot.tool("gripper")
    dyn = build_dynamics(robot, tool, Payload(5.0, tool.T_faceplate_tcp[:3, 3]))
    rng = np.random.default_rng(0)
    waypoints = np.array([robot.poses["qn"] + rng.uniform(-0.25, 0.25, 6) * i / 8 for i in range(9)])
    limits = MotionBounds(payload_accel=5.0)
    time_optimal(dyn, waypoints, limits)

    start, goal = robot.poses["qz"], np.radians([30.0, -20.0, 10.0, 0.0, 45.0, 0.0])
    otg, plan = Ruckig(6), RuckigTrajectory(6)
    inp = InputParameter(6)
    inp.current_position, inp.target_position = start.tolist(), goal.tolist()
    inp.max_velocity = robot.limits.speed.tolist()
    inp.max_acceleration = robot.drives.acceleration.tolist()
    inp.max_jerk = (robot.drives.acceleration / 0.1).tolist()
    calls = 10_000
    result = {
        "topp_9_waypoints_torque_payload_ms": best_time(lambda: time_optimal(dyn, waypoints, limits), args.repeats) * 1e3,
        "topp_9_waypoints_torque_only_ms": best_time(lambda: time_optimal(dyn, waypoints), args.repeats) * 1e3,
        "toppra_alone_joint_limits_ms": best_time(lambda: toppra_alone(robot, waypoints), args.repeats) * 1e3,
        "ruckig_point_to_point_us": best_time(lambda: [otg.calculate(inp, plan) for _ in range(calls)],
                                              args.repeats) / calls * 1e6,
        "fanuc_j_profile_us": best_time(lambda: [synchronized_profile(robot, start, goal, 80.0) for _ in range(calls)],
                                        args.repeats) / calls * 1e6,
    }
    result["topp_overhead_vs_toppra_alone"] = (result["topp_9_waypoints_torque_payload_ms"]
                                               / result["toppra_alone_joint_limits_ms"])
    result["topp_9_waypoints_torque_payload_cpu_ms"] = best_cpu_time(lambda: time_optimal(dyn, waypoints, limits),
                                                                     args.repeats) * 1e3
    result["toppra_alone_joint_limits_cpu_ms"] = best_cpu_time(lambda: toppra_alone(robot, waypoints),
                                                               args.repeats) * 1e3
    result["topp_overhead_vs_toppra_alone_cpu"] = (result["topp_9_waypoints_torque_payload_cpu_ms"]
                                                   / result["toppra_alone_joint_limits_cpu_ms"])
    compiled, by_toppra = solvers(dyn, waypoints, limits)
    result["topp_solve_compiled_torque_payload_ms"] = best_time(compiled, args.repeats) * 1e3
    result["topp_solve_toppra_torque_payload_ms"] = best_time(by_toppra, args.repeats) * 1e3
    result["topp_solve_compiled_vs_toppra"] = (result["topp_solve_compiled_torque_payload_ms"]
                                               / result["topp_solve_toppra_torque_payload_ms"])
    cell_dyn, cell_waypoints, cell_limits = cell_transfer(robot)
    result["cell_transfer_waypoints"] = len(cell_waypoints)
    result["topp_cell_transfer_ms"] = best_time(lambda: time_optimal(cell_dyn, cell_waypoints, cell_limits),
                                                args.repeats) * 1e3
    result["toppra_alone_cell_transfer_ms"] = best_time(lambda: toppra_alone(robot, cell_waypoints), args.repeats) * 1e3
    result["topp_cell_transfer_vs_toppra_alone"] = (result["topp_cell_transfer_ms"]
                                                    / result["toppra_alone_cell_transfer_ms"])
    if args.json:
        print(json.dumps(result))
    else:
        print_table("armtwin planning speed against toppra alone and ruckig, same run (best of repeats)", result, 3)
    return 0


if __name__ == "__main__":
    sys.exit(main())
