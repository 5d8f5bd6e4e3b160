"""The approximate collision model: trees of spheres that cover every arm body, against the cell's primitive
shapes, compiled (numba) and batched over joint vectors.

Fitting: each body's surface is sampled no coarser than `SURFACE_SPACING_M` (thinned to one sample per
`VOXEL_M` voxel) and the samples are cut in halves across the longest side of their bounding box, again and
again, until each part fits a sphere of `TARGET_RADIUS_M`. Every part, large and small, gets the sphere about
the middle of its bounding box that holds all its samples, grown by the sampling and thinning error: a binary tree of spheres whose leaves cover the surface and whose every
node holds all the leaves below it. So a distance measured with the spheres is never larger than the one
between the meshes: the model can say "maybe too close", never "free" wrongly, and the exact meshes
(cell/collision.py) confirm what it flags. The base link never moves: against the moving links it is its mesh's
bounding box. Obstacles keep their box, cylinder or sphere; a mesh obstacle becomes its bounding box in its
own frame (again never farther than the mesh). The link meshes' trees are shipped beside the meshes
(MESH_TREES, written by write_mesh_trees) with the SHA-256 of the mesh file and the fitting constants, and
fitted anew when that key does not match.

Signed distances: a sphere (c, r) from a box of half sizes h is ‖max(|p| − h, 0)‖ + min(max(|p| − h), 0) − r
with p the centre in the box frame; from a cylinder the same in the (radial, axial) plane; sphere to sphere
‖c₁ − c₂‖ − r₁ − r₂. A pair is found by descending both trees, a branch skipped as soon as its sphere is no
closer than the best distance found so far (branch and bound, as coal descends its bounding-volume trees).
"""

from __future__ import annotations

import functools
import hashlib
from dataclasses import dataclass
from pathlib import Path

import numba
import numpy as np

from armtwin.cell.geometry import (LINKS, Body, Box, Cylinder, Mesh, Shape, Sphere, arm_meshes, mesh_file, shape_points,
                                   surface_points)
from armtwin.model.chain import serial_chain
from armtwin.model.robot import RobotModel

SURFACE_SPACING_M = 0.012
#: The samples are thinned to one per voxel of this edge (m); the spheres grow by the spacing and √3 voxels.
VOXEL_M = 0.008
#: Spheres are split until they are this small (m), at most MAX_DEPTH halvings deep.
TARGET_RADIUS_M = 0.06
MAX_DEPTH = 8
BOX, CYLINDER, SPHERE = 0, 1, 2
WRIST_LINKS = ("J4", "J5", "J6")
#: Conservative advancement refuses a segment at a sample closer than the margin plus this (m).
ADVANCE_TOLERANCE_M = 0.002
#: The fitted trees of the link meshes, shipped beside them (write_mesh_trees), each with its key.
MESH_TREES = "sphere_trees.npz"
#: Batches at least this large are spread over the cores.
PARALLEL_FROM = 512


@dataclass(frozen=True)
class SphereTree:
    """A binary tree of spheres in one frame: node k has `centre[k]`, `radius[k]`, children `left[k]`,
    `right[k]` (−1 at a leaf); node 0 is the root."""

    centre: np.ndarray
    radius: np.ndarray
    left: np.ndarray
    right: np.ndarray

    @property
    def leaves(self) -> np.ndarray:
        return np.flatnonzero(self.left < 0)


@dataclass(frozen=True)
class SphereModel:
    """Compiled-model constants (read-only arrays).

    Chain: `origins` (6, 3) of the serial joints in their parents, `axes` (6, 3) (each ±e_m), `world_height`.
    Arm: the nodes of every body's sphere tree stacked, breadth first, `node` (S, 4) the centre in the link's
    URDF frame and the radius, `child` (S,) the first of a node's two children (the second follows it; −1 at a
    leaf), `root` (B,) each body's root node, `body_link` (B,) its chain index. Obstacles (in the robot's
    WORLD): `obstacle_kind` (O,), `T_obstacle_world` (O, 4, 4),
    `obstacle_size` (O, 3) half sizes / (radius, half length, 0) / (radius, 0, 0). `pairs` (P, 2) body indices
    (an obstacle k is n_arm + k), self pairs first (`n_self`), `pair_id` (P,) each one's index in the
    CollisionModel's pairs. `reach` (6,): the farthest any body point can be from joint i's origin (the spacing
    bound's lever arms, m); `pair_reach` (P, 6): the same for the joints that move pair k's two bodies relative
    to each other and the body they move (0 for the others), so that pair k's distance changes by at most
    Σ_i pair_reach[k, i]·|Δq_i| (docs/cell.md)."""

    origins: np.ndarray
    axes: np.ndarray
    world_height: float
    node: np.ndarray
    child: np.ndarray
    root: np.ndarray
    body_link: np.ndarray
    obstacle_kind: np.ndarray
    T_obstacle_world: np.ndarray
    obstacle_size: np.ndarray
    pairs: np.ndarray
    pair_id: np.ndarray
    n_self: int
    reach: np.ndarray
    pair_reach: np.ndarray

    @property
    def n_arm(self) -> int:
        return len(self.body_link)

    @property
    def centre(self) -> np.ndarray:
        return self.node[:, :3]

    @property
    def radius(self) -> np.ndarray:
        return self.node[:, 3]

    @functools.cached_property
    def obstacle_rows(self) -> np.ndarray:
        """The top three rows of each T_obstacle_world, (O, 12) row by row: the kernels' layout."""
        rows = np.ascontiguousarray(self.T_obstacle_world[:, :3, :].reshape(-1, 12))
        rows.setflags(write=False)
        return rows

    def args(self) -> tuple:
        """The arrays in the order the kernels take them."""
        return (self.origins, self.axes, self.world_height, self.node, self.child, self.root, self.body_link,
                self.obstacle_kind, self.obstacle_rows, self.obstacle_size, self.pairs, self.reach)


