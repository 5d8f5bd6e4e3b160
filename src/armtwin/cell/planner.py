"""A collision-free joint path between two configurations: the straight segment when it is clear; else the first
of a batch of random via points (about the midpoint) through which two straight segments are clear, checked in
one compiled call; else RRT-Connect (Kuffner & LaValle 2000) on the compiled sphere screen; then shortcutting (random pairs of points on the path joined straight when the segment between
them is clear, Geraerts & Overmars 2007), then the straight segments split finely enough that a spline through
the waypoints stays close to them (the time law follows, trajectory/topp.py).

Every edge is certified by `collision.segment_clear`: samples with the spacing bound δ, each at least the
margin + δ clear on the spheres, or by conservative advancement on the spheres; the edges that leave a tree's
root (the start or the goal, often close to a station) are confirmed on the meshes where the spheres cannot
tell. So every edge keeps the margin (never a guess between samples).
Distances in joint space are weighted by the lever arms ρ_i of the spacing bound, so "near" means "the arm
moves little".
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armtwin.cell.collision import compute_distances, segment_clear
from armtwin.cell.spheres import first_clear_via, shortcut_path, sphere_clearance
from armtwin.cell.world import CollisionModel
from armtwin.conventions import pendant_to_serial
from armtwin.errors import ArmtwinError


#: Shortcutting stops after this many attempts in a row that found no clear segment.
SHORTCUT_PATIENCE = 10
#: Random vias are drawn about the midpoint with this standard deviation, as a share of each joint's range.
VIA_SPREAD = 0.15


class NoPath(ArmtwinError):
    """The cell says no: no collision-free path was found within the planner's budget (or an end collides)."""


@dataclass(frozen=True)
class PlannerSettings:
    """margin_m: clearance every edge keeps; vias: random via points tried first (start → via → goal, one
    compiled call); step_m: longest edge the trees grow by (in the δ metric, m);
    max_samples: the sampling budget; shortcut_rounds: shortcut attempts; waypoint_m: spacing of the final
    waypoints (δ metric); spacing_m: the spacing bound of the edge checks; seed: the random stream (plans are
    reproducible)."""

    margin_m: float = 0.02
    vias: int = 64
    step_m: float = 0.15
    max_samples: int = 5000
    shortcut_rounds: int = 30
    waypoint_m: float = 0.2
    spacing_m: float = 0.005
    seed: int = 0


@dataclass(frozen=True)
class PlannedPath:
    """Waypoints (K, 6) pendant joints from start to goal, and what it took: samples drawn, tree nodes,
    whether the straight segment sufficed, waypoints before the shortcuts."""

    J: np.ndarray
    samples: int
    nodes: int
    direct: bool
    raw_waypoints: int


