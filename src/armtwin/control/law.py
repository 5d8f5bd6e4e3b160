"""What every control law shares: the compiled `tick` each law registers for its parameter type, and the
one-instant `torque(state, sample)` built on it.

A law is a class holding its own model and gains. `law(reference)` turns a reference into the law's
parameters, a NamedTuple of arrays indexed by the tick k (one per law, so that the compiled loop is
specialised per law by type, never by a tag). Its compiled tick,

    tick(law, arm, b, k, x, integral, dt, tau)

reads the measured serial state x = (q, q̇), updates the error integral (integral action) and writes serial
torques into tau; `register(LawType)` makes it the tick of that parameter type, for the batch loop
(simulation/loop.py) and for `torque`.
"""

from __future__ import annotations

import numpy as np
from numba.extending import overload

from armtwin.conventions import serial_rate_map
from armtwin.dynamics.compiled import Buffers, CompiledModel
from armtwin.dynamics.model import DynamicsModel
from armtwin.jit import OPTIONS, njit

D = serial_rate_map()


def tick(law, arm, b, k, x, integral, dt, tau):
    """The compiled tick of `law`'s type (compiled code only; each law module registers its own)."""
    raise TypeError("control-law ticks run in compiled code; from Python call ControlLaw.torque")


def register(law_type):
    """Decorator: the compiled function it wraps becomes `tick` for parameters of `law_type`."""

    def decorate(fn):
        @overload(tick, jit_options=OPTIONS, inline="always")
        def _tick(law, arm, b, k, x, integral, dt, tau):
            if getattr(law, "instance_class", None) is law_type:
                return fn.py_func

        return fn

    return decorate


@njit
def run_tick(law, arm, b, k, x, integral, dt, tau):
    """`tick` called from Python (for one instant)."""
    tick(law, arm, b, k, x, integral, dt, tau)


class ControlLaw:
    """Base of the control laws: the model it believes in (compiled once, its own copy), and `torque` for one
    instant. Subclasses set `name` and `compensate_friction` and define `law(reference)`."""

    name = "control-law"
    compensate_friction = False

    def __init__(self, model: DynamicsModel):
        self.model = model
        self.arm = CompiledModel.of(model)
        self.reset()

    def law(self, reference):
        """The compiled tick's parameters along `reference` (a Reference, or a one-row one)."""
        raise NotImplementedError

    def sample_law(self, sample):
        """The tick's parameters for one reference sample (a one-row `law`)."""
        return self.law(sample.as_reference())

    def integral_gain(self) -> np.ndarray:
        """K_i as the tick applies it (zero without integral action)."""
        return np.zeros((6, 6))

    def reset(self) -> None:
        """Forget the error integral: the next `torque` call starts a new run."""
        self._integral = np.zeros(6)
        self._buffers = Buffers.new()

    def torque(self, state, sample) -> np.ndarray:
        """Pendant motor torques (N·m, before saturation) for the measured state (.J, .J_dot: pendant rad and
        rad/s, e.g. a PlantState) and one reference sample (simulation.reference.ReferenceSample). Successive
        calls integrate the error over sample.dt, as the batch loop does tick by tick."""
        x = np.concatenate([D @ np.asarray(state.J, dtype=float), D @ np.asarray(state.J_dot, dtype=float)])
        tau_q = np.empty(6)
        run_tick(self.sample_law(sample), self.arm, self._buffers, 0, x, self._integral, sample.dt, tau_q)
        return tau_q @ D
