"""Closed-loop simulation speed: armtwin's compiled loop against a plain Python loop calling pinocchio,
MuJoCo on the same arm, and armtwin's own kernel before the plant/law split (from git), all in one run.

Each real-time factor (RTF) is 32 s of the thesis's 3-D path simulated at 1 kHz, divided by the wall time
(`rtf_*`) and by the CPU time of this process (`rtf_*_cpu`: on a shared machine the wall time also counts the
time spent waiting for a core). The floor loops do the same control law with pinocchio calls from Python (rnea
or the workspace law, then aba and semi-implicit Euler), without friction or saturation, which armtwin's loop
also computes; the MuJoCo loop does computed torque with mj_inverse and mj_step (semi-implicit Euler, 1 ms) on
the arm's URDF with the same masses. `*_before` is `simulate` as of git revision --before (the kernel with
integer control kinds), run in this process. Then sweeps: R point-to-point runs with different sensor seeds
and model mismatches in one compiled call (`simulate_batch`), as simulated seconds per wall second per core;
the growth of the wall time with the simulated time (1 … 100 s, log-log slope, benchmarks/growth_simulation.png);
and the per-call cost of armtwin's dynamics API (pendant joints, checked input) against raw pinocchio, for
single calls and per row of a 1000-row batch, in wall time (`*_us`, `*_overhead`) and in CPU time
(`*_us_cpu`, `*_pinocchio_us_cpu`, `*_overhead_cpu`); `tick_us_*_cpu` is the CPU time of one 1 kHz tick.

Run: make bench, or python benchmarks/simulate.py [--json] [--repeats N] [--before REV] [--no-plot].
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

import numpy as np
import pinocchio as pin

from common import best_time, print_table

from armtwin import load_robot
from armtwin.control import ComputedTorque, Workspace, second_order_gains
from armtwin.conventions import serial_rate_map, serial_rate_map_inverse
from armtwin.dynamics import Payload, aba, build_dynamics, coriolis_matrix, crba, gravity, rnea, with_changes
from armtwin.kinematics import fk
from armtwin.simulation import Path3D, PointToPoint, Sensors, Settings, path3d, point_to_point, simulate
from armtwin.simulation.batch import simulate_batch

D = serial_rate_map()
D_INV = serial_rate_map_inverse()
SIMULATED_S = 32.0
ROOT = Path(__file__).resolve().parents[1]
#: The last commit with the kernel that switched on integer control kinds (simulation/kernel.py).
BEFORE = "0366f35"
GROWTH_S = (1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0)
BATCH_RUNS = 16


def best_times(fn, repeats: int) -> tuple[float, float]:
    """Smallest wall and smallest CPU time (s) of `repeats` calls."""
    wall = cpu = np.inf
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        wall, cpu = min(wall, time.perf_counter() - t0), min(cpu, time.process_time() - c0)
    return wall, cpu


def kernel_before(rev: str):
    """simulation/kernel.py as of git revision `rev`, loaded as a module of its own (its control kinds
    written in as the numbers the controller classes had; compiled afresh each run, outside the timing), or
    None when git cannot show it."""
    shown = subprocess.run(["git", "show", f"{rev}:src/armtwin/simulation/kernel.py"], cwd=ROOT,
                           capture_output=True, text=True)
    if shown.returncode != 0:
        return None
    source = shown.stdout.replace("from armtwin.control import ComputedTorque, PDGravity, Workspace, ZeroTorque\n", "")
    source = source.replace("cache=True", "cache=False")  # numba cannot reload a cache of a module loaded by path
    source = source.replace("CONTROL_COMPUTED_TORQUE, CONTROL_WORKSPACE = ComputedTorque.kind, Workspace.kind\n"
                            "CONTROL_PD_GRAVITY, CONTROL_ZERO = PDGravity.kind, ZeroTorque.kind",
                            "CONTROL_COMPUTED_TORQUE, CONTROL_WORKSPACE, CONTROL_PD_GRAVITY, CONTROL_ZERO = 0, 1, 2, 3")
    directory = Path(tempfile.gettempdir()) / f"armtwin-kernel-{rev}"
    directory.mkdir(exist_ok=True)
    path = directory / "kernel_before.py"
    if not path.exists() or path.read_text() != source:
        path.write_text(source)
    spec = importlib.util.spec_from_file_location("kernel_before", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def simulate_before(kernel, plant, law, reference):
    """simulate() as it was at the --before revision: the old kernel's 21 arguments, the old conversions."""
    n = len(reference.t) - 1
    X = np.empty((n + 1, 12))
    X[0, :6], X[0, 6:] = D @ reference.J[0], D @ reference.J_dot[0]
    tau_log = np.empty((n, 6))
    limit = plant.drives.torque_limit
    q_d, v_d, a_d = reference.J @ D.T, reference.J_dot @ D.T, reference.J_ddot @ D.T
    if isinstance(law, ComputedTorque):
        kind, K = 0, np.hstack([D @ np.diag(law.gains.kp) @ D_INV, D @ np.diag(law.gains.kv) @ D_INV])
        feedforward = a_d + q_d @ K[:, :6].T + v_d @ K[:, 6:].T
    else:
        kind, K = 1, np.zeros((6, 12))
        K[0, :6], K[1, :6] = law.gains.kp, law.gains.kv
        feedforward = reference.A + law.gains.kv * reference.V
    kernel.run(kind, kernel.KernelModel.of(law.model), kernel.KernelModel.of(plant), K, np.ascontiguousarray(feedforward),
               np.ascontiguousarray(reference.T[:, :3, 3]), np.ascontiguousarray(reference.T[:, :3, :3]),
               np.ascontiguousarray(q_d), np.zeros((6, 6)), True, X, tau_log, -limit, limit, reference.dt, 1, False,
               np.zeros((n + 1, 12)), 0.0, kernel.Buffers.new(), kernel.Buffers.new())
    J = X[:, :6] @ D_INV.T
    return J, X[:, 6:] @ D_INV.T, tau_log, fk(plant.robot, J, plant.tool)