def thin_points(points: np.ndarray, voxel: float) -> np.ndarray:
    """One point per occupied voxel of edge `voxel` (each dropped point lies within voxel·√3 of a kept one)."""
    keys = np.floor(points / voxel).astype(np.int64)
    _, first = np.unique(keys, axis=0, return_index=True)
    return points[np.sort(first)]


def sphere_tree(points: np.ndarray, pad: float, target_radius: float = TARGET_RADIUS_M,
                max_depth: int = MAX_DEPTH) -> SphereTree:
    """The covering sphere tree of a point set (module docstring), every sphere grown by `pad`; a part is cut
    in two at the middle of its bounding box's longest side."""
    centre, radius, left, right = [], [], [], []

    def node(part: np.ndarray, depth: int) -> int:
        lo, hi = part.min(axis=0), part.max(axis=0)
        m = 0.5 * (lo + hi)
        k = len(centre)
        centre.append(m)
        radius.append(float(np.sqrt(np.max(np.sum((part - m) ** 2, axis=1)))) + pad)
        left.append(-1)
        right.append(-1)
        if radius[k] - pad <= target_radius or depth >= max_depth or len(part) < 2:
            return k
        axis = int(np.argmax(hi - lo))
        below = part[:, axis] <= m[axis]
        left[k] = node(part[below], depth + 1)
        right[k] = node(part[~below], depth + 1)
        return k

    node(points, 0)
    return SphereTree(np.array(centre), np.array(radius), np.array(left, dtype=np.int64), np.array(right, dtype=np.int64))


def _obstacle(shape: Shape, T: np.ndarray) -> tuple[int, np.ndarray, np.ndarray]:
    """(kind, T_obstacle_world, size) of a cell shape placed at T (its frame in the robot's WORLD)."""
    if isinstance(shape, Mesh):
        lo, hi = shape.vertices.min(axis=0), shape.vertices.max(axis=0)
        centre = np.eye(4)
        centre[:3, 3] = 0.5 * (lo + hi)
        return _obstacle(Box(hi - lo), T @ centre)
    inverse = np.linalg.inv(T)
    if isinstance(shape, Box):
        return BOX, inverse, shape.size / 2
    if isinstance(shape, Cylinder):
        return CYLINDER, inverse, np.array([shape.radius, shape.length / 2, 0.0])
    return SPHERE, inverse, np.array([shape.radius, 0.0, 0.0])


def fit_mesh_tree(robot_name: str, link: str) -> SphereTree:
    """The covering sphere tree of one link mesh; the wrist's small links, which pass closest to the stations,
    are fitted twice as finely."""
    fine = 0.5 if link in WRIST_LINKS else 1.0
    spacing, voxel = fine * SURFACE_SPACING_M, fine * VOXEL_M
    points = thin_points(surface_points(arm_meshes(robot_name)[link], spacing), voxel)
    return sphere_tree(points, spacing + voxel * np.sqrt(3.0), fine * TARGET_RADIUS_M, MAX_DEPTH + (2 if fine < 1 else 0))


def mesh_tree_key(robot_name: str, link: str) -> str:
    """What a link's fitted tree depends on: the SHA-256 of its STL file and of the fitting constants."""
    digest = hashlib.sha256(mesh_file(robot_name, link).read_bytes())
    digest.update(repr((SURFACE_SPACING_M, VOXEL_M, TARGET_RADIUS_M, MAX_DEPTH, WRIST_LINKS)).encode())
    return digest.hexdigest()


def write_mesh_trees(robot_name: str, path: Path | None = None) -> Path:
    """Fit every link's tree and store them with their keys (default: beside the meshes, MESH_TREES)."""
    path = mesh_file(robot_name, LINKS[0]).parent / MESH_TREES if path is None else Path(path)
    arrays = {}
    for link in LINKS:
        tree = fit_mesh_tree(robot_name, link)
        arrays.update({f"{link}/key": np.array(mesh_tree_key(robot_name, link)), f"{link}/centre": tree.centre,
                       f"{link}/radius": tree.radius, f"{link}/left": tree.left, f"{link}/right": tree.right})
    with open(path, "wb") as f:
        np.savez_compressed(f, **arrays)
    return path


@functools.lru_cache(maxsize=None)
def _shipped_trees(robot_name: str) -> dict:
    path = mesh_file(robot_name, LINKS[0]).parent / MESH_TREES
    if not path.is_file():
        return {}
    with np.load(path) as f:
        return {key: f[key] for key in f.files}


@functools.lru_cache(maxsize=None)
def _mesh_tree(robot_name: str, link: str) -> SphereTree:
    """A link's covering sphere tree: the one shipped beside the meshes when its key (mesh file and fitting
    constants) matches, else fitted anew (once per process)."""
    shipped = _shipped_trees(robot_name)
    if f"{link}/key" in shipped and str(shipped[f"{link}/key"]) == mesh_tree_key(robot_name, link):
        return SphereTree(*(shipped[f"{link}/{name}"] for name in ("centre", "radius", "left", "right")))
    return fit_mesh_tree(robot_name, link)


