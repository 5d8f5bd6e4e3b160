"""How cost grows with problem size: batch IK and FK against py-opw-kinematics for 1 … 10⁶ poses, and TOPP-RA with
torque and charge limits against toppra alone (joint limits, the same grid) for 2 … 100 waypoints. Each series
is drawn log-log with its slope, fitted over the larger half of the sizes (where per-call overhead no longer
dominates), into benchmarks/growth_kinematics.png and benchmarks/growth_topp.png.

Run: make bench, or python benchmarks/growth.py [--json] [--max-poses N]. The peer is timed up to 10⁵ poses
(it allocates a Python object a pose; beyond that one point takes minutes).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from common import best_cpu_time, best_time, print_table

from armtwin import load_robot
from armtwin.dynamics import Payload, build_dynamics
from armtwin.kinematics import faceplate, fk, ik_branches, kernels
from armtwin.trajectory import MotionBounds, time_optimal

HERE = Path(__file__).resolve().parent
PEER_MAX_POSES = 100_000


def slope(sizes, seconds) -> float:
    """d log t / d log n over the larger half of the sizes (least squares)."""
    n, t = np.log(np.asarray(sizes, float)), np.log(np.asarray(seconds, float))
    half = len(n) // 2
    return float(np.polyfit(n[half:], t[half:], 1)[0])


def kinematics_series(model, max_poses: int, repeats: int) -> dict:
    """Seconds per call of batch IK (all eight branches) and FK, ours and the peer's, against the pose count, and
    the numba threads ours ran on at each count."""
    sizes = [10 ** k for k in range(int(np.log10(max_poses)) + 1)]
    rng = np.random.default_rng(0)
    J = rng.uniform(model.limits.lower, model.limits.upper, size=(sizes[-1], 6))
    T = fk(model, J)
    series = {"poses": sizes, "threads": [kernels.threads_for(n) for n in sizes], "ik": [], "fk": [], "peer_ik": [],
              "peer_fk": []}
    try:
        from ik import peer_robot
        from scipy.spatial.transform import RigidTransform

        robot = peer_robot(model)
    except ImportError:
        robot = None
    from armtwin.conventions import pendant_to_serial

    for n in sizes:
        reps = repeats if n < 100_000 else max(2, repeats // 2)  # >= 2: the best excludes first-touch faults
        out, T_out = (np.empty((n, 8, 6)), np.empty((n, 8))), np.empty((n, 4, 4))
        series["ik"].append(best_time(lambda: ik_branches(model, T[:n], out=out), reps))
        series["fk"].append(best_time(lambda: faceplate(model, J[:n], out=T_out), reps))
        if robot is not None and n <= PEER_MAX_POSES:
            poses, q = RigidTransform.from_matrix(T[:n]), pendant_to_serial(J[:n])
            series["peer_ik"].append(best_time(lambda: robot.reach(poses), max(2, reps // 2)))
            series["peer_fk"].append(best_time(lambda: robot.batch_forward(q), max(2, reps // 2)))
    return series


def waypoints_along(robot, count: int) -> np.ndarray:
    """`count` waypoints on one smooth joint path (three quarters of a sine period) from the robot's qn pose."""
    s = np.linspace(0.0, 0.75, count)[:, None]
    phase = np.arange(6) * 0.7
    return robot.poses["qn"] + 0.3 * np.sin(2.0 * np.pi * s + phase) - 0.3 * np.sin(phase)


