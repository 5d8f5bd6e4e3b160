"""Clearance along the cell's cycle, as the report and the metrics read it: a summary of the run's own motion
clearances (cell/verdicts.py checks each motion once, in the cell as its stations are at that time; this module
checks nothing itself)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armtwin.cell.cycle import Cycle
from armtwin.cell.verdicts import MotionClearance


@dataclass(frozen=True)
class CycleClearance:
    motions: tuple[MotionClearance, ...]
    clearance_m: float

    @property
    def collisions(self) -> int:
        """Motion lines that are not collision-free (the meshes overlap at a sample, or may between samples)."""
        return sum(not m.clearance.collision_free for m in self.motions)

    @property
    def closest(self) -> MotionClearance:
        return min(self.motions, key=lambda m: m.clearance.min_clearance_m)

    @property
    def below_clearance(self) -> tuple[MotionClearance, ...]:
        """Motion lines that do not keep the cell's clearance everywhere (the verdicts' rule, bound included)."""
        return tuple(m for m in self.motions if not m.clearance.keeps(self.clearance_m))


def cycle_clearance(cycle: Cycle, cell) -> CycleClearance:
    """The cycle's motion clearances against the cell's clearance (the run checked them)."""
    return CycleClearance(cycle.run.clearances, cell.geometry.clearance)


def clearance_rows(result: CycleClearance) -> list[list[str]]:
    """Table rows: line, motion, states, held, min clearance mm and pair, bound mm."""
    return [[m.program, str(m.line), m.text, f"{m.start_s:.2f}", ", ".join(f"{k} {v}" for k, v in m.states),
             "yes" if m.holding else "no", f"{m.clearance.min_clearance_m * 1000:.1f}", " / ".join(m.clearance.pair),
             f"{m.clearance.bound_m * 1000:.1f}"] for m in result.motions]


def clearance_series(result: CycleClearance) -> tuple[np.ndarray, np.ndarray]:
    """(start, end) s and min clearance (mm) of each motion, for the clearance plot."""
    spans = np.array([[m.start_s, m.end_s] for m in result.motions])
    return spans, np.array([m.clearance.min_clearance_m * 1000.0 for m in result.motions])