def body_tree(robot: RobotModel, body: Body) -> SphereTree:
    """The covering sphere tree of an arm body in its link frame. A box or cylinder is sampled at a spacing
    and split to a radius matched to its thinnest side, so that a thin plate stays thin."""
    if isinstance(body.shape, Mesh) and body.name in LINKS:
        return _mesh_tree(robot.name, body.name)
    if isinstance(body.shape, Sphere):
        return SphereTree(body.T_frame_body[:3, 3][None].copy(), np.array([body.shape.radius]),
                          np.array([-1]), np.array([-1]))
    if isinstance(body.shape, Box):
        return _primitive_tree("box", tuple(body.shape.size.tolist()), tuple(body.T_frame_body.ravel().tolist()))
    return _primitive_tree("cylinder", (body.shape.radius, body.shape.length), tuple(body.T_frame_body.ravel().tolist()))


@functools.lru_cache(maxsize=256)
def _primitive_tree(kind: str, dimensions: tuple[float, ...], T_frame_body: tuple[float, ...]) -> SphereTree:
    """The tree of a box (its full sizes, m) or cylinder (radius, length, m) placed at T_frame_body (16 numbers,
    row by row), fitted once per process: every collision world of a cell carries the same tool."""
    shape = Box(np.array(dimensions)) if kind == "box" else Cylinder(*dimensions)
    T = np.array(T_frame_body).reshape(4, 4)
    thinnest = float(np.min(shape.size)) if kind == "box" else 2.0 * shape.radius
    target = min(TARGET_RADIUS_M, 0.5 * thinnest)
    spacing = min(SURFACE_SPACING_M, 0.25 * target)
    points = shape_points(shape, spacing)
    tree = sphere_tree(points @ T[:3, :3].T + T[:3, 3], spacing, target, MAX_DEPTH + 4)
    for array in (tree.centre, tree.radius, tree.left, tree.right):
        array.setflags(write=False)
    return tree


def breadth_first(tree: SphereTree) -> tuple[np.ndarray, np.ndarray]:
    """The tree's nodes (K, 4) (centre, radius) in breadth-first order and each one's first child (K,) (−1 at a
    leaf): the two children of a node are neighbours, and the root is node 0."""
    order, k = [0], 0
    while k < len(order):
        if tree.left[order[k]] >= 0:
            order += [int(tree.left[order[k]]), int(tree.right[order[k]])]
        k += 1
    order = np.array(order)
    new = np.empty(len(order), dtype=np.int64)
    new[order] = np.arange(len(order))
    child = np.where(tree.left[order] >= 0, new[np.maximum(tree.left[order], 0)], -1)
    return np.column_stack([tree.centre[order], tree.radius[order]]), child


def fit_sphere_model(robot: RobotModel, arm: list[Body], links: list[int], T_obstacles: list[np.ndarray],
                     obstacle_shapes: list[Shape], pairs, n_self: int, skip: frozenset = frozenset()) -> SphereModel:
    """Sphere trees on the arm bodies (each given in its link frame), the obstacles (in the robot's WORLD), and
    the pairs of the CollisionModel but those in `skip` (indices); the base link's self pairs become pairs with
    its bounding box."""
    nodes, children, root, extent = [], [], [], []
    offset = 0
    for body in arm:
        node, child = breadth_first(body_tree(robot, body))
        nodes.append(node)
        children.append(np.where(child >= 0, child + offset, -1))
        root.append(offset)
        leaves = node[child < 0]
        extent.append(float(np.max(np.linalg.norm(leaves[:, :3], axis=1) + leaves[:, 3])))
        offset += len(node)
    chain = serial_chain(robot.geometry)
    origins = np.array([j.origin for j in chain])
    axes = np.array([j.axis for j in chain])
    if not np.all(np.sort(np.abs(axes), axis=1) == [0.0, 0.0, 1.0]):
        raise ValueError(f"the compiled chain turns about coordinate axes only, not {axes.tolist()}")
    link_arr = np.asarray(links, dtype=np.int64)
    offsets = np.linalg.norm(origins, axis=1)
    # body_reach[b, i]: the farthest a point of body b can be from joint i's origin, for the joints that move it
    body_reach = np.zeros((len(arm), 6))
    for b, link in enumerate(link_arr):
        for i in range(link):
            body_reach[b, i] = float(np.sum(offsets[i + 1:link])) + extent[b]
    reach = body_reach.max(axis=0)
    shapes, placements = list(obstacle_shapes), list(T_obstacles)
    pair_id = np.array([k for k in range(len(pairs)) if k not in skip], dtype=np.int64)
    n_self = int(np.sum(pair_id < n_self))
    pairs = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)[pair_id].copy()
    base = [b for b, link in enumerate(link_arr) if link == 0]
    if base:
        T_world_base = np.eye(4)
        T_world_base[2, 3] = -robot.geometry.world_height
        shapes.append(arm[base[0]].shape)
        placements.append(T_world_base @ arm[base[0]].T_frame_body)
        box = len(link_arr) + len(shapes) - 1
        for k in range(n_self):
            if pairs[k, 0] in base:
                pairs[k] = (pairs[k, 1], box)
    pair_reach = np.zeros((len(pairs), 6))
    for k, (a, b) in enumerate(pairs):
        if b >= len(link_arr):
            pair_reach[k] = body_reach[a]
        else:
            near, far = (a, b) if link_arr[a] <= link_arr[b] else (b, a)
            moving = np.arange(6) >= link_arr[near]
            pair_reach[k] = np.where(moving, body_reach[far], 0.0)
    obstacles = [_obstacle(s, T) for s, T in zip(shapes, placements)]
    arrays = dict(origins=origins, axes=axes, node=np.vstack(nodes), child=np.concatenate(children),
                  root=np.asarray(root, dtype=np.int64), body_link=link_arr,
                  obstacle_kind=np.array([o[0] for o in obstacles], dtype=np.int64),
                  T_obstacle_world=np.array([o[1] for o in obstacles]).reshape(-1, 4, 4),
                  obstacle_size=np.array([o[2] for o in obstacles]).reshape(-1, 3), pairs=pairs, pair_id=pair_id,
                  reach=reach, pair_reach=pair_reach)
    for value in arrays.values():
        value.setflags(write=False)
    return SphereModel(world_height=float(robot.geometry.world_height), n_self=n_self, **arrays)