def grid_of(waypoints: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The path parameter at the waypoints, and the grid time_optimal builds by default on it: 200 uniform
    intervals, and with more than 10 waypoints every knot and the midpoints between them."""
    knots = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(waypoints, axis=0), axis=1))])
    grid = np.linspace(0.0, knots[-1], 201)
    if len(waypoints) > 10:
        grid = np.unique(np.concatenate([grid, knots, 0.5 * (knots[1:] + knots[:-1])]))
    return knots, grid


def toppra_alone(robot, waypoints):
    """toppra with the same spline and grid and joint speed and acceleration limits only."""
    import toppra
    import toppra.algorithm
    import toppra.constraint

    knots, grid = grid_of(waypoints)
    path = toppra.SplineInterpolator(knots, waypoints)
    v, a = robot.limits.speed, robot.drives.acceleration
    constraints = [toppra.constraint.JointVelocityConstraint(np.stack([-v, v], axis=1)),
                   toppra.constraint.JointAccelerationConstraint(np.stack([-a, a], axis=1))]
    return toppra.algorithm.TOPPRA(constraints, path, gridpoints=grid).compute_parameterization(0.0, 0.0)


def topp_series(robot, repeats: int) -> dict:
    """CPU seconds per TOPP-RA solve, ours (the whole time_optimal call, torque and charge limits) and toppra
    alone, against the waypoints."""
    tool = robot.tool("gripper")
    dyn = build_dynamics(robot, tool, Payload(5.0, tool.T_faceplate_tcp[:3, 3]))
    limits = MotionBounds(payload_accel=5.0)
    sizes = [2, 5, 10, 20, 50, 100]
    series = {"waypoints": sizes, "topp": [], "toppra_alone": [], "grid_points": []}
    for k in sizes:
        waypoints = waypoints_along(robot, k)
        series["topp"].append(best_cpu_time(lambda: time_optimal(dyn, waypoints, limits), repeats))
        series["toppra_alone"].append(best_cpu_time(lambda: toppra_alone(robot, waypoints), repeats))
        series["grid_points"].append(len(grid_of(waypoints)[1]))
    return series


def plot(path: Path, title: str, xlabel: str, sizes, lines: dict, ylabel: str = "time per call (s)") -> None:
    """Log-log lines (label → seconds), the slope of each in its label."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5))
    for label, (xs, ys, style) in lines.items():
        if len(ys):
            ax.loglog(xs[:len(ys)], ys, style, label=f"{label} (slope {slope(xs[:len(ys)], ys):.2f})")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--json", action="store_true", help="print one JSON line")
    parser.add_argument("--max-poses", type=int, default=1_000_000)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    robot = load_robot()
    kin = kinematics_series(robot, args.max_poses, args.repeats)
    topp = topp_series(robot, max(1, args.repeats // 2))
    n = kin["poses"]
    plot(HERE / "growth_kinematics.png", "Batch kinematics: time against poses (same run)", "poses per call", n,
         {"armtwin IK, 8 branches": (n, kin["ik"], "o-"), "py-opw-kinematics reach": (n, kin["peer_ik"], "o--"),
          "armtwin FK": (n, kin["fk"], "s-"), "py-opw-kinematics batch_forward": (n, kin["peer_fk"], "s--")})
    w = topp["waypoints"]
    plot(HERE / "growth_topp.png", "TOPP-RA: time against waypoints (same grid, same run)", "waypoints", w,
         {"armtwin, torque + charge limits": (w, topp["topp"], "o-"),
          "toppra alone, joint limits": (w, topp["toppra_alone"], "o--")}, "CPU time per call (s)")
    result = {"ik_slope": slope(n, kin["ik"]), "fk_slope": slope(n, kin["fk"]),
              "topp_slope": slope(w, topp["topp"]), "toppra_alone_slope": slope(w, topp["toppra_alone"]),
              "ik_ns_per_pose_at_max": kin["ik"][-1] / n[-1] * 1e9, "fk_ns_per_pose_at_max": kin["fk"][-1] / n[-1] * 1e9,
              "topp_over_toppra_alone_at_100": topp["topp"][-1] / topp["toppra_alone"][-1]}
    if kin["peer_ik"]:
        result["peer_ik_slope"] = slope(n[:len(kin["peer_ik"])], kin["peer_ik"])
        result["peer_fk_slope"] = slope(n[:len(kin["peer_fk"])], kin["peer_fk"])
    result["series"] = {"kinematics": kin, "topp": topp}
    if args.json:
        print(json.dumps(result))
    else:
        print_table("How cost grows (log-log slopes; PNGs in benchmarks/)",
                    {k: v for k, v in result.items() if k != "series"}, 3)
    return 0


if __name__ == "__main__":
    sys.exit(main())
