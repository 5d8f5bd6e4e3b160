"""TOPP-RA (Pham & Pham 2018, "A new approach to time-optimal path parameterization based on reachability
analysis", IEEE T-RO 34(3)), compiled with numba, on constraints given as rows at the grid points.

On the grid s_0 < … < s_N the state at s_i is x_i = ṡ_i² and the control on [s_i, s_(i+1)] is a constant
u_i = s̈, so x_(i+1) = x_i + 2Δ_i·u_i (Δ_i = s_(i+1) − s_i). Each grid point j has rows a_jr·u + b_jr·x ≤ c_jr and
a bound 0 ≤ x ≤ x_max,j. Stage i holds the rows of point i and, by first-order interpolation (the paper's
§VI-B, toppra's "Interpolation" discretisation), those of point i+1 taken at x_(i+1) = x + 2Δ_i·u:
(a + 2Δ_i·b)·u + b·x ≤ c.

1. Backward pass (the paper's Algorithm 2): the controllable sets K_N = {0} and
   K_i = {x : some u keeps the rows of stage i and puts x + 2Δ_i·u in K_(i+1)}, an interval whose ends are two
   linear programs in (u, x), min x and max x.
2. Forward pass (Algorithm 3): from x_0 = 0, the greedy u_i = max{u : the rows of stage i at x_i hold and
   x_i + 2Δ_i·u ∈ K_(i+1)}, a linear program in u alone.

Each 2-D program is solved exactly by Seidel's incremental algorithm (Seidel 1991; de Berg et al.,
Computational Geometry, 3rd ed., §4.3), trying first the two rows that were active at the previous stage's
optimum: neighbouring stages differ little, so the optimum is usually found at once and every other row is
checked once.
"""

from __future__ import annotations

import math

import numpy as np

from armtwin.jit import njit

#: |u| ≤ U_BOX bounds the programs where no row bounds u (rad/s² of path acceleration; far above any arm's).
U_BOX = 1e8
#: How far a row (normalised to a unit normal in (u, x)) may be passed and still hold: round-off only.
ROW_TOL = 1e-9
#: Rows whose directions differ by less than this (sine of the angle) are parallel.
PARALLEL = 1e-12
#: The forward pass keeps x_(i+1) this little below what u_i reaches (the larger of the two), off the edge of
#: K_(i+1): at a vertex of the next stage's polygon a single u is left, and round-off could take it away or
#: leave only a stop (toppra's constants, with which the two solvers agree).
X_BACKOFF, X_BACKOFF_REL = 1e-8, 1e-4


@njit
def stage_rows(i, grid, a, b, c, K_next_lo, K_next_hi, A, B, C) -> int:
    """The rows of stage i, each scaled to a unit normal (A, B), into A, B, C; returns their count, or −1 when a
    row without u and x (0 ≤ c) fails. Rows 0 and 1 keep x + 2Δ·u in K_(i+1); then the R rows of point i, then
    those of point i+1 at x + 2Δ·u, always in this order (the warm start reads row numbers across stages)."""
    delta = grid[i + 1] - grid[i]
    norm = math.sqrt(4.0 * delta * delta + 1.0)
    A[0], B[0], C[0] = 2.0 * delta / norm, 1.0 / norm, K_next_hi / norm
    A[1], B[1], C[1] = -A[0], -B[0], -K_next_lo / norm
    R = a.shape[1]
    for side in range(2):
        j = i + side
        for r in range(R):
            ar, br, cr = a[j, r] + 2.0 * delta * b[j, r] * side, b[j, r], c[j, r]
            k = 2 + side * R + r
            norm = math.sqrt(ar * ar + br * br)
            if norm == 0.0:
                if cr < -ROW_TOL:
                    return -1
                A[k], B[k], C[k] = 0.0, 0.0, 1.0
            else:
                A[k], B[k], C[k] = ar / norm, br / norm, cr / norm
    return 2 + 2 * R