# ---------------------------------------------------------------- compiled kernels


#: π/2 split for Cody–Waite range reduction: the high part has 33 significant bits, so k·PIO2_HI is exact for
#: |k| < 2²⁰; the low part carries the rest (fdlibm's pio2_1, pio2_1t).
PIO2_HI = 1.57079632673412561417e+00
PIO2_LO = 6.07710050650619224932e-11
#: Depth-first stacks hold this many entries: more than two trees' depths together (MAX_DEPTH + 4 each).
STACK = 64


@numba.njit(cache=True, inline="always")
def _cos_sin(q):
    """(cos q, sin q) by range reduction to r = q − k·π/2, |r| ≤ π/4, and the Taylor series of both to r¹⁸
    (the first term left out is below 10⁻¹⁹); branch-free in the quadrant: about ten times cheaper than libm's
    sin and cos."""
    k = np.floor(q * (2.0 / np.pi) + 0.5)
    r = (q - k * PIO2_HI) - k * PIO2_LO
    r2 = r * r
    s = r * (1.0 + r2 * (-1.0 / 6.0 + r2 * (1.0 / 120.0 + r2 * (-1.0 / 5040.0 + r2 * (1.0 / 362880.0 + r2 * (
        -1.0 / 39916800.0 + r2 * (1.0 / 6227020800.0 + r2 * (-1.0 / 1307674368000.0 + r2 * (
            1.0 / 355687428096000.0)))))))))
    c = 1.0 + r2 * (-0.5 + r2 * (1.0 / 24.0 + r2 * (-1.0 / 720.0 + r2 * (1.0 / 40320.0 + r2 * (
        -1.0 / 3628800.0 + r2 * (1.0 / 479001600.0 + r2 * (-1.0 / 87178291200.0 + r2 * (
            1.0 / 20922789888000.0 + r2 * (-1.0 / 6402373705728000.0)))))))))
    quadrant = int(k) & 3
    x, y = (s, c) if quadrant & 1 else (c, s)
    return (1 - 2 * (((quadrant + 1) >> 1) & 1)) * x, (1 - 2 * ((quadrant >> 1) & 1)) * y


@numba.njit(cache=True, inline="always")
def _link_frames(J, origins, axes, world_height, T):
    """Link frames (7, 12) in the robot's WORLD, the top three rows of each, for pendant joints J (serial
    q3 = J3 + J2), by the URDF chain T_i = T_{i-1}·Trans(o_i)·Rot(ω_i, q_i). Every axis ω_i is ±e_m
    (fit_sphere_model checks it), so the rotation turns the two other columns of T_{i-1} in their plane
    (Modern Robotics eq. 3.51 with ω = ±e_m)."""
    for c in range(12):
        T[0, c] = 0.0
    T[0, 0], T[0, 5], T[0, 10], T[0, 11] = 1.0, 1.0, 1.0, -world_height
    for i in range(6):
        m = 0
        if abs(axes[i, 1]) > abs(axes[i, m]):
            m = 1
        if abs(axes[i, 2]) > abs(axes[i, m]):
            m = 2
        u, v = (m + 1) % 3, (m + 2) % 3
        c, s = _cos_sin(J[i] + (J[1] if i == 2 else 0.0))
        s *= axes[i, m]
        ox, oy, oz = origins[i, 0], origins[i, 1], origins[i, 2]
        for r in range(0, 12, 4):
            a0, a1, a2 = T[i, r], T[i, r + 1], T[i, r + 2]
            T[i + 1, r + 3] = T[i, r + 3] + a0 * ox + a1 * oy + a2 * oz
            T[i + 1, r + m] = T[i, r + m]
            T[i + 1, r + u] = c * T[i, r + u] + s * T[i, r + v]
            T[i + 1, r + v] = c * T[i, r + v] - s * T[i, r + u]


@numba.njit(cache=True, inline="always")
def _compose(A, B, M):
    """M = A·B (rigid 3×4 rows, each (12,))."""
    for r in range(0, 12, 4):
        x, y, z = A[r], A[r + 1], A[r + 2]
        for c in range(4):
            M[r + c] = x * B[c] + y * B[4 + c] + z * B[8 + c]
        M[r + 3] += A[r + 3]


@numba.njit(cache=True, inline="always")
def _relative(A, B, M):
    """M = A⁻¹·B: frame B in frame A (rigid 3×4 rows)."""
    for r in range(3):
        for c in range(3):
            M[4 * r + c] = A[r] * B[c] + A[4 + r] * B[4 + c] + A[8 + r] * B[8 + c]
        M[4 * r + 3] = A[r] * (B[3] - A[3]) + A[4 + r] * (B[7] - A[7]) + A[8 + r] * (B[11] - A[11])


