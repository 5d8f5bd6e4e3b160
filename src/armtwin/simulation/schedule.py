"""A closed-loop run whose plant and control law change at given times: a PAYLOAD[n] schedule selected by a
program changes the load the arm carries and the model the controller compensates with.

The run is `simulate` piece by piece: each piece starts from the state the previous one ended in, on its own
plant and law; the logs are joined into one. A law's error integral and its sensor noise start again at each
change.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from armtwin.control.law import ControlLaw
from armtwin.dynamics.model import DynamicsModel
from armtwin.errors import InputError
from armtwin.simulation.reference import Reference
from armtwin.simulation.simulator import Log, Settings, simulate


@dataclass(frozen=True)
class PlantChange:
    """From t_s on, the arm is `plant` and the control law `law` (which holds its own model)."""

    t_s: float
    plant: DynamicsModel
    law: ControlLaw


def _piece(reference: Reference, a: int, b: int) -> Reference:
    """Samples a..b (inclusive) of a reference."""
    return Reference(*(getattr(reference, name)[a:b + 1] for name in ("t", "J", "J_dot", "J_ddot", "T", "V", "A")))


def simulate_changes(changes: Sequence[PlantChange], reference: Reference, settings: Settings = Settings()) -> Log:
    """Run `reference` closed loop; change k holds from the first tick at or after its t_s (the first change
    must be at t = 0) until the next one. One log over the whole reference."""
    if not changes or changes[0].t_s != 0.0:
        raise InputError("the first plant change must be at t = 0 s (the plant the run starts with)")
    if any(b.t_s < a.t_s for a, b in zip(changes, changes[1:])):
        raise InputError("plant changes must be in time order")
    n = len(reference.t) - 1
    ticks = [min(n, int(np.ceil(c.t_s / reference.dt - 1e-9))) for c in changes]
    pieces = [(k, ticks[i + 1] if i + 1 < len(changes) else n, c) for i, (k, c) in enumerate(zip(ticks, changes))]
    logs: list[Log] = []
    J0, J_dot0 = reference.J[0], reference.J_dot[0]
    for a, b, change in pieces:
        if b <= a:
            continue  # changed again before a tick passed, or at the end
        change.law.reset()
        log = simulate(change.plant, change.law, _piece(reference, a, b), settings, J0, J_dot0)
        J0, J_dot0 = log.J[-1], log.J_dot[-1]
        logs.append(log)
    first = logs[0]
    return Log(t=reference.t, J=np.concatenate([first.J] + [g.J[1:] for g in logs[1:]]),
               J_dot=np.concatenate([first.J_dot] + [g.J_dot[1:] for g in logs[1:]]),
               tau=np.concatenate([g.tau for g in logs]), tau_limit=first.tau_limit,
               T=np.concatenate([first.T] + [g.T[1:] for g in logs[1:]]), T_desired=reference.T, reference=reference)
