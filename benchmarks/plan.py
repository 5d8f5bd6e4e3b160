"""Collision-free planning around a pillar (benchmarks/cell_problem.py): armtwin's RRT-Connect with shortcuts
on its compiled sphere checker against OMPL's RRT-Connect plus its path simplification, with a validity checker
on pinocchio's computeCollisions on FANUC's meshes, in the same run; and armtwin's whole transfer: the path,
its time-optimal timing (TOPP-RA, torque and charge-acceleration limits) and the check along it (the decision:
spheres where they clear, meshes where they cannot), each part timed, with the exact-minimum check of the
same motions as the baseline of the check; and the check the free transfer (cell/free_transfer.py
collision_free_motion) spends on a motion it accepts: the decision, then the exact minimum it reports.

Targets (issue 10): a collision-free, shortcut path faster than OMPL's RRT-Connect plus simplification on the
same problem; the whole transfer within 10 ms.

OMPL lives in the bench environment only (make bench); without it, armtwin is reported alone.
Run: make bench, or python benchmarks/plan.py [--json] [--seeds N].
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
import pinocchio as pin
from cell_problem import CLEARANCE_M, GOAL_DEG, START_DEG, problem
from common import best_cpu_time, print_table

from armtwin.cell.collision import path_clearance
from armtwin.cell.free_transfer import collision_free_motion
from armtwin.cell.planner import PlannerSettings, rrt_connect
from armtwin.conventions import deg_to_rad, pendant_to_serial
from armtwin.dynamics import Payload, build_dynamics
from armtwin.trajectory.topp import MotionBounds, time_optimal


def armtwin_plan(world, start, goal, seed):
    t0 = time.perf_counter()
    path = rrt_connect(world, start, goal, PlannerSettings(margin_m=CLEARANCE_M, seed=seed))
    return time.perf_counter() - t0, path


def armtwin_transfer(world, dyn, start, goal, seed):
    """Path, timing, check (the decision the free transfer uses: collision.path_clearance with
    exact_minimum=False): the time of the whole and of each part (s), the timed motion and the check."""
    data = world.create_data()
    t0 = time.perf_counter()
    path = rrt_connect(world, start, goal, PlannerSettings(margin_m=CLEARANCE_M, seed=seed))
    t1 = time.perf_counter()
    traj = time_optimal(dyn, path.J, MotionBounds(payload_accel=5.0))
    t2 = time.perf_counter()
    check = path_clearance(world, data, traj.J, t=traj.t, exact_minimum=False)
    t3 = time.perf_counter()
    return t3 - t0, t1 - t0, t2 - t1, t3 - t2, traj, check


def exact_minimum_check(world, traj):
    """The same motion's check with the exact minimum over the samples (the previous check): time (s), result."""
    data = world.create_data()
    t0 = time.perf_counter()
    check = path_clearance(world, data, traj.J, t=traj.t)
    return time.perf_counter() - t0, check


def accepted_check(world, traj):
    """collision_free_motion on a motion that keeps the clearance (its timing handed back as is): the decision
    and the exact minimum of the accepted motion, screened once; its clearance."""
    return collision_free_motion(world, traj.J, (0, len(traj.J) - 1), lambda _: traj).clearance


def decision_then_exact(world, traj):
    """The baseline of accepted_check: the decision, then the exact minimum of the same motion from scratch."""
    data = world.create_data()
    path_clearance(world, data, traj.J, t=traj.t, exact_minimum=False)
    return path_clearance(world, data, traj.J, t=traj.t)


