"""Closed-loop simulation speed: armtwin's compiled loop against a plain Python loop calling pinocchio.

Each real-time factor (RTF) is 32 s of the thesis's 3-D path simulated at 1 kHz, divided by the wall time.
The floor loops do the same control law with pinocchio calls from Python (rnea or the workspace law, then
aba and semi-implicit Euler), without friction or saturation, which armtwin's loop also computes. Then the
per-call cost of armtwin's dynamics API (pendant joints, checked input) against raw pinocchio, for single
calls and per row of a 1000-row batch.

Run: make bench, or python benchmarks/simulate.py [--json] [--repeats N].
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np
import pinocchio as pin

from common import best_time, print_table

from armtwin import load_robot
from armtwin.control import ComputedTorque, Workspace, second_order_gains
from armtwin.conventions import serial_rate_map
from armtwin.dynamics import aba, build_dynamics, coriolis_matrix, crba, gravity, rnea
from armtwin.simulation import Path3D, path3d, simulate

D = serial_rate_map()
SIMULATED_S = 32.0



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


def per_call(dyn, repeats: int) -> dict:
    """µs per call of M, C, G, inverse and forward dynamics: armtwin (pendant joints) against raw pinocchio."""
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
        ours_s = best_time(lambda: [ours(i) for i in range(n)], repeats) / n
        raw_s = best_time(lambda: [raw(i) for i in range(n)], repeats) / n
        batch_s = best_time(batch, repeats) / n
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
    args = parser.parse_args()
    robot = load_robot()
    tool = robot.tool("gripper")
    plant = build_dynamics(robot, tool)
    gains = second_order_gains(12.0)
    reference = path3d(robot, tool, Path3D(total=SIMULATED_S))
    ct, ws = ComputedTorque(plant, gains), Workspace(plant, gains)
    simulate(plant, ct, reference)  # compiles (or loads) the loop once, outside the timing
    result = {
        "simulated_s": SIMULATED_S,
        "rate_hz": 1.0 / reference.dt,
        "rtf_computed_torque": SIMULATED_S / best_time(lambda: simulate(plant, ct, reference), args.repeats),
        "rtf_workspace": SIMULATED_S / best_time(lambda: simulate(plant, ws, reference), args.repeats),
        "rtf_floor": SIMULATED_S / best_time(lambda: floor_computed_torque(plant, reference, gains.kp, gains.kv),
                                             args.repeats),
        "rtf_floor_workspace": SIMULATED_S / best_time(lambda: floor_workspace(plant, reference, gains.kp, gains.kv),
                                                       args.repeats),
    }
    result["speedup_computed_torque"] = result["rtf_computed_torque"] / result["rtf_floor"]
    result["speedup_workspace"] = result["rtf_workspace"] / result["rtf_floor_workspace"]
    result.update(per_call(plant, args.repeats))
    if args.json:
        print(json.dumps(result))
    else:
        print_table("armtwin simulation and dynamics speed against plain pinocchio, same run (best of repeats)", result)
    return 0


if __name__ == "__main__":
    sys.exit(main())
