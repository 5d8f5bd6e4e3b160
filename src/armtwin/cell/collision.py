"""Collision checks and clearances on a CollisionModel (cell/world.py): exact ones with pinocchio and coal on
the meshes, screened by the compiled sphere model, for one configuration, a batch, a joint-space segment and a
sampled trajectory.

Spacing bound (no collision hides between samples). A point of a body on link b moves, for serial joint rates
q̇, at |v| ≤ Σ_i |q̇_i|·ρ_i, where ρ_i (`SphereModel.reach`) bounds the distance of any body point beyond joint
i from joint i's origin (sum of the joint offsets in between, plus the farthest sphere of the body). Along a
straight joint-space segment from q_a to q_b no point moves farther than δ = Σ_i ρ_i |q_b,i − q_a,i|. The
distance between two bodies does not change when both move together, so seen from the first one's link only
the joints between the two move the other, and no pair's distance changes by more than δ (arm against cell
and arm against itself alike). If two neighbouring samples are at most δ apart, every point between them is
within δ/2 of one of them, so the clearance anywhere between them is at least min(d_a, d_b) − δ/2. Samples are
placed so that δ ≤ `spacing`; the reported bound is then the smallest lower bound over the samples less
`spacing`/2 — never an overestimate. A sampled Trajectory is treated as the piecewise-linear joint motion
between its samples (1 kHz in armtwin).

Lower bounds along samples: the sphere model's clearance is never above the exact one, and a sample δ away
(along the path) from one whose clearance is at least d has at least d − δ. Two ways to use them:

- exact minimum (`path_clearance(..., exact_minimum=True)`): the samples are confirmed with the meshes in
  order of rising lower bound, every bound raised by each confirmed sample, until the next bound is no smaller
  than the smallest exact distance found and the clearance asked for (branch and bound): that is the exact
  minimum over the samples, and the bound holds at all the others.
- decision (`exact_minimum=False`): the spheres are measured only where the last measurement does not already
  put a sample above the threshold (the clearance asked for + spacing/2); the meshes confirm the sample the
  spheres put closest (its exact distance and pair are reported) and every sample the spheres cannot clear,
  each searched exactly only on the pairs whose sphere bound is below the cap. The verdict (keeps the clearance
  or not, collides or not) is as exact as the first way's; the reported distance is the exact one at the
  sphere-closest sample, and `minimum_proven` says whether it is also proven the smallest over the samples.
- both (`accepted_clearance`): the decision, and for a path it accepts the exact minimum carried on from the
  decision's samples, bounds and measurements, so that an accepted motion is resampled and screened once.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

import coal
import numba
import numpy as np
import pinocchio as pin

from armtwin.cell.spheres import segment_clear_advancing, sphere_clearance, sphere_clearance_capped
from armtwin.cell.world import CollisionData, CollisionModel
from armtwin.conventions import pendant_to_serial
from armtwin.errors import ArmtwinError

#: Default spacing bound δ (m): no body point moves more than this between two checked samples.
SPACING_M = 0.005
#: Each pair's sphere bound is searched only this far (m) beyond the nearest pair's: farther pairs are measured
#: exactly only when nothing nearer is found.
PAIR_CAP_M = 0.15
#: segment_clear measures the sphere-closest of every this-many samples on the meshes first (early refusal).
REJECT_STRIDE = 16
#: path_clearance searches the spheres this far (m) beyond the clearance asked for and the spacing.
CHECK_CAP_M = 0.1
#: How many samples the exact meshes confirm at most along one path.
MAX_EXACT = 5000
#: The decision screen searches the spheres this far (m) beyond its threshold: a sample that far clear lets the
#: walk skip the samples within this δ-distance of it.
SKIP_CAP_M = 0.25
#: The meshes measure an undecided sample exactly up to this far (m) beyond the threshold, so that its
#: neighbours are cleared by the Lipschitz bound rather than measured one by one.
EXACT_CAP_M = 0.05


class CellCollision(ArmtwinError):
    """The cell says no: a motion collides or passes closer than the cell's clearance (the pair, the distance)."""

    def __init__(self, message: str, pair: tuple[str, str], distance_m: float):
        self.pair, self.distance_m = pair, float(distance_m)
        super().__init__(message)


