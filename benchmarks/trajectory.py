"""Planning speed: a 9-waypoint TOPP-RA problem with joint, torque and charge-acceleration limits, against
toppra alone on the same path with joint limits only; and a ruckig jerk-limited point-to-point move, against
armtwin's synchronised trapezoid (FANUC J) on the same joints.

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

from common import best_time, print_table

from armtwin import load_robot
from armtwin.dynamics import Payload, build_dynamics
from armtwin.trajectory import Limits, synchronized_profile, time_optimal



def toppra_alone(robot, waypoints):
    """The bare toppra call: the same spline, joint speed and acceleration limits, 200 grid intervals."""
    ss = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(waypoints, axis=0), axis=1))])
    path = toppra.SplineInterpolator(ss, waypoints)
    v, a = robot.limits.speed, robot.drives.acceleration
    constraints = [toppra.constraint.JointVelocityConstraint(np.stack([-v, v], axis=1)),
                   toppra.constraint.JointAccelerationConstraint(np.stack([-a, a], axis=1))]
    solver = toppra.algorithm.TOPPRA(constraints, path, gridpoints=np.linspace(0, path.duration, 201))
    return solver.compute_parameterization(0.0, 0.0)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--json", action="store_true", help="print one JSON line")
    parser.add_argument("--repeats", type=int, default=10)
    args = parser.parse_args()
    robot = load_robot()
    tool = robot.tool("gripper")
    dyn = build_dynamics(robot, tool, Payload(5.0, tool.T_flange_tcp[:3, 3]))
    rng = np.random.default_rng(0)
    waypoints = np.array([robot.poses["qn"] + rng.uniform(-0.25, 0.25, 6) * i / 8 for i in range(9)])
    limits = Limits(payload_accel=5.0)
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
    if args.json:
        print(json.dumps(result))
    else:
        print_table("armtwin planning speed against toppra alone and ruckig, same run (best of repeats)", result, 3)
    return 0


if __name__ == "__main__":
    sys.exit(main())