def _metric(model: CollisionModel, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """δ between configurations (how far any body point can move on the straight segment, m); b may be (N, 6)."""
    return np.abs(pendant_to_serial(b - a)) @ model.spheres.reach


def rrt_connect(model: CollisionModel, J_start, J_goal, settings: PlannerSettings = PlannerSettings(),
                lower: np.ndarray | None = None, upper: np.ndarray | None = None) -> PlannedPath:
    """A shortcut, collision-free path from J_start to J_goal keeping `settings.margin_m` on the spheres,
    sampling within [lower, upper] (default: the robot's limits, J4 and J6 within a turn of the ends)."""
    start, goal = np.asarray(J_start, float), np.asarray(J_goal, float)
    s = settings
    limits = model.robot.limits
    lo = limits.lower.copy() if lower is None else np.asarray(lower, float)
    hi = limits.upper.copy() if upper is None else np.asarray(upper, float)
    if lower is None:
        for i in (3, 5):
            lo[i] = max(lo[i], min(start[i], goal[i]) - np.pi)
            hi[i] = min(hi[i], max(start[i], goal[i]) + np.pi)
    data = model.create_data()
    ends_sphere, _ = sphere_clearance(model.spheres, np.stack([start, goal]))
    for name, J, bound in zip(("start", "goal"), (start, goal), ends_sphere):
        if bound >= s.margin_m + s.spacing_m:
            continue
        c = compute_distances(model, data, J)
        if c.distance_m < s.margin_m + s.spacing_m:
            raise NoPath(f"the {name} itself is {c.distance_m * 1000:.1f} mm from {' and '.join(c.pair)} "
                         f"(the planner keeps {s.margin_m * 1000:.0f} mm and the {s.spacing_m * 1000:.0f} mm spacing)")
    if segment_clear(model, start, goal, s.margin_m, s.spacing_m, data):
        return PlannedPath(_densify(model, np.stack([start, goal]), s.waypoint_m), 0, 2, True, 2)
    rng = np.random.default_rng(s.seed)
    vias = np.clip(0.5 * (start + goal) + rng.normal(0.0, VIA_SPREAD, (s.vias, 6)) * (hi - lo), lo, hi)
    k = first_clear_via(model.spheres, start, goal, vias, s.margin_m)
    if k >= 0:
        short = shortcut(model, np.stack([start, vias[k], goal]), s, rng)
        return PlannedPath(_densify(model, short, s.waypoint_m), k + 1, 3, False, 3)
    trees = [([start], [-1]), ([goal], [-1])]
    arrays = [np.array([start]), np.array([goal])]
    samples = 0
    while samples < s.max_samples:
        samples += 1
        q_rand = rng.uniform(lo, hi)
        grow, other = (0, 1) if samples % 2 else (1, 0)
        new = _extend(model, data, trees[grow], arrays, grow, q_rand, s)
        if new is None:
            continue
        q_new = trees[grow][0][new]
        reached = _connect(model, data, trees[other], arrays, other, q_new, s)
        if reached is not None:
            path_a = _branch(trees[grow], new)
            path_b = _branch(trees[other], reached)
            path = path_a[::-1] + path_b if grow == 0 else path_b[::-1] + path_a
            raw = np.array(path)
            short = shortcut(model, raw, s, rng)
            nodes = len(trees[0][0]) + len(trees[1][0])
            return PlannedPath(_densify(model, short, s.waypoint_m), samples, nodes, False, len(raw))
    raise NoPath(f"no collision-free path within {s.max_samples} samples (margin {s.margin_m * 1000:.0f} mm)")


def _steer(model, q_near, q_target, step):
    d = float(_metric(model, q_near, q_target))
    return q_target if d <= step else q_near + (step / d) * (q_target - q_near)


def _extend(model, data, tree, arrays, which, q_target, s):
    """Grow `tree` one step towards q_target; the new node's index, or None when the step collides."""
    nodes, parents = tree
    near = int(np.argmin(_metric(model, q_target, arrays[which])))
    q_new = _steer(model, nodes[near], q_target, s.step_m)
    if not segment_clear(model, nodes[near], q_new, s.margin_m, s.spacing_m, data if near == 0 else None):
        return None
    nodes.append(q_new)
    parents.append(near)
    arrays[which] = np.vstack([arrays[which], q_new])
    return len(nodes) - 1


def _connect(model, data, tree, arrays, which, q_target, s):
    """Grow `tree` towards q_target until it reaches it (its index) or a step collides (None)."""
    while True:
        new = _extend(model, data, tree, arrays, which, q_target, s)
        if new is None:
            return None
        if np.allclose(tree[0][new], q_target):
            return new


def _branch(tree, index):
    nodes, parents = tree
    out = []
    while index >= 0:
        out.append(nodes[index])
        index = parents[index]
    return out


def shortcut(model: CollisionModel, path: np.ndarray, settings: PlannerSettings, rng) -> np.ndarray:
    """Random shortcuts: two points on the path (anywhere along its segments) joined straight when clear on
    the spheres (near a station, where the spheres cannot tell, the path is kept as it was certified); one
    compiled loop (spheres.shortcut_path)."""
    picks = rng.uniform(0.0, 1.0, (settings.shortcut_rounds, 2))
    return shortcut_path(model.spheres, path, picks, settings.margin_m, SHORTCUT_PATIENCE)


def _densify(model, path, spacing):
    """Split every segment so that no step is longer than `spacing` in the δ metric."""
    parts = [path[:1]]
    for a, b in zip(path[:-1], path[1:]):
        n = max(1, int(np.ceil(float(_metric(model, a, b)) / spacing)))
        parts.append(a + (np.arange(1, n + 1)[:, None] / n) * (b - a))
    return np.vstack(parts)