@njit
def seidel_lp2d(A, B, C, n, cu, cx, tu, tx, x_lo, x_hi, order, active, out) -> bool:
    """max cu·u + cx·x (ties broken by max tu·u + tx·x) subject to A_r·u + B_r·x ≤ C_r (r < n, unit normals),
    |u| ≤ U_BOX and x_lo ≤ x ≤ x_hi: the optimum into out (u, x), the two rows that fix it into active (−1: a
    bound of the box), which are also the rows tried first. False if the rows leave nothing."""
    m = 0
    for k in range(2):
        r = active[k]
        if 0 <= r < n and (m == 0 or order[0] != r):
            order[m] = r
            m += 1
    for r in range(n):
        if r != active[0] and r != active[1]:
            order[m] = r
            m += 1
    pu = U_BOX if (cu > 0.0 or (cu == 0.0 and tu > 0.0)) else -U_BOX
    px = x_hi if (cx > 0.0 or (cx == 0.0 and tx > 0.0)) else x_lo
    first, second = -1, -1
    for idx in range(m):
        k = order[idx]
        if A[k] * pu + B[k] * px <= C[k] + ROW_TOL:
            continue
        # The optimum lies on row k's line p0 + t·d: a 1-D program in t over the box and the rows before k.
        du, dx = -B[k], A[k]
        p0u, p0x = A[k] * C[k], B[k] * C[k]
        t_lo, t_hi, j_lo, j_hi, s_lo, s_hi = -math.inf, math.inf, -1, -1, 1.0, 1.0
        for d, p0, lo, hi in ((du, p0u, -U_BOX, U_BOX), (dx, p0x, x_lo, x_hi)):
            if d > PARALLEL:
                if (hi - p0) / d < t_hi:
                    t_hi, j_hi, s_hi = (hi - p0) / d, -1, d
                if (lo - p0) / d > t_lo:
                    t_lo, j_lo, s_lo = (lo - p0) / d, -1, d
            elif d < -PARALLEL:
                if (lo - p0) / d < t_hi:
                    t_hi, j_hi, s_hi = (lo - p0) / d, -1, -d
                if (hi - p0) / d > t_lo:
                    t_lo, j_lo, s_lo = (hi - p0) / d, -1, -d
            elif p0 < lo - ROW_TOL or p0 > hi + ROW_TOL:
                return False
        for jdx in range(idx):
            j = order[jdx]
            s = A[j] * du + B[j] * dx
            room = C[j] - A[j] * p0u - B[j] * p0x
            if s > PARALLEL:
                if room / s < t_hi:
                    t_hi, j_hi, s_hi = room / s, j, s
            elif s < -PARALLEL:
                if room / s > t_lo:
                    t_lo, j_lo, s_lo = room / s, j, -s
            elif room < -ROW_TOL:
                return False
        if t_lo - t_hi > ROW_TOL / s_lo + ROW_TOL / s_hi:
            return False
        gain = cu * du + cx * dx
        if gain == 0.0:
            gain = tu * du + tx * dx
        t, other = (t_hi, j_hi) if gain >= 0.0 else (t_lo, j_lo)
        pu, px = p0u + t * du, p0x + t * dx
        first, second = k, other
    out[0], out[1] = pu, px
    active[0], active[1] = first, second
    return True


@njit
def controllable_sets(grid, a, b, c, x_max, K) -> int:
    """Backward pass: K[i] = (lowest, highest) controllable x at s_i, K[N] = (0, 0) (at rest at the end).
    Returns −1, or the stage whose set is empty."""
    N = len(grid) - 1
    size = 2 + 2 * a.shape[1]
    A, B, C, order = np.empty(size), np.empty(size), np.empty(size), np.empty(size, np.int64)
    up, down, out = np.full(2, -1, np.int64), np.full(2, -1, np.int64), np.empty(2)
    K[N, 0], K[N, 1] = 0.0, 0.0
    for i in range(N - 1, -1, -1):
        n = stage_rows(i, grid, a, b, c, K[i + 1, 0], K[i + 1, 1], A, B, C)
        if n < 0 or not seidel_lp2d(A, B, C, n, 0.0, 1.0, -1.0, 0.0, 0.0, x_max[i], order, up, out):
            return i
        highest = out[1]
        if not seidel_lp2d(A, B, C, n, 0.0, -1.0, -1.0, 0.0, 0.0, x_max[i], order, down, out):
            return i
        K[i, 0] = max(out[1], 0.0)
        K[i, 1] = max(highest, K[i, 0])
    return -1


@njit
def forward_pass(grid, a, b, c, K, x, u) -> int:
    """Greedy forward pass from rest: the largest u_i at x_i that keeps x_(i+1) = x_i + 2Δ_i·u_i in K_(i+1)
    (less X_BACKOFF), into u (N,) and x (N + 1,). Returns −1, or the stage at which no u is left (round-off
    only, once the controllable sets exist)."""
    N = len(grid) - 1
    size = 2 + 2 * a.shape[1]
    A, B, C = np.empty(size), np.empty(size), np.empty(size)
    x[0] = 0.0
    for i in range(N):
        n = stage_rows(i, grid, a, b, c, K[i + 1, 0], K[i + 1, 1], A, B, C)
        if n < 0:
            return i
        lo, hi, s_lo, s_hi = -U_BOX, U_BOX, 1.0, 1.0
        for r in range(n):
            room = C[r] - B[r] * x[i]
            if A[r] > PARALLEL:
                if room / A[r] < hi:
                    hi, s_hi = room / A[r], A[r]
            elif A[r] < -PARALLEL:
                if room / A[r] > lo:
                    lo, s_lo = room / A[r], -A[r]
            elif room < -ROW_TOL:
                return i
        if lo - hi > ROW_TOL / s_lo + ROW_TOL / s_hi:
            return i
        delta = grid[i + 1] - grid[i]
        reached = x[i] + 2.0 * delta * hi
        reached = max(reached - X_BACKOFF, (1.0 - X_BACKOFF_REL) * reached)
        x[i + 1] = min(K[i + 1, 1], max(K[i + 1, 0], reached))
        u[i] = (x[i + 1] - x[i]) / (2.0 * delta)
    return -1


@njit
def topp_ra(grid, a, b, c, x_max, K, x, u) -> int:
    """Both passes (see the module's docstring): x = ṡ² (N + 1,) and u = s̈ (N,) of the fastest motion from rest
    to rest; K (N + 1, 2) the controllable sets. Returns −1, or the grid point at which the path is infeasible
    (for a path that cannot start from rest, 0)."""
    failed = controllable_sets(grid, a, b, c, x_max, K)
    if failed >= 0:
        return failed
    if K[0, 0] > ROW_TOL:
        return 0
    return forward_pass(grid, a, b, c, K, x, u)