@dataclass(frozen=True)
class Clearance:
    """The smallest distance (m, negative when the meshes overlap by that depth, 0 when they touch or overlap by
    an unknown depth) and the two bodies that have it, with a point on each (WORLD, m)."""

    distance_m: float
    pair: tuple[str, str]
    point_a: np.ndarray
    point_b: np.ndarray

    @property
    def collides(self) -> bool:
        return self.distance_m <= 0.0


@dataclass(frozen=True)
class PathClearance:
    """Clearance along a path or trajectory: the exact minimum over the samples the meshes confirmed (the first
    overlap found, when the path collides), the sample it is at (index into the path's samples, and its time for
    a trajectory), the bound that holds everywhere along the path (the smallest lower bound over the samples,
    less half the spacing), how many samples there are and how many the meshes confirmed, and whether the
    minimum is proven the smallest over all samples (always for exact_minimum; in a decision it is the exact
    distance at the sample the spheres put closest, and the others are only known to be above the bound)."""

    min_clearance_m: float
    pair: tuple[str, str]
    index: int
    t_s: float | None
    bound_m: float
    spacing_m: float
    samples: int
    exact_checks: int
    minimum_proven: bool = True

    @property
    def collision_free(self) -> bool:
        return self.min_clearance_m > 0.0 and self.bound_m > 0.0

    def keeps(self, clearance_m: float) -> bool:
        """True when the clearance holds everywhere along the path, bound included."""
        return self.bound_m >= clearance_m


def update_placements(model: CollisionModel, data: CollisionData, J: np.ndarray) -> None:
    pin.updateGeometryPlacements(model.pin_model, data.data, model.geom, data.gdata, pendant_to_serial(np.asarray(J, float)))


def compute_collisions(model: CollisionModel, data: CollisionData, J, stop_at_first: bool = True) -> bool:
    """True when any pair of the model's bodies overlaps at pendant joints J (pinocchio computeCollisions)."""
    return bool(pin.computeCollisions(model.pin_model, data.data, model.geom, data.gdata,
                                      pendant_to_serial(np.asarray(J, float)), stop_at_first))


def compute_distances(model: CollisionModel, data: CollisionData, J) -> Clearance:
    """The smallest distance over the pairs at pendant joints J, exact on the meshes (coal, as pinocchio's
    computeDistances), pair by pair in order of rising sphere clearance, stopping once the next pair's sphere
    clearance (a lower bound of its exact one) is no smaller than the best exact distance found; the pairs the
    spheres leave out are always measured. An overlapping pair reports its penetration depth as a negative
    distance when coal gives one, else 0."""
    if not model.pairs:
        return Clearance(np.inf, ("", ""), np.zeros(3), np.zeros(3))
    update_placements(model, data, J)
    from armtwin.cell.spheres import sphere_pair_clearance

    nearest, _ = sphere_clearance(model.spheres, np.asarray(J, float)[None])
    cap = float(nearest[0]) + PAIR_CAP_M
    bounds = sphere_pair_clearance(model.spheres, J, cap)
    order = np.argsort(bounds, kind="stable")
    screened = set(int(k) for k in model.spheres.pair_id)
    candidates = [k for k in range(len(model.pairs)) if k not in screened]
    best, best_k, best_result = np.inf, -1, None
    for k in candidates:
        result = _distance(model, data, k)
        if result.min_distance < best:
            best, best_k, best_result = float(result.min_distance), k, result
    for j in order:
        if bounds[j] >= best:
            break
        k = int(model.spheres.pair_id[j])
        result = _distance(model, data, k)
        if result.min_distance < best:
            best, best_k, best_result = float(result.min_distance), k, result
    if best <= 0.0:
        best = min(best, _penetration(model, data, best_k))
    return Clearance(best, model.pair_names(best_k), np.array(best_result.getNearestPoint1()),
                     np.array(best_result.getNearestPoint2()))