def mujoco_arm(dyn):
    """The arm as a MuJoCo model (its URDF, with the J6 body carrying the tool and payload as pinocchio's does,
    the armature and gravity of the DynamicsModel, 1 ms semi-implicit Euler), or None without MuJoCo."""
    try:
        import mujoco
    except ImportError:
        return None
    from armtwin.dynamics.model import _joint_frame
    from armtwin.model.chain import serial_chain
    from armtwin.model.urdf import to_urdf

    robot = dyn.robot
    xml = to_urdf(robot, dyn.tool).replace(f'<robot name="{robot.name}">', f'<robot name="{robot.name}"><mujoco>'
                                           '<compiler fusestatic="false" discardvisual="true"/></mujoco>', 1)
    m = mujoco.MjModel.from_xml_string(xml)
    body = m.jnt_bodyid[5]
    C = _joint_frame(serial_chain(robot.geometry)[-1].axis)[1]  # pinocchio's J6 frame in the URDF one
    wrist = dyn.pin.inertias[6]
    m.body_mass[body] = wrist.mass
    m.body_ipos[body] = C @ wrist.lever
    eigenvalues, axes = np.linalg.eigh(C @ wrist.inertia @ C.T)
    if np.linalg.det(axes) < 0:
        axes[:, 0] *= -1.0
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, axes.flatten())
    m.body_inertia[body], m.body_iquat[body] = eigenvalues, quat
    m.dof_armature[:] = dyn.pin.armature
    m.opt.gravity[:] = dyn.pin.gravity.linear
    m.opt.timestep, m.opt.integrator = 0.001, mujoco.mjtIntegrator.mjINT_EULER
    d = mujoco.MjData(m)
    mujoco.mj_setConst(m, d)
    return mujoco, m, d


def mujoco_computed_torque(arm, reference, kp, kv):
    """Computed torque in a plain Python loop over MuJoCo: qacc = a_d − K_v·ė − K_p·e, mj_inverse, mj_step."""
    mujoco, m, d = arm
    q_d, v_d, a_d = reference.J @ D.T, reference.J_dot @ D.T, reference.J_ddot @ D.T
    mujoco.mj_resetData(m, d)
    d.qpos[:], d.qvel[:] = q_d[0], v_d[0]
    for k in range(len(reference.t) - 1):
        q, v = d.qpos.copy(), d.qvel.copy()
        d.qacc[:] = a_d[k] + kp * (q_d[k] - q) + kv * (v_d[k] - v)
        mujoco.mj_inverse(m, d)
        d.qfrc_applied[:] = d.qfrc_inverse
        mujoco.mj_step(m, d)
    return d.qpos.copy()


