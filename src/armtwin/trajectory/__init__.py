"""Trajectories sampled at the controller rate: q, q̇, q̈ (or pose, twist, acceleration) against time."""

from armtwin.trajectory.quintic import quintic, quintic_blend

__all__ = ["quintic", "quintic_blend"]