def compute_all_distances(model: CollisionModel, data: CollisionData, J) -> Clearance:
    """The smallest distance over every pair, as pinocchio's computeDistances gives it (the reference the
    pruned compute_distances is tested and benchmarked against)."""
    q = pendant_to_serial(np.asarray(J, float))
    k = pin.computeDistances(model.pin_model, data.data, model.geom, data.gdata, q)
    result = data.gdata.distanceResults[k]
    return Clearance(float(result.min_distance), model.pair_names(k), np.array(result.getNearestPoint1()),
                     np.array(result.getNearestPoint2()))


def _distance(model: CollisionModel, data: CollisionData, k: int) -> coal.DistanceResult:
    a, b = model.pairs[k]
    oa, ob = data.gdata.oMg[a], data.gdata.oMg[b]
    request, result = coal.DistanceRequest(), coal.DistanceResult()
    coal.distance(model.geom.geometryObjects[a].geometry, coal.Transform3s(oa.rotation, oa.translation),
                  model.geom.geometryObjects[b].geometry, coal.Transform3s(ob.rotation, ob.translation), request, result)
    return result


def _penetration(model: CollisionModel, data: CollisionData, k: int) -> float:
    """−depth of an overlapping pair (coal collide with contacts), 0 when coal reports none."""
    a, b = model.pairs[k]
    request, result = coal.CollisionRequest(), coal.CollisionResult()
    request.enable_contact = True
    oa, ob = data.gdata.oMg[a], data.gdata.oMg[b]
    coal.collide(model.geom.geometryObjects[a].geometry, coal.Transform3s(oa.rotation, oa.translation),
                 model.geom.geometryObjects[b].geometry, coal.Transform3s(ob.rotation, ob.translation), request, result)
    if not result.isCollision():
        return 0.0
    depth = max(c.penetration_depth for c in result.getContacts())
    return -abs(float(depth)) if np.isfinite(depth) else 0.0


def approximate_clearance(model: CollisionModel, J) -> tuple[np.ndarray, list[tuple[str, str]]]:
    """Batch clearance (N,) of the sphere model and the pair of each row: a lower bound of the exact one."""
    d, k = sphere_clearance(model.spheres, J)
    return d, [model.pair_names(int(i)) if i >= 0 else ("", "") for i in k]


def spacing_between(model: CollisionModel, J: np.ndarray) -> np.ndarray:
    """δ for each step of a joint path (N, 6) → (N − 1,): how far any body point can move along it (m)."""
    dq = np.abs(np.diff(pendant_to_serial(np.asarray(J, float)), axis=0))
    return dq @ model.spheres.reach


@numba.njit(cache=True)
def _resample(J, steps, spacing, out, origin):
    """resample's walk: the number of samples written to `out` and `origin`."""
    out[0], origin[0] = J[0], 0
    m, travelled = 1, 0.0
    for i in range(steps.shape[0]):
        step = steps[i]
        if step > spacing:
            if travelled > 0.0:
                out[m], origin[m] = J[i], i
                m += 1
            n = int(np.ceil(step / spacing))
            for q in range(1, n + 1):
                out[m] = J[i] + (q / n) * (J[i + 1] - J[i])
                origin[m] = i + 1 if q == n else i
                m += 1
            travelled = 0.0
        elif travelled + step > spacing:
            out[m], origin[m] = J[i], i
            m += 1
            travelled = step
        else:
            travelled += step
    if origin[m - 1] != J.shape[0] - 1:
        out[m], origin[m] = J[J.shape[0] - 1], J.shape[0] - 1
        m += 1
    return m


def resample(model: CollisionModel, J: np.ndarray, spacing: float = SPACING_M) -> tuple[np.ndarray, np.ndarray]:
    """Samples (M, 6) of the piecewise-linear joint path J with δ ≤ spacing between neighbours, and the index
    of the input sample each one is or follows: dense input is thinned, steps longer than the spacing split."""
    J = np.ascontiguousarray(np.atleast_2d(np.asarray(J, float)))
    steps = spacing_between(model, J)
    size = len(J) + 1 + int(np.sum(np.ceil(steps[steps > spacing] / spacing)))
    out, origin = np.empty((size, 6)), np.empty(size, dtype=np.int64)
    m = _resample(J, steps, float(spacing), out, origin)
    return out[:m], origin[:m]