def ompl_plan(world, start, goal, seed):
    """OMPL RRT-Connect + simplifySolution with pinocchio computeCollisions as the validity checker."""
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    ou.setLogLevel(ou.LOG_NONE)
    ou.RNG.setSeed(seed + 1)
    data = world.create_data()
    robot = world.robot
    space = ob.RealVectorStateSpace(6)
    bounds = ob.RealVectorBounds(6)
    for i in range(6):
        lo, hi = robot.limits.lower[i], robot.limits.upper[i]
        if i in (3, 5):
            lo, hi = max(lo, min(start[i], goal[i]) - np.pi), min(hi, max(start[i], goal[i]) + np.pi)
        bounds.setLow(i, float(lo))
        bounds.setHigh(i, float(hi))
    space.setBounds(bounds)
    setup = og.SimpleSetup(space)

    def valid(state):
        J = np.array([state[i] for i in range(6)])
        return not pin.computeCollisions(world.pin_model, data.data, world.geom, data.gdata, pendant_to_serial(J), True)

    setup.setStateValidityChecker(valid)
    setup.getSpaceInformation().setStateValidityCheckingResolution(0.005)
    s, g = space.allocState(), space.allocState()
    for i in range(6):
        s[i], g[i] = float(start[i]), float(goal[i])
    setup.setStartAndGoalStates(s, g)
    setup.setPlanner(og.RRTConnect(setup.getSpaceInformation()))
    t0 = time.perf_counter()
    solved = setup.solve(5.0)
    t1 = time.perf_counter()
    setup.simplifySolution()
    t2 = time.perf_counter()
    return bool(solved), t1 - t0, t2 - t0, setup.getSolutionPath().getStateCount()


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--seeds", type=int, default=5)
    args = parser.parse_args()
    robot, tool, world = problem()
    start, goal = deg_to_rad(np.array(START_DEG)), deg_to_rad(np.array(GOAL_DEG))
    dyn = build_dynamics(robot, tool, Payload.at_tcp(5.0, tool))
    armtwin_plan(world, start, goal, 0)  # compile
    plans = [armtwin_plan(world, start, goal, seed) for seed in range(args.seeds)]
    armtwin_transfer(world, dyn, start, goal, 0)  # compile the check and the timing
    transfers = [armtwin_transfer(world, dyn, start, goal, seed) for seed in range(args.seeds)]
    exact = [exact_minimum_check(world, t[4]) for t in transfers]
    kept = [(t, e) for t, e in zip(transfers, exact) if t[5].keeps(CLEARANCE_M)]
    accepted = [accepted_check(world, t[4]) for t, _ in kept]
    # CPU time, best of 3, the two ways motion by motion (on a shared machine the wall time of a single run of
    # these checks can double)
    paired = [(best_cpu_time(lambda: accepted_check(world, t[4]), 3),
               best_cpu_time(lambda: decision_then_exact(world, t[4]), 3)) for t, _ in kept]
    accepted_s, baseline_s = [a for a, _ in paired], [b for _, b in paired]
    result = {
        "armtwin_plan_ms": float(np.median([p[0] for p in plans])) * 1e3,
        "armtwin_direct": bool(plans[0][1].direct),
        "armtwin_samples": int(np.median([p[1].samples for p in plans])),
        "armtwin_transfer_ms": float(np.median([t[0] for t in transfers])) * 1e3,
        "armtwin_transfer_path_ms": float(np.median([t[1] for t in transfers])) * 1e3,
        "armtwin_transfer_timing_ms": float(np.median([t[2] for t in transfers])) * 1e3,
        "armtwin_transfer_check_ms": float(np.median([t[3] for t in transfers])) * 1e3,
        "armtwin_transfer_path_and_check_ms": float(np.median([t[1] + t[3] for t in transfers])) * 1e3,
        "armtwin_transfer_duration_s": float(np.median([t[4].duration for t in transfers])),
        "armtwin_transfer_min_clearance_mm": float(min(t[5].min_clearance_m for t in transfers)) * 1e3,
        "armtwin_transfer_min_clearance_proven": all(t[5].minimum_proven for t in transfers),
        "armtwin_transfer_bound_mm": float(min(t[5].bound_m for t in transfers)) * 1e3,
        "armtwin_transfer_check_exact_samples": int(np.median([t[5].exact_checks for t in transfers])),
        "armtwin_transfer_keeps_clearance": all(t[5].keeps(CLEARANCE_M) for t in transfers),
        "exact_minimum_check_ms": float(np.median([e[0] for e in exact])) * 1e3,
        "exact_minimum_check_exact_samples": int(np.median([e[1].exact_checks for e in exact])),
        "exact_minimum_min_clearance_mm": float(min(e[1].min_clearance_m for e in exact)) * 1e3,
        "exact_minimum_keeps_clearance": all(e[1].keeps(CLEARANCE_M) for e in exact),
        "check_speedup_vs_exact_minimum": float(np.median([e[0] for e in exact]) / np.median([t[3] for t in transfers])),
        "accepted_motions": len(accepted),
        "accepted_check_cpu_ms": float(np.median(accepted_s)) * 1e3,
        "decision_then_exact_cpu_ms": float(np.median(baseline_s)) * 1e3,
        "accepted_check_speedup_vs_decision_then_exact": float(np.median(baseline_s) / np.median(accepted_s)),
        "accepted_min_clearance_mm": float(min(a.min_clearance_m for a in accepted)) * 1e3,
        "accepted_same_minimum_and_pair_as_exact": all((a.min_clearance_m, a.pair) == (e[1].min_clearance_m, e[1].pair)
                                                       for a, (_, e) in zip(accepted, kept)),
    }
    try:
        import ompl  # noqa: F401
    except ImportError:
        result["ompl"] = "not installed: armtwin alone"
    else:
        runs = [ompl_plan(world, start, goal, seed) for seed in range(args.seeds)]
        result.update({
            "ompl_solved": all(r[0] for r in runs),
            "ompl_rrtconnect_ms": float(np.median([r[1] for r in runs])) * 1e3,
            "ompl_rrtconnect_simplified_ms": float(np.median([r[2] for r in runs])) * 1e3,
            "plan_speedup_vs_ompl_simplified": float(np.median([r[2] for r in runs]) / np.median([p[0] for p in plans])),
        })
    if args.json:
        print(json.dumps(result))
    else:
        print_table("planning around a pillar: armtwin vs OMPL (same run)", result)
        print(json.dumps(result))


if __name__ == "__main__":
    main()
