"""Collision checks and clearances on FANUC's meshes (benchmarks/cell_problem.py), against pinocchio in the same
run: computeCollisions (stop at the first hit) and computeDistances on the raw meshes, per configuration, in a
Python loop (how a caller uses them), against armtwin's compiled sphere screen in batch and armtwin's exact
distances (the same minimum, pruned pair by pair with the sphere bounds). The screen is timed on all cores
(numba prange) and on one, in wall time and, on one core, in this thread's CPU time (robust to a loaded machine;
pinocchio's loop is timed the same way for the ratio).

Targets (issue 10): robot-vs-cell checks with the approximate model >= 1,000,000 configurations/s in batch and
>= 14x pinocchio on the meshes; clearances >= 100x faster than computeDistances on the raw meshes.

Run: make bench, or python benchmarks/collision.py [--json] [--n N].
"""

from __future__ import annotations

import argparse
import json
import time

import pinocchio as pin
from cell_problem import problem, random_joints
from common import best_cpu_time, best_time, print_table

from armtwin.cell.collision import compute_distances
from armtwin.cell.spheres import sphere_clearance
from armtwin.conventions import pendant_to_serial


def per_config(fn, J, clock=time.perf_counter) -> float:
    t0 = clock()
    for row in J:
        fn(row)
    return (clock() - t0) / len(J)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--n", type=int, default=200, help="configurations for the per-configuration loops")
    parser.add_argument("--batch", type=int, default=400_000, help="configurations for the batch screen")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    result = {}
    for label, self_collision in (("robot_vs_cell", False), ("with_self", True)):
        robot, _, world = problem(self_collision)
        data = world.create_data()
        J = random_joints(robot, args.n)
        big = random_joints(robot, args.batch, seed=1)
        Q = pendant_to_serial(J)
        sphere_clearance(world.spheres, big[:1000], stop_below=world.clearance)
        pin_collide = per_config(lambda q: pin.computeCollisions(world.pin_model, data.data, world.geom, data.gdata,
                                                                 q, True), Q)
        pin_distance = per_config(lambda q: pin.computeDistances(world.pin_model, data.data, world.geom, data.gdata, q),
                                  Q[: max(10, args.n // 4)])
        screen = best_time(lambda: sphere_clearance(world.spheres, big, stop_below=world.clearance), args.repeats) / len(big)
        sphere_clearance(world.spheres, big[:1000], stop_below=world.clearance, parallel=False)
        one_core = best_time(lambda: sphere_clearance(world.spheres, big, stop_below=world.clearance, parallel=False),
                             args.repeats) / len(big)
        one_core_cpu = best_cpu_time(lambda: sphere_clearance(world.spheres, big, stop_below=world.clearance,
                                                              parallel=False), args.repeats, time.thread_time) / len(big)
        pin_collide_cpu = min(per_config(lambda q: pin.computeCollisions(world.pin_model, data.data, world.geom,
                                                                         data.gdata, q, True), Q, time.thread_time)
                              for _ in range(args.repeats))
        clearance = best_time(lambda: sphere_clearance(world.spheres, big), args.repeats) / len(big)
        exact = per_config(lambda row: compute_distances(world, data, row), J[: max(10, args.n // 4)])
        result.update({
            f"{label}_pairs": len(world.pairs),
            f"{label}_pinocchio_computeCollisions_us": pin_collide * 1e6,
            f"{label}_armtwin_sphere_screen_us": screen * 1e6,
            f"{label}_armtwin_sphere_screen_configs_per_s": 1.0 / screen,
            f"{label}_armtwin_sphere_screen_configs_per_s_one_core": 1.0 / one_core,
            f"{label}_screen_speedup_vs_computeCollisions_one_core": pin_collide / one_core,
            f"{label}_pinocchio_computeCollisions_cpu_us": pin_collide_cpu * 1e6,
            f"{label}_armtwin_sphere_screen_cpu_us_one_core": one_core_cpu * 1e6,
            f"{label}_armtwin_sphere_screen_configs_per_cpu_s": 1.0 / one_core_cpu,
            f"{label}_screen_speedup_vs_computeCollisions_cpu": pin_collide_cpu / one_core_cpu,
            f"{label}_screen_speedup_vs_computeCollisions": pin_collide / screen,
            f"{label}_pinocchio_computeDistances_us": pin_distance * 1e6,
            f"{label}_armtwin_sphere_clearance_us": clearance * 1e6,
            f"{label}_clearance_speedup_vs_computeDistances": pin_distance / clearance,
            f"{label}_armtwin_exact_distances_us": exact * 1e6,
            f"{label}_exact_speedup_vs_computeDistances": pin_distance / exact,
        })
    if args.json:
        print(json.dumps(result))
    else:
        print_table("collision checks on FANUC's meshes: armtwin vs pinocchio (same run)", result)
        print(json.dumps(result))


if __name__ == "__main__":
    main()