def clearance_below(model: CollisionModel, data: CollisionData, J, cap: float) -> Clearance:
    """The exact smallest distance at pendant joints J where it is below `cap`, else `cap` itself (a lower
    bound; pair ("", "")): coal measures only the pairs whose sphere clearance is below the cap, nearest first,
    until the next one's sphere bound is no smaller than the best exact distance found (and the pairs the
    spheres leave out, always)."""
    from armtwin.cell.spheres import sphere_pair_clearance

    bounds = sphere_pair_clearance(model.spheres, J, cap)
    screened = set(int(k) for k in model.spheres.pair_id)
    candidates = [(-np.inf, k) for k in range(len(model.pairs)) if k not in screened]
    candidates += sorted((float(bounds[j]), int(model.spheres.pair_id[j])) for j in np.flatnonzero(bounds < cap))
    best, best_k, best_result = float(cap), -1, None
    if candidates:
        update_placements(model, data, J)
    for bound, k in candidates:
        if bound >= best:
            break
        result = _distance(model, data, k)
        if result.min_distance < best:
            best, best_k, best_result = float(result.min_distance), k, result
    if best_result is None:
        return Clearance(float(cap), ("", ""), np.zeros(3), np.zeros(3))
    if best <= 0.0:
        best = min(best, _penetration(model, data, best_k))
    return Clearance(best, model.pair_names(best_k), np.array(best_result.getNearestPoint1()),
                     np.array(best_result.getNearestPoint2()))


class Verdict(IntEnum):
    """What the meshes say of one configuration against a clearance."""

    CLEAR = 0
    TOO_CLOSE = 1
    COLLIDES = 2


def classify(model: CollisionModel, data: CollisionData, J, clearance_m: float) -> np.ndarray:
    """The Verdict (N,) of each configuration of J (N, 6) against `clearance_m`, exactly as the meshes give it:
    the spheres clear most rows at once (their distance is never above the meshes'), and coal measures only
    the rest, only on the pairs the spheres put closer than the clearance."""
    J = np.atleast_2d(np.asarray(J, float))
    d, _ = sphere_clearance(model.spheres, J, stop_below=clearance_m)
    verdict = np.full(len(J), Verdict.CLEAR, dtype=np.int64)
    unscreened = len(model.spheres.pair_id) < len(model.pairs)
    for k in np.flatnonzero((d < clearance_m) | unscreened):
        c = clearance_below(model, data, J[k], clearance_m)
        if c.distance_m < clearance_m:
            verdict[k] = Verdict.COLLIDES if c.collides else Verdict.TOO_CLOSE
    return verdict


def path_clearance(model: CollisionModel, data: CollisionData, J, spacing: float = SPACING_M,
                   t: np.ndarray | None = None, max_exact: int = MAX_EXACT, required: float | None = None,
                   exact_minimum: bool = True) -> PathClearance:
    """Clearance along the piecewise-linear joint path J (N, 6) (a Trajectory's samples; `t` its times), at
    samples with the spacing bound, against `required` (default: the cell's clearance). With `exact_minimum`
    the exact minimum over the samples (module docstring); else the decision: every sample cleared by the
    spheres or the meshes above `required` + spacing/2, or the closest of those that are not measured."""
    required = model.clearance if required is None else required
    kept, origin, cum = _samples(model, J, spacing)
    if exact_minimum:
        found = _exact_minimum(model, data, kept, cum, spacing, required, max_exact)
    else:
        found = _decision(model, data, kept, cum, spacing, required, max_exact)
    return _path_result(found, origin, t, spacing)