@numba.njit(cache=True, inline="always")
def _shape_distance(kind, size, x, y, z):
    """Signed distance from the point (x, y, z), in its frame, to an obstacle of `kind` and `size` (negative
    inside)."""
    if kind == SPHERE:
        return np.sqrt(x * x + y * y + z * z) - size[0]
    if kind == CYLINDER:
        q0 = np.sqrt(x * x + y * y) - size[0]
        q1 = abs(z) - size[1]
        a, b = max(q0, 0.0), max(q1, 0.0)
        return np.sqrt(a * a + b * b) + min(max(q0, q1), 0.0)
    q0, q1, q2 = abs(x) - size[0], abs(y) - size[1], abs(z) - size[2]
    a, b, c = max(q0, 0.0), max(q1, 0.0), max(q2, 0.0)
    return np.sqrt(a * a + b * b + c * c) + min(max(q0, max(q1, q2)), 0.0)


@numba.njit(cache=True, inline="always")
def _self_distance(M, node, child, root_a, root_b, bound, first, stack):
    """Branch and bound down two trees, body b's placed in body a's link frame by M (below `bound`); the
    stack holds pairs of node indices, flat."""
    best = bound
    stack[0], stack[1] = root_a, root_b
    top = 1
    while top > 0:
        top -= 1
        i, j = stack[2 * top], stack[2 * top + 1]
        x, y, z = node[j, 0], node[j, 1], node[j, 2]
        dx = M[0] * x + M[1] * y + M[2] * z + M[3] - node[i, 0]
        dy = M[4] * x + M[5] * y + M[6] * z + M[7] - node[i, 1]
        dz = M[8] * x + M[9] * y + M[10] * z + M[11] - node[i, 2]
        d = np.sqrt(dx * dx + dy * dy + dz * dz) - node[i, 3] - node[j, 3]
        if d >= best:
            continue
        ci, cj = child[i], child[j]
        if ci < 0 and cj < 0:
            best = d
            if first:
                return best
        elif cj < 0 or (ci >= 0 and node[i, 3] >= node[j, 3]):
            stack[2 * top], stack[2 * top + 1], stack[2 * top + 2], stack[2 * top + 3] = ci, j, ci + 1, j
            top += 2
        else:
            stack[2 * top], stack[2 * top + 1], stack[2 * top + 2], stack[2 * top + 3] = i, cj, i, cj + 1
            top += 2
    return best


@numba.njit(cache=True, inline="always")
def _cell_distance(M, node, child, root_a, kind, size, bound, first, stack):
    """Branch and bound down one tree, placed in the obstacle's frame by M (below `bound`)."""
    best = bound
    stack[0] = root_a
    top = 1
    while top > 0:
        top -= 1
        i = stack[top]
        x, y, z = node[i, 0], node[i, 1], node[i, 2]
        d = _shape_distance(kind, size, M[0] * x + M[1] * y + M[2] * z + M[3], M[4] * x + M[5] * y + M[6] * z + M[7],
                            M[8] * x + M[9] * y + M[10] * z + M[11]) - node[i, 3]
        if d >= best:
            continue
        c = child[i]
        if c < 0:
            best = d
            if first:
                return best
        else:
            stack[top] = c
            stack[top + 1] = c + 1
            top += 2
    return best


@numba.njit(cache=True, inline="always")
def _suffix_distance(T, link, radius, T_obstacle, kind, size):
    """Distance from an obstacle to the sphere about link `link`'s origin of radius ρ (reach of the joint that
    turns that link), which holds every body on that link and beyond whatever the later joints do."""
    px, py, pz = T[link, 3], T[link, 7], T[link, 11]
    x = T_obstacle[0] * px + T_obstacle[1] * py + T_obstacle[2] * pz + T_obstacle[3]
    y = T_obstacle[4] * px + T_obstacle[5] * py + T_obstacle[6] * pz + T_obstacle[7]
    z = T_obstacle[8] * px + T_obstacle[9] * py + T_obstacle[10] * pz + T_obstacle[11]
    return _shape_distance(kind, size, x, y, z) - radius


@numba.njit(cache=True)
def _clearance_one(J, origins, axes, world_height, node, child, root, body_link, obstacle_kind, T_obstacle_world,
                   obstacle_size, pairs, reach, bound, screen, T, M, stack, per_pair):
    """Smallest signed distance over the pairs below `bound` and the pair that has it (branch and bound down
    the sphere trees, every pair searched no farther than the best so far; `bound` and pair −1 when nothing
    is nearer). An obstacle's pairs are culled from the first link whose suffix sphere (_suffix_distance) is
    no nearer than that: the bodies on it and beyond need no tree. With `screen` it is a yes/no test: it returns at the first pair of leaves closer than `bound`
    (a value below it, not the minimum). When `per_pair` has a row per pair, each pair is searched on its
    own, no farther than `bound`, and its distance written there."""
    _link_frames(J, origins, axes, world_height, T)
    n_arm = body_link.shape[0]
    each = per_pair.shape[0] == pairs.shape[0]
    best, best_pair = bound, -1
    culled, culled_from = -1, 7
    for k in range(pairs.shape[0]):
        a, b = pairs[k, 0], pairs[k, 1]
        limit = bound if each else best
        if b < n_arm:
            _relative(T[body_link[a]], T[body_link[b]], M)
            d = _self_distance(M, node, child, root[a], root[b], limit, screen and not each, stack)
        else:
            o, link = b - n_arm, body_link[a]
            if o != culled:
                culled, culled_from = o, 7
            if link >= culled_from or (link >= 1 and _suffix_distance(T, link, reach[link - 1], T_obstacle_world[o],
                                                                      obstacle_kind[o], obstacle_size[o]) >= limit):
                culled_from = min(culled_from, link)
                d = limit
            else:
                _compose(T_obstacle_world[o], T[link], M)
                d = _cell_distance(M, node, child, root[a], obstacle_kind[o], obstacle_size[o], limit,
                                   screen and not each, stack)
        if each:
            per_pair[k] = d
        if d < best:
            best, best_pair = d, k
            if screen and not each:
                break
    return best, best_pair