def batch_throughput(robot, tool, plant, gains, repeats: int, threads: int) -> dict:
    """BATCH_RUNS point-to-point runs, each with its own sensor seed and a model off by payload and inertia."""
    reference = point_to_point(robot, tool, cartesian=False, spec=PointToPoint())
    rng = np.random.default_rng(1)
    laws = [ComputedTorque(with_changes(plant, Payload(float(rng.uniform(0, 20)), plant.payload.com),
                                        inertia_scale=float(rng.uniform(0.8, 1.2)),
                                        friction_scale=float(rng.uniform(0.5, 1.5))), gains)
            for _ in range(BATCH_RUNS)]
    settings = Settings(sensors=Sensors(position_noise=1e-5, velocity_noise=1e-4, resolution=1e-6))
    simulate_batch(plant, laws[:1], reference, settings)  # compiles (or loads) once, outside the timing
    wall, cpu = best_times(lambda: simulate_batch(plant, laws, reference, settings, threads=threads), repeats)
    simulated = BATCH_RUNS * float(reference.t[-1])
    return {"batch_runs": BATCH_RUNS, "batch_threads": threads, "batch_simulated_s": simulated,
            "batch_sim_s_per_wall_s_per_core": simulated / wall / threads,
            "batch_sim_s_per_cpu_s": simulated / cpu}


def growth(robot, tool, plant, gains, repeats: int) -> dict:
    """Wall time of simulate (computed torque, 3-D path) against the simulated time, and the log-log slope."""
    law = ComputedTorque(plant, gains)
    walls = []
    for total in GROWTH_S:
        reference = path3d(robot, tool, Path3D(total=total))
        walls.append(best_time(lambda: simulate(plant, law, reference), repeats))
    slope = float(np.polyfit(np.log(GROWTH_S), np.log(walls), 1)[0])
    return {"simulated_s": list(GROWTH_S), "wall_s": walls, "slope": slope}


def plot_growth(series: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    T, wall = np.array(series["simulated_s"]), np.array(series["wall_s"])
    fig, ax = plt.subplots(figsize=(6, 4.2))
    ax.loglog(T, wall, "o-", label=f"armtwin simulate, computed torque (slope {series['slope']:.2f})")
    ax.loglog(T, T, "--", color="grey", label="real time")
    ax.loglog(T, T / 500.0, ":", color="grey", label="500× real time")
    ax.set_xlabel("simulated time (s), 3-D path at 1 kHz")
    ax.set_ylabel("wall time (s)")
    ax.set_title("How simulation cost grows")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)



def floor_computed_torque(dyn, reference, kp, kv):
    """Computed torque in a plain Python loop over pinocchio (the floor)."""
    model, data_c, data_p = dyn.pin, dyn.create_data(), dyn.create_data()
    q_d, v_d, a_d = reference.J @ D.T, reference.J_dot @ D.T, reference.J_ddot @ D.T
    q, v, dt = q_d[0].copy(), v_d[0].copy(), reference.dt
    for k in range(len(reference.t) - 1):
        a = a_d[k] + kp * (q_d[k] - q) + kv * (v_d[k] - v)
        tau = pin.rnea(model, data_c, q, v, a)
        v = v + dt * pin.aba(model, data_p, q, v, tau)
        q = q + dt * v
    return q


def floor_workspace(dyn, reference, kp, kv):
    """Workspace control (τ = M·J⁻¹(ẍ* − J̇q̇) + h) in a plain Python loop over pinocchio (the floor)."""
    model, data_c, data_p, frame = dyn.pin, dyn.create_data(), dyn.create_data(), dyn.tcp_frame
    q, v, dt = reference.J[0] @ D.T, reference.J_dot[0] @ D.T, reference.dt
    zero = np.zeros(6)
    for k in range(len(reference.t) - 1):
        pin.forwardKinematics(model, data_c, q, v, zero)
        pin.computeJointJacobians(model, data_c)
        pose = pin.updateFramePlacement(model, data_c, frame)
        J = pin.getFrameJacobian(model, data_c, frame, pin.LOCAL_WORLD_ALIGNED)
        dJv = pin.getFrameClassicalAcceleration(model, data_c, frame, pin.LOCAL_WORLD_ALIGNED).vector
        e = np.hstack([pose.translation - reference.T[k, :3, 3], pin.log3(pose.rotation @ reference.T[k, :3, :3].T)])
        x_ddot = reference.A[k] - kv * (J @ v - reference.V[k]) - kp * e - dJv
        tau = pin.rnea(model, data_c, q, v, np.linalg.solve(J, x_ddot))
        v = v + dt * pin.aba(model, data_p, q, v, tau)
        q = q + dt * v
    return q