def accepted_clearance(model: CollisionModel, data: CollisionData, J, spacing: float = SPACING_M,
                       t: np.ndarray | None = None, max_exact: int = MAX_EXACT,
                       required: float | None = None) -> PathClearance:
    """The decision along the path J (path_clearance with exact_minimum=False) and, when it keeps `required`,
    the exact minimum over the same samples, carried on from the decision's bounds and measurements (the path
    resampled and screened once): then the minimum and pair path_clearance with exact_minimum=True gives."""
    required = model.clearance if required is None else required
    kept, origin, cum = _samples(model, J, spacing)
    found = _decision(model, data, kept, cum, spacing, required, max_exact)
    decided = _path_result(found, origin, t, spacing)
    if not decided.keeps(required):
        return decided
    return _path_result(_minimum_after_decision(model, data, kept, cum, spacing, required, max_exact, found), origin,
                        t, spacing)


def _samples(model, J, spacing):
    """The path's samples (resample), the input sample each one is or follows, and the δ-length along them."""
    kept, origin = resample(model, np.atleast_2d(np.asarray(J, float)), spacing)
    return kept, origin, np.concatenate([[0.0], np.cumsum(spacing_between(model, kept))])


def _path_result(found, origin, t, spacing) -> PathClearance:
    """The PathClearance of a check's (best, best_k, pair, lower, confirmed, checks)."""
    best, best_k, pair, lower, confirmed, checks = found
    index = int(origin[best_k])
    proven = bool(np.all(lower[~confirmed] >= best))
    return PathClearance(float(best), pair, index, None if t is None else float(t[index]),
                         float(np.min(lower)) - 0.5 * spacing, spacing, len(lower), checks, proven)


def _exact_minimum(model, data, kept, cum, spacing, required, max_exact):
    """Branch and bound over the samples (module docstring). The spheres are searched no farther than
    `required` + spacing + CHECK_CAP_M while the closest sample's exact distance lies within that (no sample
    beyond it then needs the meshes); else everywhere."""
    cap = required + spacing + CHECK_CAP_M
    d_approx, _ = sphere_clearance_capped(model.spheres, kept, cap)
    best_k = int(np.argmin(d_approx))
    first = compute_distances(model, data, kept[best_k])
    if first.distance_m > cap or d_approx[best_k] >= cap:
        d_approx, _ = sphere_clearance(model.spheres, kept)
    return _confirm(d_approx.copy(), best_k, first.distance_m, first.pair, cum, max_exact,
                    _minimum_settled(required, spacing), lambda k: compute_distances(model, data, kept[k]))


def _minimum_settled(required, spacing):
    """The exact minimum's stopping rule: the next bound is no smaller than the best exact distance found and
    than the clearance asked for (+ spacing/2)."""
    return lambda k, bound, best: bound >= best and bound >= required + 0.5 * spacing


def _minimum_after_decision(model, data, kept, cum, spacing, required, max_exact, decided):
    """The exact minimum carried on from a decision's (best, best_k, pair, lower, confirmed, checks): its bounds
    stay (every one a lower bound of the exact distance), the spheres measure only the samples still bounded
    below the best exact distance (no farther than it), and the meshes confirm those in order of rising bound
    (branch and bound, as _exact_minimum), each exactly up to EXACT_CAP_M beyond that best (clearance_below:
    only the pairs the spheres put that close; a farther sample keeps the cap as its bound). The best is exact
    unless clearance_below capped it in the decision (pair ("", "")): then that sample is measured first."""
    best, best_k, pair, lower, _, checks = decided
    if pair == ("", ""):
        first = compute_distances(model, data, kept[best_k])
        best, pair, checks = first.distance_m, first.pair, checks + 1
    cap = best + EXACT_CAP_M
    near = np.flatnonzero(lower < best)
    if len(near):
        lower[near] = np.maximum(lower[near], sphere_clearance_capped(model.spheres, kept[near], best)[0])
    best, best_k, pair, lower, confirmed, more = _confirm(lower, best_k, best, pair, cum, max_exact,
                                                          _minimum_settled(required, spacing),
                                                          lambda k: clearance_below(model, data, kept[k], cap))
    return best, best_k, pair, lower, confirmed, checks + more - 1