@numba.njit(cache=True, parallel=True)
def _clearance_batch(J, origins, axes, world_height, node, child, root, body_link, obstacle_kind, T_obstacle_world,
                     obstacle_size, pairs, reach, bound, screen, out, pair):
    """_clearance_one over the rows of J, in chunks spread over the cores."""
    n = J.shape[0]
    chunk = 1024
    for c in numba.prange((n + chunk - 1) // chunk):
        T, M = np.empty((7, 12)), np.empty(12)
        stack = np.empty(2 * STACK, dtype=np.int64)
        none = np.empty(0)
        for k in range(c * chunk, min(n, (c + 1) * chunk)):
            out[k], pair[k] = _clearance_one(J[k], origins, axes, world_height, node, child, root, body_link,
                                             obstacle_kind, T_obstacle_world, obstacle_size, pairs, reach, bound, screen,
                                             T, M, stack, none)


@numba.njit(cache=True)
def _clearance_serial(J, origins, axes, world_height, node, child, root, body_link, obstacle_kind, T_obstacle_world,
                      obstacle_size, pairs, reach, bound, screen, out, pair, per_pair):
    """_clearance_batch on one thread (small batches, where starting threads costs more than it saves); with a
    (N, P) `per_pair` every pair's distance."""
    T, M = np.empty((7, 12)), np.empty(12)
    stack = np.empty(2 * STACK, dtype=np.int64)
    for k in range(J.shape[0]):
        out[k], pair[k] = _clearance_one(J[k], origins, axes, world_height, node, child, root, body_link,
                                         obstacle_kind, T_obstacle_world, obstacle_size, pairs, reach, bound, screen, T, M,
                                         stack, per_pair[k])


def sphere_clearance(model: SphereModel, J, stop_below: float = -np.inf, parallel: bool | None = None
                     ) -> tuple[np.ndarray, np.ndarray]:
    """(clearance (N,) m, pair index (N,) in the CollisionModel's pairs) of the approximate model for pendant
    joints J (N, 6); never more than the exact clearance of those pairs. With `stop_below` each row is a yes/no
    screen: a value below it at the first pair of spheres closer than that, else `stop_below` itself (pair
    −1). Batches of PARALLEL_FROM rows or more are spread over the cores unless `parallel` says otherwise."""
    J = np.ascontiguousarray(np.atleast_2d(np.asarray(J, dtype=float)))
    out = np.empty(len(J))
    pair = np.empty(len(J), dtype=np.int64)
    if len(model.pairs) == 0:
        out[:], pair[:] = np.inf, -1
        return out, pair
    screen = bool(np.isfinite(stop_below))
    bound = float(stop_below) if screen else np.inf
    if not (len(J) >= PARALLEL_FROM if parallel is None else parallel):
        _clearance_serial(J, *model.args(), bound, screen, out, pair, np.empty((len(J), 0)))
    else:
        _clearance_batch(J, *model.args(), bound, screen, out, pair)
    return out, np.where(pair >= 0, model.pair_id[np.maximum(pair, 0)], -1)


def sphere_clearance_capped(model: SphereModel, J, cap: float) -> tuple[np.ndarray, np.ndarray]:
    """sphere_clearance (N,), (N,) searched no farther than `cap`: the minimum where it is below the cap, the
    cap itself (pair −1) where nothing is nearer."""
    J = np.ascontiguousarray(np.atleast_2d(np.asarray(J, dtype=float)))
    out, pair = np.empty(len(J)), np.empty(len(J), dtype=np.int64)
    if len(model.pairs) == 0:
        out[:], pair[:] = np.inf, -1
        return out, pair
    _clearance_serial(J, *model.args(), float(cap), False, out, pair, np.empty((len(J), 0)))
    return out, np.where(pair >= 0, model.pair_id[np.maximum(pair, 0)], -1)


def sphere_pair_clearance(model: SphereModel, J, cap: float = np.inf) -> np.ndarray:
    """Every screened pair's sphere clearance (P,) at one joint vector, in the order of `model.pair_id`, each
    searched no farther than `cap` (a pair at the cap is at least that far)."""
    J = np.ascontiguousarray(np.asarray(J, dtype=float).reshape(1, 6))
    per_pair = np.empty((1, len(model.pairs)))
    _clearance_serial(J, *model.args(), float(cap), False, np.empty(1), np.empty(1, dtype=np.int64), per_pair)
    return per_pair[0]


@numba.njit(cache=True)
def _frames_of(J, origins, axes, world_height, T):
    _link_frames(J, origins, axes, world_height, T)


def link_frames_compiled(model: SphereModel, J) -> np.ndarray:
    """The compiled kernel's link frames (7, 4, 4) for one pendant joint vector (checked against FK in tests)."""
    T = np.empty((7, 12))
    _frames_of(np.asarray(J, dtype=float), model.origins, model.axes, model.world_height, T)
    return np.concatenate([T.reshape(7, 3, 4), np.tile([0.0, 0.0, 0.0, 1.0], (7, 1, 1))], axis=1)


def world_spheres(model: SphereModel, J) -> tuple[np.ndarray, np.ndarray]:
    """The leaf spheres' centres (S, 3) in the robot's WORLD and radii (S,) at one joint vector (for drawing)."""
    T = link_frames_compiled(model, J)
    owner = np.zeros(len(model.node), dtype=np.int64)
    bounds = list(model.root) + [len(model.node)]
    for b in range(model.n_arm):
        owner[bounds[b]:bounds[b + 1]] = model.body_link[b]
    leaves = np.flatnonzero(model.child < 0)
    link = owner[leaves]
    centres = np.einsum("sij,sj->si", T[link, :3, :3], model.centre[leaves]) + T[link, :3, 3]
    return centres, model.radius[leaves]


@numba.njit(cache=True)
def _advance(J_a, J_b, pair_reach, margin, max_steps, origins, axes, world_height, node, child, root, body_link,
             obstacle_kind, T_obstacle_world, obstacle_size, pairs, T, M, stack, J, lever, until, last):
    """Conservative advancement along J_a → J_b, pair by pair. Pair k's distance changes by at most δ_k·Δs over
    a step Δs, with δ_k = Σ_i pair_reach[k, i]·|Δq_i| (the joints that move its bodies relative to each
    other). A pair at d_k at s is clear until s + (d_k − margin) / δ_k; the arm is placed at the earliest such
    end and only the pairs whose certificates end there are measured again, so far pairs are measured once.
    True when every certificate reaches s = 1; False at a pair closer than the margin + ADVANCE_TOLERANCE_M
    (so that a segment grazing the margin is refused in a bounded number of steps rather than approached ever
    more slowly), or after max_steps placements. Each pair is searched no farther than it takes to allow twice
    its last step (a pair at that cap allows that step), so its far branches are never opened."""
    n_pairs, n_arm = pairs.shape[0], body_link.shape[0]
    for k in range(n_pairs):
        lever[k] = 0.0
        for i in range(6):
            dq = J_b[i] - J_a[i] + ((J_b[1] - J_a[1]) if i == 2 else 0.0)
            lever[k] += pair_reach[k, i] * abs(dq)
        until[k] = 0.0
        last[k] = 1.0 / 64.0
    refuse = margin + ADVANCE_TOLERANCE_M
    for _ in range(max_steps):
        s = 1.0
        for k in range(n_pairs):
            s = min(s, until[k])
        if s >= 1.0:
            return True
        for i in range(6):
            J[i] = J_a[i] + s * (J_b[i] - J_a[i])
        _link_frames(J, origins, axes, world_height, T)
        for k in range(n_pairs):
            if until[k] > s:
                continue
            cap = refuse + lever[k] * min(1.0 - s, 2.0 * last[k])
            a, b = pairs[k, 0], pairs[k, 1]
            if b < n_arm:
                _relative(T[body_link[a]], T[body_link[b]], M)
                d = _self_distance(M, node, child, root[a], root[b], cap, False, stack)
            else:
                _compose(T_obstacle_world[b - n_arm], T[body_link[a]], M)
                d = _cell_distance(M, node, child, root[a], obstacle_kind[b - n_arm], obstacle_size[b - n_arm], cap,
                                   False, stack)
            if d < refuse:
                return False
            last[k] = max((d - margin) / lever[k], 1e-9) if lever[k] > 0.0 else 1.0
            until[k] = s + last[k]
    return False


@numba.njit(cache=True)
def _first_clear_via(J_a, J_b, vias, pair_reach, margin, max_steps, origins, axes, world_height, node, child, root,
                     body_link, obstacle_kind, T_obstacle_world, obstacle_size, pairs, reach):
    """Index of the first via v with J_a → v → J_b clear (conservative advancement), −1 when none is."""
    T, M, J = np.empty((7, 12)), np.empty(12), np.empty(6)
    stack = np.empty(2 * STACK, dtype=np.int64)
    lever, until, last = np.empty(pairs.shape[0]), np.empty(pairs.shape[0]), np.empty(pairs.shape[0])
    for k in range(vias.shape[0]):
        if _advance(J_a, vias[k], pair_reach, margin, max_steps, origins, axes, world_height, node, child, root,
                    body_link, obstacle_kind, T_obstacle_world, obstacle_size, pairs, T, M, stack, J, lever, until,
                    last) \
                and _advance(vias[k], J_b, pair_reach, margin, max_steps, origins, axes, world_height, node, child,
                             root, body_link, obstacle_kind, T_obstacle_world, obstacle_size, pairs, T, M, stack, J,
                             lever, until, last):
            return k
    return -1


#: Conservative advancement gives up after this many placements along one segment (it is then "not clear").
MAX_ADVANCE_STEPS = 2000


def segment_clear_advancing(model: SphereModel, J_a, J_b, margin: float) -> bool:
    """True when the spheres keep `margin` all along the joint-space segment J_a → J_b (conservative
    advancement: a certificate with as few placements as the free space allows)."""
    vias = np.ascontiguousarray(np.asarray(J_b, float).reshape(1, 6))
    J_a = np.ascontiguousarray(np.asarray(J_a, float))
    return first_clear_via(model, J_a, J_a, vias, margin) == 0


def first_clear_via(model: SphereModel, J_a, J_b, vias, margin: float) -> int:
    """Index of the first of `vias` (K, 6) through which J_a → via → J_b is clear on the spheres, −1 if none."""
    return int(_first_clear_via(np.ascontiguousarray(J_a, dtype=float), np.ascontiguousarray(J_b, dtype=float),
                                np.ascontiguousarray(vias, dtype=float), model.pair_reach, float(margin),
                                MAX_ADVANCE_STEPS, *model.args()))


@numba.njit(cache=True)
def _point_at(path, n, cum, s, out):
    """Segment index and configuration (into `out`) at δ-length s along the first n rows of `path`."""
    i = 0
    while i < n - 1 and cum[i + 1] < s:
        i += 1
    i = min(i, n - 2)
    length = cum[i + 1] - cum[i]
    f = 0.0 if length == 0.0 else (s - cum[i]) / length
    for j in range(6):
        out[j] = path[i, j] + f * (path[i + 1, j] - path[i, j])
    return i


@numba.njit(cache=True)
def _shortcut(path, picks, patience, pair_reach, margin, max_steps, origins, axes, world_height, node, child, root,
              body_link, obstacle_kind, T_obstacle_world, obstacle_size, pairs, reach):
    """Random shortcuts (Geraerts & Overmars 2007): for each row (a, b) of `picks` (uniform in [0, 1)), the
    points at δ-lengths a·L and b·L along the path are joined straight when conservative advancement clears
    the segment; stops after `patience` refusals in a row. Returns the new path's rows."""
    T, M, J = np.empty((7, 12)), np.empty(12), np.empty(6)
    stack = np.empty(2 * STACK, dtype=np.int64)
    lever, until, last = np.empty(pairs.shape[0]), np.empty(pairs.shape[0]), np.empty(pairs.shape[0])
    size = path.shape[0] + picks.shape[0] + 1
    buf, tmp = np.empty((size, 6)), np.empty((size, 6))
    n = path.shape[0]
    buf[:n] = path
    cum = np.empty(size)
    qa, qb = np.empty(6), np.empty(6)
    misses = 0
    for r in range(picks.shape[0]):
        if n < 3 or misses >= patience:
            break
        cum[0] = 0.0
        for i in range(n - 1):
            step = 0.0
            for j in range(6):
                dq = buf[i + 1, j] - buf[i, j] + ((buf[i + 1, 1] - buf[i, 1]) if j == 2 else 0.0)
                step += abs(dq) * reach[j]
            cum[i + 1] = cum[i] + step
        a, b = picks[r, 0] * cum[n - 1], picks[r, 1] * cum[n - 1]
        if b < a:
            a, b = b, a
        ia = _point_at(buf, n, cum, a, qa)
        ib = _point_at(buf, n, cum, b, qb)
        if ib <= ia:
            continue
        if not _advance(qa, qb, pair_reach, margin, max_steps, origins, axes, world_height, node, child, root,
                        body_link, obstacle_kind, T_obstacle_world, obstacle_size, pairs, T, M, stack, J, lever, until,
                        last):
            misses += 1
            continue
        m = 0
        for i in range(ia + 1):
            tmp[m] = buf[i]
            m += 1
        tmp[m] = qa
        tmp[m + 1] = qb
        m += 2
        for i in range(ib + 1, n):
            tmp[m] = buf[i]
            m += 1
        n = 0
        for i in range(m):
            if i > 0 and np.max(np.abs(tmp[i] - buf[n - 1])) <= 1e-12:
                continue
            buf[n] = tmp[i]
            n += 1
        misses = 0
    return buf[:n].copy()


def shortcut_path(model: SphereModel, path, picks, margin: float, patience: int) -> np.ndarray:
    """`_shortcut` on the model: the path (K, 6) shortened by the straight joins in `picks` (R, 2) that keep
    `margin` on the spheres."""
    return _shortcut(np.ascontiguousarray(path, dtype=float), np.ascontiguousarray(picks, dtype=float),
                     int(patience), model.pair_reach, float(margin), MAX_ADVANCE_STEPS, *model.args())


@numba.njit(cache=True)
def _screen_path(J, cum, threshold, cap, origins, axes, world_height, node, child, root, body_link, obstacle_kind,
                 T_obstacle_world, obstacle_size, pairs, reach, lower, pair, measured):
    """Lower bounds of the sphere clearance at every sample of a path (J (N, 6), cum (N,) its δ-length): a
    sample is measured (searched no farther than `cap`), and the samples after it that lie within d − threshold
    of it are given d − (their δ-distance) ≥ threshold unmeasured (no pair's distance changes faster than δ)."""
    T, M = np.empty((7, 12)), np.empty(12)
    stack = np.empty(2 * STACK, dtype=np.int64)
    none = np.empty(0)
    n = J.shape[0]
    k = 0
    while k < n:
        d, pair[k] = _clearance_one(J[k], origins, axes, world_height, node, child, root, body_link, obstacle_kind,
                                    T_obstacle_world, obstacle_size, pairs, reach, cap, False, T, M, stack, none)
        lower[k], measured[k] = d, True
        j = k + 1
        while j < n and cum[j] - cum[k] <= d - threshold:
            lower[j], pair[j], measured[j] = d - (cum[j] - cum[k]), -1, False
            j += 1
        k = j


def screen_path(model: SphereModel, J, cum, threshold: float, cap: float
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(lower bound (N,) of the clearance at each sample, its pair (N,) in the CollisionModel's pairs (−1 where
    not measured or nothing is below `cap`), measured (N,) bool) along the samples J (N, 6) of a path whose
    δ-length at each sample is `cum`: every bound below `threshold` is the spheres' own, every other at least
    `threshold`."""
    J = np.ascontiguousarray(np.atleast_2d(np.asarray(J, dtype=float)))
    lower, pair, measured = np.empty(len(J)), np.full(len(J), -1, dtype=np.int64), np.zeros(len(J), dtype=bool)
    if len(model.pairs) == 0:
        lower[:] = np.inf
        return lower, pair, measured
    _screen_path(J, np.ascontiguousarray(cum, dtype=float), float(threshold), float(cap), *model.args(), lower, pair,
                 measured)
    return lower, np.where(pair >= 0, model.pair_id[np.maximum(pair, 0)], -1), measured
