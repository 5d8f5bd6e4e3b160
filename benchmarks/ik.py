"""IK and FK speed: armtwin's batch and single-call paths against py-opw-kinematics on the same poses.

Run: make bench (installs the peer in .venv-bench), or python benchmarks/ik.py [--json] [--poses N].
Each figure is the best of several repeats (the least disturbed by other work on the machine). The first
run compiles armtwin's kernels (cached on disk); taking the best repeat keeps that out of the figures.
Batches of kernels.PARALLEL_MIN_POSES and more run on numba's threads (`threads` in the JSON); the
`*_one_thread` figures time the same calls on one thread (numba.set_num_threads(1)), the cost per core.
`*_before` times the batch kernels of git revision --before (one thread, a fresh reach array each call, as
ik_branches did then) in the same run.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numba
import numpy as np

from common import best_time, print_table

from armtwin import load_robot
from armtwin.conventions import pendant_to_serial, serial_to_pendant
from armtwin.kinematics import faceplate, fk, ik, ik_branches, kernels

ROOT = Path(__file__).resolve().parents[1]
CPU = {}  # name -> the smallest process CPU time (s) of a timed call, all threads together


def best_time_cpu(name: str, fn, repeats: int) -> float:
    """best_time, and the smallest process CPU time of the same calls into CPU[name]. On a shared machine a
    call that takes tens of milliseconds is preempted, which wall time counts and CPU time does not."""
    wall = cpu = np.inf
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        wall, cpu = min(wall, time.perf_counter() - t0), min(cpu, time.process_time() - c0)
    CPU[name] = cpu
    return wall
#: The revision before the batch kernels were split into ranges, run in parallel and streamed.
BEFORE = "eddfb78"


def kernels_before(rev: str):
    """kinematics/kernels.py as of git revision `rev`, loaded as a module of its own (compiled afresh each
    run, outside the timing), or None when git cannot show it."""
    shown = subprocess.run(["git", "show", f"{rev}:src/armtwin/kinematics/kernels.py"], cwd=ROOT,
                           capture_output=True, text=True)
    if shown.returncode != 0:
        return None
    directory = Path(tempfile.gettempdir()) / f"armtwin-kinematics-{rev}"
    directory.mkdir(exist_ok=True)
    path = directory / "kernels_before.py"
    source = shown.stdout.replace("from armtwin.jit import njit\n",
                                  "import numba\nnjit = numba.njit(nogil=True, error_model='numpy')\n")
    if not path.exists() or path.read_text() != source:
        path.write_text(source)
    spec = importlib.util.spec_from_file_location("kernels_before", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def before(model, J, T, args) -> dict:
    """The batch IK and FK of revision --before on the same poses, and the speed-ups against them."""
    old = kernels_before(args.before)
    if old is None:
        return {"before": f"git cannot show {args.before}"}
    const, ref, eye = old.Constants.of(model).array, np.zeros((1, 6)), np.eye(4)
    joints, T_out = np.empty((len(T), 8, 6)), np.empty_like(T)
    batch_s = best_time_cpu("batch_ns_per_pose_before",
                            lambda: old.ik_branches_batch(const, T, ref, joints, np.empty((len(T), 8))), args.repeats)
    fk_s = best_time_cpu("fk_batch_ns_per_pose_before", lambda: old.tcp_poses(const, J, eye, False, False, T_out),
                         args.repeats)
    return {"before": args.before, "batch_ns_per_pose_before": batch_s / len(T) * 1e9,
            "fk_batch_ns_per_pose_before": fk_s / len(T) * 1e9}


def peer_robot(model):
    """py-opw-kinematics with the R-2000iC parameters (ROS-Industrial's OPW yaml), in radians
    (degrees=False: its default also reads the offsets in degrees). Its joints are serial (q3 = J3 + J2)
    and its flange is the FANUC faceplate, so it solves the same poses armtwin does."""
    from py_opw_kinematics import KinematicModel, Robot

    g = model.geometry
    kinematic = KinematicModel(a1=g.a1, a2=-g.a2, b=0.0, c1=0.0, c2=g.c2, c3=g.c3, c4=g.c4,
                               offsets=(0.0, 0.0, -np.pi / 2, 0.0, 0.0, np.pi),
                               flip_axes=(False, False, True, True, True, True))
    return Robot(kinematic, degrees=False)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--json", action="store_true", help="print one JSON line")
    parser.add_argument("--poses", type=int, default=1_000_000)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--before", default=BEFORE, help="git revision of the batch kernels to compare with")
    args = parser.parse_args()
    model = load_robot()
    rng = np.random.default_rng(0)
    J = rng.uniform(model.limits.lower, model.limits.upper, size=(args.poses, 6))
    T = fk(model, J)

    fk_out = np.empty_like(T)
    fk_s = best_time_cpu("fk_batch_ns_per_pose", lambda: faceplate(model, J, out=fk_out), args.repeats)
    fk_alloc_s = best_time(lambda: fk(model, J), args.repeats)
    out = ik_branches(model, T)
    batch_s = best_time_cpu("batch_ns_per_pose", lambda: ik_branches(model, T, out=out), args.repeats)
    threads = numba.get_num_threads()
    numba.set_num_threads(1)
    fk_one_s = best_time_cpu("fk_batch_ns_per_pose_one_thread", lambda: faceplate(model, J, out=fk_out), args.repeats)
    batch_one_s = best_time_cpu("batch_ns_per_pose_one_thread", lambda: ik_branches(model, T, out=out), args.repeats)
    numba.set_num_threads(threads)

    # The same work on 4096 poses, which stay in cache and finish within one scheduler slice: on a machine
    # shared with other work this is the least disturbed figure.
    small, small_T = J[:4096], T[:4096]
    small_T_out, small_out = np.empty_like(small_T), (np.empty((len(small), 8, 6)), np.empty((len(small), 8)))
    fk_cache_s = best_time(lambda: faceplate(model, small, out=small_T_out), 20 * args.repeats)
    batch_cache_s = best_time(lambda: ik_branches(model, small_T, out=small_out), 20 * args.repeats)

    single_poses = T[model.limits.within(J)][:2000]
    single_s = best_time(lambda: [ik_branches(model, t) for t in single_poses], args.repeats) / len(single_poses)
    full_s = best_time(lambda: [ik(model, t) for t in single_poses], args.repeats) / len(single_poses)
    single_joints = J[:2000]
    fk_single_s = best_time(lambda: [fk(model, j) for j in single_joints], args.repeats) / len(single_joints)

    result = {
        "poses": args.poses,
        "batch_ns_per_pose": batch_s / args.poses * 1e9,
        "single_us": single_s * 1e6,
        "single_all_solutions_us": full_s * 1e6,
        "fk_batch_ns_per_pose": fk_s / args.poses * 1e9,
        "fk_batch_allocating_ns_per_pose": fk_alloc_s / args.poses * 1e9,
        "fk_single_us": fk_single_s * 1e6,
        "batch_ns_per_pose_in_cache": batch_cache_s / len(small) * 1e9,
        "fk_batch_ns_per_pose_in_cache": fk_cache_s / len(small) * 1e9,
        "threads": kernels.threads_for(args.poses),
        "threading_layer": numba.threading_layer() if kernels.threads_for(args.poses) > 1 else "serial",
        "batch_ns_per_pose_one_thread": batch_one_s / args.poses * 1e9,
        "fk_batch_ns_per_pose_one_thread": fk_one_s / args.poses * 1e9,
        "streamed": kernels.stream_for(out[0]),
    }
    result.update(before(model, J, T, args))
    # CPU time per pose, all threads together: with `threads` threads, the cost per core is it over `threads`.
    result.update({f"{name}_cpu": seconds / args.poses * 1e9 for name, seconds in CPU.items()})
    if "batch_ns_per_pose_before" in result:
        result["batch_speedup_vs_before"] = result["batch_ns_per_pose_before"] / result["batch_ns_per_pose"]
        result["fk_speedup_vs_before"] = result["fk_batch_ns_per_pose_before"] / result["fk_batch_ns_per_pose"]
    result.update(_peer(model, J, T, out[0], single_poses, args))
    if "peer_batch_ns_per_pose" in result:
        result["batch_speedup_vs_peer"] = result["peer_batch_ns_per_pose"] / result["batch_ns_per_pose"]
        result["single_speedup_vs_peer"] = result["peer_single_us"] / result["single_us"]
        result["fk_speedup_vs_peer"] = result["peer_fk_batch_ns_per_pose"] / result["fk_batch_ns_per_pose"]
        # The whole ik() (turn variants, limits, costs, CONFIG labels) against the peer's bare one-pose solve.
        result["full_ik_speedup_vs_peer_single"] = result["peer_single_us"] / result["single_all_solutions_us"]
    if args.json:
        print(json.dumps(result))
    else:
        print_table("armtwin IK/FK speed against py-opw-kinematics, same poses, same run (best of repeats)", result, 1)
    return 0


def _peer(model, J, T, ours, single_poses, args) -> dict:
    """Time py-opw-kinematics on the same poses: `reach` (all eight raw branches, the same work as
    ik_branches), `batch_inverse` (one continuous solution a pose), `inverse` one pose a call, and
    `batch_forward`. Also check that every branch it finds is one of armtwin's."""
    try:
        robot = peer_robot(model)
        from scipy.spatial.transform import RigidTransform
    except ImportError:
        return {"peer": "py-opw-kinematics not installed (make bench installs it)"}
    poses = RigidTransform.from_matrix(T)
    reach_s = best_time(lambda: robot.reach(poses), max(1, args.repeats // 2))
    n_inv = min(len(T), 100_000)
    inverse_s = best_time(lambda: robot.batch_inverse(RigidTransform.from_matrix(T[:n_inv])), 1)
    singles = [RigidTransform.from_matrix(t) for t in single_poses]
    single_s = best_time(lambda: [robot.inverse(p) for p in singles], args.repeats) / len(singles)
    q = pendant_to_serial(J)
    fk_s = best_time(lambda: robot.batch_forward(q), max(1, args.repeats // 2))
    peer_joints = serial_to_pendant(np.asarray(robot.reach(poses).joints))
    finite = np.isfinite(peer_joints).all(axis=-1)
    diff = np.abs(np.remainder(peer_joints[:, :, None, :] - ours[:, None, :, :] + np.pi, 2 * np.pi) - np.pi)
    matched = diff.max(axis=-1).min(axis=-1) < 1e-8
    # At J5 = 0 and at a stretched elbow: how often the peer returns fewer branches than armtwin.
    g = model.geometry
    rng = np.random.default_rng(1)
    singular = rng.uniform(-np.pi, np.pi, size=(20_000, 6))
    singular[:10_000, 4] = 0.0
    singular[10_000:, 2] = np.pi / 2 - g.elbow_angle - singular[10_000:, 1]
    T_singular = fk(model, singular)
    _, reach = ik_branches(model, T_singular)
    peer_found = np.isfinite(np.asarray(robot.reach(RigidTransform.from_matrix(T_singular)).joints)).all(axis=-1)
    fewer = peer_found.sum(axis=1) < (reach <= 1e-9).sum(axis=1)
    return {"peer": "py-opw-kinematics 1.3 (reach, inverse, batch_forward)",
            "peer_drops_branches_at_j5_zero": float(fewer[:10_000].mean()),
            "peer_drops_branches_at_stretched_elbow": float(fewer[10_000:].mean()),
            "peer_batch_ns_per_pose": reach_s / len(T) * 1e9,
            "peer_batch_inverse_ns_per_pose": inverse_s / n_inv * 1e9,
            "peer_single_us": single_s * 1e6,
            "peer_fk_batch_ns_per_pose": fk_s / len(T) * 1e9,
            "peer_branches_found_by_armtwin": float(matched[finite].mean())}


if __name__ == "__main__":
    sys.exit(main())
