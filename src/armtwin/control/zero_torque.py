"""No torque at all: the arm falls under gravity, braked only by friction (the thesis's collapse, §5.4.3)."""

from __future__ import annotations

from typing import NamedTuple

from armtwin.control.law import ControlLaw, register
from armtwin.jit import njit


class ZeroTorqueLaw(NamedTuple):
    """τ = 0 whatever the state; the one field only keeps the type non-empty for the compiler."""

    ticks: int


@register(ZeroTorqueLaw)
@njit
def tick(law, arm, b, k, x, integral, dt, tau):
    """τ = 0."""
    tau[:] = 0.0


class ZeroTorque(ControlLaw):
    """The drives switched off."""

    name = "zero-torque"

    def law(self, reference) -> ZeroTorqueLaw:
        return ZeroTorqueLaw(len(reference.t))