def _confirm(lower, best_k, first_m, first_pair, cum, max_exact, settled, measure):
    """The meshes' refinement the checks share: starting from the exact distance `first_m` (of the pair
    `first_pair`) at sample best_k, measure the unconfirmed sample of the smallest lower bound
    (`measure(k)`: its exact distance, or a lower bound when it is farther than the measure's cap) until
    `settled(k, bound, best)` or `max_exact` measurements, raising each sample's bound by the Lipschitz bound
    |cum_k − cum_j| of the measured one. Returns (best, best_k, pair, lower, confirmed, checks)."""
    confirmed = np.zeros(len(lower), dtype=bool)
    best, checks, pair = first_m, 1, first_pair
    confirmed[best_k], lower[best_k] = True, first_m
    np.maximum(lower, first_m - np.abs(cum - cum[best_k]), out=lower)
    while checks < max_exact and best > 0.0:
        k = int(np.argmin(np.where(confirmed, np.inf, lower)))
        if confirmed[k] or settled(k, lower[k], best):
            break
        c = measure(k)
        checks += 1
        confirmed[k] = True
        lower[k] = c.distance_m
        if c.distance_m < best:
            best, best_k, pair = c.distance_m, k, c.pair
        np.maximum(lower, c.distance_m - np.abs(cum - cum[k]), out=lower)
    return best, best_k, pair, lower, confirmed, checks


def _decision(model, data, kept, cum, spacing, required, max_exact):
    """The decision (module docstring): the spheres along the samples with skips (spheres.screen_path), then
    at the skipped samples whose bound is below the nearest measured one (so the sphere-closest sample of all
    is found), that sample confirmed on the meshes, then every sample still below the threshold in
    order of rising bound, each measured exactly up to the threshold + EXACT_CAP_M (clearance_below) and its
    neighbours raised by the Lipschitz bound, until none is below it or one collides."""
    from armtwin.cell.spheres import screen_path

    threshold = required + 0.5 * spacing
    lower, _, measured = screen_path(model.spheres, kept, cum, threshold, threshold + SKIP_CAP_M)
    nearest = float(np.min(np.where(measured, lower, np.inf)))
    maybe = np.flatnonzero(~measured & (lower < nearest))
    if len(maybe):
        lower[maybe] = np.maximum(lower[maybe], sphere_clearance_capped(model.spheres, kept[maybe], nearest)[0])
        measured[maybe] = True
    best_k = int(np.argmin(np.where(measured, lower, np.inf)))
    first = compute_distances(model, data, kept[best_k])
    return _confirm(lower, best_k, first.distance_m, first.pair, cum, max_exact,
                    lambda k, bound, best: bound >= threshold,
                    lambda k: clearance_below(model, data, kept[k], threshold + EXACT_CAP_M))


def segment_clear(model: CollisionModel, J_a: np.ndarray, J_b: np.ndarray, margin: float,
                  spacing: float = SPACING_M, data: CollisionData | None = None) -> bool:
    """True when the joint-space segment J_a → J_b keeps `margin` everywhere: by conservative advancement on the
    spheres, or else samples with δ ≤ spacing, each at least margin + spacing clear on the spheres or, given
    `data`, on the meshes where the spheres cannot tell (a certificate, not a guess). A segment through an
    obstacle is refused early: the closest of every REJECT_STRIDE-th sample on the spheres is measured first."""
    if segment_clear_advancing(model.spheres, J_a, J_b, margin):
        return True
    if data is None:
        return False
    delta = float(np.abs(pendant_to_serial(J_b - J_a)) @ model.spheres.reach)
    n = max(1, int(np.ceil(delta / spacing)))
    s = np.linspace(0.0, 1.0, n + 1)[:, None]
    J = J_a + s * (J_b - J_a)
    coarse = np.arange(0, n + 1, REJECT_STRIDE)
    d_coarse, _ = sphere_clearance(model.spheres, J[coarse])
    worst = int(coarse[np.argmin(d_coarse)])
    if d_coarse.min() < margin + spacing and compute_distances(model, data, J[worst]).distance_m < margin + spacing:
        return False
    d, _ = sphere_clearance(model.spheres, J, stop_below=margin + spacing)
    unsure = np.flatnonzero(d < margin + spacing)
    if len(unsure) == 0:
        return True
    return all(compute_distances(model, data, J[k]).distance_m >= margin + spacing for k in unsure[np.argsort(d[unsure])])