#: Rounds of the single-call timings, each timing armtwin's 1000 calls and then pinocchio's.
PER_CALL_ROUNDS = 15


def per_call(dyn, repeats: int) -> dict:
    """µs per call of M, C, G, inverse and forward dynamics: armtwin (pendant joints) against raw pinocchio, the
    best of PER_CALL_ROUNDS interleaved rounds each."""
    rng = np.random.default_rng(0)
    n = 1000
    robot = dyn.robot
    J = rng.uniform(robot.limits.lower, robot.limits.upper, (n, 6))
    V, A = rng.uniform(-1, 1, (n, 6)), rng.uniform(-3, 3, (n, 6))
    q, v, a = J @ D.T, V @ D.T, A @ D.T
    model, data = dyn.pin, dyn.create_data()
    tau_q = np.array([pin.rnea(model, data, *row) for row in zip(q, v, a)])
    tau_J = tau_q @ D
    cases = {
        "M": (lambda i: crba(dyn, data, J[i]), lambda i: pin.crba(model, data, q[i]),
              lambda: crba(dyn, data, J)),
        "C": (lambda i: coriolis_matrix(dyn, data, J[i], V[i]), lambda i: pin.computeCoriolisMatrix(model, data, q[i], v[i]),
              lambda: coriolis_matrix(dyn, data, J, V)),
        "G": (lambda i: gravity(dyn, data, J[i]), lambda i: pin.computeGeneralizedGravity(model, data, q[i]),
              lambda: gravity(dyn, data, J)),
        "ID": (lambda i: rnea(dyn, data, J[i], V[i], A[i]), lambda i: pin.rnea(model, data, q[i], v[i], a[i]),
               lambda: rnea(dyn, data, J, V, A)),
        "FD": (lambda i: aba(dyn, data, J[i], V[i], tau_J[i]), lambda i: pin.aba(model, data, q[i], v[i], tau_q[i]),
               lambda: aba(dyn, data, J, V, tau_J)),
    }
    out = {}
    for name, (ours, raw, batch) in cases.items():
        ours_best, raw_best = (np.inf, np.inf), (np.inf, np.inf)
        for _ in range(max(repeats, PER_CALL_ROUNDS)):  # interleaved: a slow spell of the machine hits both
            ours_best = np.minimum(ours_best, best_times(lambda: [ours(i) for i in range(n)], 1))
            raw_best = np.minimum(raw_best, best_times(lambda: [raw(i) for i in range(n)], 1))
        (ours_s, ours_cpu), (raw_s, raw_cpu) = ours_best / n, raw_best / n
        batch_s = best_time(batch, repeats) / n
        out[f"{name}_overhead_cpu"] = ours_cpu / raw_cpu
        out[f"{name}_us_cpu"], out[f"{name}_pinocchio_us_cpu"] = ours_cpu * 1e6, raw_cpu * 1e6
        out[f"{name}_us"] = ours_s * 1e6
        out[f"{name}_batch_us_per_row"] = batch_s * 1e6
        out[f"{name}_pinocchio_us"] = raw_s * 1e6
        out[f"{name}_overhead"] = ours_s / raw_s
        out[f"{name}_batch_overhead"] = batch_s / raw_s
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--json", action="store_true", help="print one JSON line")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--before", default=BEFORE, help="git revision of the kernel to compare with")
    parser.add_argument("--threads", type=int, default=1, help="threads for the batch sweep")
    parser.add_argument("--no-plot", action="store_true", help="do not write benchmarks/growth_simulation.png")
    args = parser.parse_args()
    robot = load_robot()
    tool = robot.tool("gripper")
    plant = build_dynamics(robot, tool)
    gains = second_order_gains(12.0)
    reference = path3d(robot, tool, Path3D(total=SIMULATED_S))
    ct, ws = ComputedTorque(plant, gains), Workspace(plant, gains)
    simulate(plant, ct, reference)  # compiles (or loads) the loops once, outside the timing
    simulate(plant, ws, reference)
    ct_wall, ct_cpu = best_times(lambda: simulate(plant, ct, reference), args.repeats)
    ws_wall, ws_cpu = best_times(lambda: simulate(plant, ws, reference), args.repeats)
    floor_wall, floor_cpu = best_times(lambda: floor_computed_torque(plant, reference, gains.kp, gains.kv),
                                       args.repeats)
    floor_ws_wall, floor_ws_cpu = best_times(lambda: floor_workspace(plant, reference, gains.kp, gains.kv),
                                             args.repeats)
    result = {
        "simulated_s": SIMULATED_S,
        "rate_hz": 1.0 / reference.dt,
        "rtf_computed_torque": SIMULATED_S / ct_wall,
        "rtf_workspace": SIMULATED_S / ws_wall,
        "rtf_floor": SIMULATED_S / floor_wall,
        "rtf_floor_workspace": SIMULATED_S / floor_ws_wall,
    }
    result["speedup_computed_torque"] = result["rtf_computed_torque"] / result["rtf_floor"]
    result["speedup_workspace"] = result["rtf_workspace"] / result["rtf_floor_workspace"]
    result.update(rtf_computed_torque_cpu=SIMULATED_S / ct_cpu, rtf_workspace_cpu=SIMULATED_S / ws_cpu,
                  rtf_floor_cpu=SIMULATED_S / floor_cpu, rtf_floor_workspace_cpu=SIMULATED_S / floor_ws_cpu)
    ticks = len(reference.t) - 1
    result.update(tick_us_computed_torque_cpu=ct_cpu / ticks * 1e6, tick_us_workspace_cpu=ws_cpu / ticks * 1e6)
    kernel = kernel_before(args.before)
    if kernel is not None:
        simulate_before(kernel, plant, ct, reference)
        simulate_before(kernel, plant, ws, reference)
        for name, law in (("computed_torque", ct), ("workspace", ws)):
            wall, cpu = best_times(lambda: simulate_before(kernel, plant, law, reference), args.repeats)
            result[f"rtf_{name}_before"] = SIMULATED_S / wall
            result[f"rtf_{name}_before_cpu"] = SIMULATED_S / cpu
            result[f"speedup_{name}_vs_before"] = result[f"rtf_{name}"] / result[f"rtf_{name}_before"]
            result[f"speedup_{name}_vs_before_cpu"] = result[f"rtf_{name}_cpu"] / result[f"rtf_{name}_before_cpu"]
    arm = mujoco_arm(plant)
    if arm is not None:
        data = plant.create_data()
        q = D @ robot.poses["qn"]
        arm[2].qpos[:], arm[2].qvel[:], arm[2].qacc[:] = q, 0.0, 0.0
        arm[0].mj_inverse(arm[1], arm[2])
        result["mujoco_gravity_max_diff_Nm"] = float(np.abs(arm[2].qfrc_inverse - pin.computeGeneralizedGravity(
            plant.pin, data, q)).max())
        wall, cpu = best_times(lambda: mujoco_computed_torque(arm, reference, gains.kp, gains.kv), args.repeats)
        result["rtf_mujoco"], result["rtf_mujoco_cpu"] = SIMULATED_S / wall, SIMULATED_S / cpu
        result["speedup_computed_torque_vs_mujoco"] = result["rtf_computed_torque"] / result["rtf_mujoco"]
    result.update(batch_throughput(robot, tool, plant, gains, args.repeats, args.threads))
    series = growth(robot, tool, plant, gains, args.repeats)
    result["growth_simulation_slope"] = series["slope"]
    if not args.no_plot:
        plot_growth(series, Path(__file__).with_name("growth_simulation.png"))
    result.update(per_call(plant, args.repeats))
    if args.json:
        print(json.dumps({**result, "growth_simulation": series}))
    else:
        print_table("armtwin simulation and dynamics speed against plain pinocchio, same run (best of repeats)", result)
        print_table("growth: wall time of simulate against simulated time",
                    {f"{T:g} s simulated": f"{w * 1e3:.1f} ms" for T, w in zip(series["simulated_s"], series["wall_s"])})
    return 0


if __name__ == "__main__":
    sys.exit(main())
