# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
The placement search space as a tree (thesis 2.5 and 3.4, Haustein et al. 2019).

Level one holds the scene's horizontal regions, each with the whole yaw range [-pi, pi). A child
takes one of the four quadrants of its parent's points - split by the signs of their coordinates
along the region's two principal axes about the parent's centroid (thesis Fig. 3.12) - and one of
k equal parts of its parent's yaw interval, so a node has up to 4 k children. Splitting stops at
a resolution: a node whose yaw interval or spatial extent is at most the configured resolution,
or that holds too few points, is a leaf. Children are created lazily in random order.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numba
import numpy as np

from placing_planner.validation import check_int, check_number

__all__ = ['SearchTreeConfig', 'SearchNode', 'SearchSpace', 'Lattice', 'sample_many']


@dataclass(frozen=True)
class SearchTreeConfig:
    """
    Search tree settings.

    yaw_splits: k parts per level [1]; yaw_resolution: a node with a yaw interval this narrow
    is a leaf [rad] (2 pi / 256: four levels of k = 4, as Haustein et al.);
    position_resolution: a node whose points span at most this along both axes is a leaf [m];
    min_points: a node with fewer points is a leaf [1];
    position_jitter: a sample is a random point of its leaf moved uniformly within this radius,
    about half the cloud's spacing, so samples are not tied to the pixel grid [m];
    cell_step [m], cell_yaws [1]: the resolution at which the search accounts for what it has
    refuted (Lattice): a cell is cell_step x cell_step of the world grid holding points of a
    region, times 2 pi / cell_yaws of yaw; NO_PLACEMENT needs every cell refuted.
    """

    yaw_splits: int = 4
    yaw_resolution: float = 2 * math.pi / 256
    position_resolution: float = 0.02
    min_points: int = 4
    position_jitter: float = 0.003
    cell_step: float = 0.01
    cell_yaws: int = 32

    def __post_init__(self) -> None:
        """Validate and normalise the fields."""
        object.__setattr__(self, 'yaw_splits', check_int('yaw_splits', self.yaw_splits, 1, 64))
        object.__setattr__(self, 'yaw_resolution', check_number(
            'yaw_resolution', self.yaw_resolution, 0.0, 2 * math.pi, low_open=True))
        object.__setattr__(self, 'position_resolution', check_number(
            'position_resolution', self.position_resolution, 0.0, 1.0, low_open=True))
        object.__setattr__(self, 'min_points', check_int('min_points', self.min_points, 1))
        object.__setattr__(self, 'position_jitter', check_number(
            'position_jitter', self.position_jitter, 0.0, 0.05))
        object.__setattr__(self, 'cell_step', check_number('cell_step', self.cell_step, 0.0,
                                                           0.5, low_open=True))
        object.__setattr__(self, 'cell_yaws', check_int('cell_yaws', self.cell_yaws, 1, 4096))


class _Cell:
    """Points of one node of the spatial quadtree and their split (cached by quadrant path)."""

    __slots__ = ('indices', 'extent', 'quadrants')

    def __init__(self, indices: np.ndarray, extent: float) -> None:
        """Initialise; see the class docstring."""
        self.indices = indices
        self.extent = extent
        self.quadrants = None


class SearchNode:
    """
    A node of the search tree.

    region (index into the scene's regions, -1 at the root), quadrant path, yaw interval
    [yaw_low, yaw_high) [rad], and the MCTS statistics (visits, reward sum).
    """

    __slots__ = ('region', 'path', 'yaw_low', 'yaw_high', 'depth', 'parent', 'children',
                 'untried', 'visits', 'reward', 'leaf', 'cell')

    def __init__(self, region: int, path: tuple, yaw_low: float, yaw_high: float, depth: int,
                 parent: SearchNode | None, cell: _Cell | None, leaf: bool) -> None:
        """Initialise; see the class docstring."""
        self.region = region
        self.path = path
        self.yaw_low = yaw_low
        self.yaw_high = yaw_high
        self.depth = depth
        self.parent = parent
        self.children = []
        self.untried = None
        self.visits = 0
        self.reward = 0.0
        self.leaf = leaf
        self.cell = cell

    @property
    def point_count(self) -> int:
        """Support points in this node (0 at the root)."""
        return 0 if self.cell is None else len(self.cell.indices)


class SearchSpace:
    """
    The tree over a scene's regions.

    regions: tuple of Region (their point_indices index support_points (P, 3), world frame);
    regions without points are left out.
    """

    def __init__(self, regions: tuple, support_points: np.ndarray,
                 config: SearchTreeConfig = SearchTreeConfig()) -> None:
        """Initialise; see the class docstring."""
        self.config = config
        self.regions = tuple(regions)
        self.points = np.asarray(support_points, dtype=np.float64)
        self._axes = []
        self._cells = {}
        for index, region in enumerate(self.regions):
            self._axes.append(_axes(region, self.points))
            ids = np.asarray(region.point_indices, dtype=np.int64)
            if len(ids):
                self._cells[(index,)] = self._make_cell(index, ids)
        self.root = SearchNode(-1, (), -math.pi, math.pi, 0, None, None, False)
        self.region_indices = tuple(i for i in range(len(self.regions)) if (i,) in self._cells)
        self.closed = set()
        self.region_priority = None

    def set_region_priority(self, priority) -> None:
        """Open the root's region children in decreasing priority (R,) instead of randomly."""
        self.region_priority = None if priority is None else np.asarray(priority, float)

    def close_region(self, region: int) -> None:
        """Exclude a region from the search (e.g. it cannot improve the objective)."""
        self.closed.add(int(region))

    def is_open(self, node: SearchNode) -> bool:
        """Return False for nodes of closed regions."""
        return node.region not in self.closed

    def _make_cell(self, region: int, ids: np.ndarray) -> _Cell:
        coords = self._coords(region, ids)
        extent = float(np.max(coords.max(axis=1) - coords.min(axis=1))) if len(ids) else 0.0
        return _Cell(ids, extent)

    def _coords(self, region: int, ids: np.ndarray) -> np.ndarray:
        """Return (2, M) the points' coordinates along the region's axes (rows contiguous)."""
        return self._axes[region] @ self.points.take(ids, axis=0)[:, :2].T

    def _quadrants(self, region: int, path: tuple) -> list:
        """Return the non-empty (quadrant, cell) splits of the cell at (region, path)."""
        cell = self._cells[(region, *path)]
        if cell.quadrants is None:
            ids = cell.indices
            coords = self._coords(region, ids)
            signs = coords >= coords.mean(axis=1, keepdims=True)
            codes = signs[0].astype(np.int64) + 2 * signs[1].astype(np.int64)
            quadrants = []
            for quadrant in range(4):
                child_ids = ids[codes == quadrant]
                if len(child_ids):
                    key = (region, *path, quadrant)
                    if key not in self._cells:
                        self._cells[key] = self._make_cell(region, child_ids)
                    quadrants.append(quadrant)
            cell.quadrants = quadrants
        return cell.quadrants

    def _is_leaf(self, cell: _Cell, yaw_width: float) -> bool:
        config = self.config
        return (yaw_width <= config.yaw_resolution * (1 + 1e-6)
                or cell.extent <= config.position_resolution
                or len(cell.indices) < config.min_points)

    def child_keys(self, node: SearchNode) -> list:
        """
        Return every possible child key of node.

        Region indices at the root, else (quadrant, yaw part) pairs; empty for a leaf.
        """
        if node.region < 0:
            return [i for i in self.region_indices if i not in self.closed]
        if node.leaf:
            return []
        quadrants = self._quadrants(node.region, node.path)
        return [(q, j) for q in quadrants for j in range(self.config.yaw_splits)]

    def make_child(self, node: SearchNode, key) -> SearchNode:
        """Build (without attaching) node's child for key."""
        if node.region < 0:
            cell = self._cells[(key,)]
            return SearchNode(key, (), -math.pi, math.pi, 1, node, cell,
                              self._is_leaf(cell, 2 * math.pi))
        quadrant, part = key
        path = (*node.path, quadrant)
        cell = self._cells[(node.region, *path)]
        width = (node.yaw_high - node.yaw_low) / self.config.yaw_splits
        low = node.yaw_low + part * width
        return SearchNode(node.region, path, low, low + width, node.depth + 1, node, cell,
                          self._is_leaf(cell, width))

    def possible_children(self, node: SearchNode) -> int:
        """Return the number of open children node can have."""
        return len(self.child_keys(node))

    def open_children(self, node: SearchNode) -> list:
        """Return node's attached children that belong to open regions."""
        if node.region < 0 and self.closed:
            return [child for child in node.children if child.region not in self.closed]
        return node.children

    def _untried(self, node: SearchNode, rng: np.random.Generator) -> list:
        if node.untried is None:
            keys = self.child_keys(node)
            order = rng.permutation(len(keys))
            if node.region < 0 and self.region_priority is not None:
                # Most promising region last (popped first); ties keep the random order.
                order = sorted(order, key=lambda i: self.region_priority[keys[i]])
            node.untried = [keys[i] for i in order]
        return node.untried

    def next_region_weight(self, root: SearchNode, rng: np.random.Generator,
                           weights: np.ndarray) -> float:
        """Return weights[r] of the region the root would open next (0 when none is left)."""
        untried = self._untried(root, rng)
        while untried and untried[-1] in self.closed:
            untried.pop()
        return float(weights[untried[-1]]) if untried else 0.0

    def add_child(self, node: SearchNode, rng: np.random.Generator) -> SearchNode:
        """Attach node's next untried child (random order) and return it."""
        key = self._untried(node, rng).pop()
        while node.region < 0 and key in self.closed:
            key = node.untried.pop()
        child = self.make_child(node, key)
        node.children.append(child)
        return child

    def random_leaf(self, node: SearchNode, rng: np.random.Generator) -> SearchNode:
        """Descend from node through random children to a leaf (nothing is attached)."""
        while not node.leaf:
            keys = self.child_keys(node)
            node = self.make_child(node, keys[int(rng.integers(len(keys)))])
        return node

    def sample(self, leaf: SearchNode, rng: np.random.Generator) -> tuple:
        """Return (region index, x [m], y [m], yaw [rad]) drawn from leaf."""
        ids = leaf.cell.indices
        point = self.points[ids[int(rng.integers(len(ids)))]]
        jitter = self.config.position_jitter
        x, y = float(point[0]), float(point[1])
        if jitter > 0:
            radius = jitter * math.sqrt(rng.random())
            angle = rng.uniform(-math.pi, math.pi)
            x += radius * math.cos(angle)
            y += radius * math.sin(angle)
        yaw = float(rng.uniform(leaf.yaw_low, leaf.yaw_high))
        return leaf.region, x, y, yaw


def sample_many(space: SearchSpace, node: SearchNode, count: int,
                rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """
    Return count placements (x, y [m], yaw [rad], each (count,)) drawn from node's subtree.

    Each is a random point of the node (moved within position_jitter, as SearchSpace.sample)
    and a yaw uniform in its interval: a rollout to a random leaf weighted by its points, for
    a whole batch at once.
    """
    ids = node.cell.indices
    points = space.points[ids[rng.integers(len(ids), size=count)]]
    x, y = points[:, 0].copy(), points[:, 1].copy()
    jitter = space.config.position_jitter
    if jitter > 0:
        radius = jitter * np.sqrt(rng.random(count))
        angle = rng.uniform(-math.pi, math.pi, count)
        x += radius * np.cos(angle)
        y += radius * np.sin(angle)
    return x, y, rng.uniform(node.yaw_low, node.yaw_high, count)


def _axes(region, points: np.ndarray) -> np.ndarray:
    """Return the region's (2, 2) horizontal principal axes (rows: major, minor)."""
    major = np.asarray(region.major_axis, dtype=np.float64)[:2]
    minor = np.asarray(region.minor_axis, dtype=np.float64)[:2]
    if np.linalg.norm(major) > 0.5 and np.linalg.norm(minor) > 0.5:
        return np.stack([major / np.linalg.norm(major), minor / np.linalg.norm(minor)])
    ids = np.asarray(region.point_indices, dtype=np.int64)
    if len(ids) < 2:
        return np.eye(2)
    xy = points[ids, :2] - points[ids, :2].mean(axis=0)
    _, vectors = np.linalg.eigh(xy.T @ xy)
    return vectors[:, ::-1].T


# Grid cell (i, j) as one sortable key: (i + _KEY_OFFSET) * _KEY_SPAN + j + _KEY_OFFSET, so
# that keys sort as the cells do lexicographically (|i|, |j| < 2^20 steps).
_KEY_OFFSET = 1 << 20
_KEY_SPAN = 1 << 21


def _cell_keys(x: np.ndarray, y: np.ndarray, step: float) -> np.ndarray:
    """Return (N,) int64 keys of the world grid cells [step m] holding N points x, y [m]."""
    i = np.rint(x / step).astype(np.int64) + _KEY_OFFSET
    j = np.rint(y / step).astype(np.int64) + _KEY_OFFSET
    return i * _KEY_SPAN + j


def _unique_cell_keys(x: np.ndarray, y: np.ndarray, step: float) -> np.ndarray:
    """
    Return the sorted distinct keys of the cells holding N points x, y [m] (np.unique's).

    By a pass over a dense grid of the points' cells where it is at most 8 N cells (a region
    is compact), else by sorting.
    """
    i = np.rint(x / step).astype(np.int64)
    j = np.rint(y / step).astype(np.int64)
    if not len(i):
        return np.zeros(0, dtype=np.int64)
    rows = int(i.max() - i.min()) + 1
    cols = int(j.max() - j.min()) + 1
    if rows * cols > 8 * len(i) + 64:
        return np.unique(_cell_keys(x, y, step))
    return _dense_cell_keys(i, j, int(i.min()), int(j.min()), rows, cols, _KEY_OFFSET,
                            _KEY_SPAN)


@numba.njit(cache=True, nogil=True)
def _dense_cell_keys(i, j, i0, j0, rows, cols, offset, span):
    """Return the sorted distinct keys of the cells (i, j) (N,) in the grid from (i0, j0)."""
    seen = np.zeros((rows, cols), dtype=np.bool_)
    count = 0
    for k in range(i.shape[0]):
        if not seen[i[k] - i0, j[k] - j0]:
            seen[i[k] - i0, j[k] - j0] = True
            count += 1
    out = np.empty(count, dtype=np.int64)
    n = 0
    for a in range(rows):
        for b in range(cols):
            if seen[a, b]:
                out[n] = (a + i0 + offset) * span + b + j0 + offset
                n += 1
    return out


def _key_cells(keys: np.ndarray) -> np.ndarray:
    """Return (N, 2) int64 grid cells (i, j) of keys (N,)."""
    return np.column_stack([keys // _KEY_SPAN - _KEY_OFFSET, keys % _KEY_SPAN - _KEY_OFFSET])


def load_kernels() -> None:
    """Load the compiled kernels (from numba's cache, else compile them) before a search."""
    _shuffle_forward(np.arange(2), 0, np.ones(1, dtype=np.int64))
    _dense_cell_keys(np.zeros(1, dtype=np.int64), np.zeros(1, dtype=np.int64), 0, 0, 1, 1,
                     _KEY_OFFSET, _KEY_SPAN)


@numba.njit(cache=True, nogil=True)
def _shuffle_forward(order, start, draws):
    """Swap order[start + k] with order[draws[k]] for k = 0, 1, ... (Fisher-Yates steps)."""
    for k in range(draws.shape[0]):
        i, j = start + k, draws[k]
        order[i], order[j] = order[j], order[i]


class Lattice:
    """
    The search space's cells: (region, world grid cell of step [m], yaw cell of 2 pi / yaws).

    A cell is centred on a node of the world grid (i step, j step) and on a yaw -pi + k 2 pi /
    yaws (so the grid includes yaw 0 and the axis-aligned orientations); a region holds the
    cells whose square contains at least one of its points (support_points (P, 3), world
    frame), as the exhaustive grid baseline does. Each cell is OPEN until the check at its
    centre refutes it (REFUTED) or finds a feasible placement (FEASIBLE), or its region is
    pruned by the objective bound (PRUNED); a sample elsewhere in the cell may mark it FEASIBLE,
    never REFUTED. The sweep visits the regions in turns (decreasing priority within a round),
    the cells of a region in a random order drawn from rng.
    """

    OPEN, REFUTED, FEASIBLE, PRUNED = 0, 1, 2, 3

    def __init__(self, regions: tuple, support_points: np.ndarray, step: float, yaws: int,
                 rng: np.random.Generator, priority=None) -> None:
        """Initialise; see the class docstring."""
        points = np.asarray(support_points, dtype=np.float64)
        self.step, self.yaws = float(step), int(yaws)
        self._keys, self._centres, offsets = [], [], [0]
        for region in regions:
            ids = np.asarray(region.point_indices, dtype=np.int64)
            keys = _unique_cell_keys(points[ids, 0], points[ids, 1], self.step)
            self._keys.append(keys)
            self._centres.append(_key_cells(keys) * self.step)
            offsets.append(offsets[-1] + len(keys) * self.yaws)
        self.offsets = np.asarray(offsets)
        self.state = np.zeros(int(self.offsets[-1]), dtype=np.int8)
        order = list(range(len(regions)))
        if priority is not None:
            priority = np.asarray(priority, dtype=np.float64)
            order.sort(key=lambda r: -priority[r])
        # [region, its sweep order (shuffled up to `ready`), cursor, ready]
        self._queue = [[r, np.arange(int(self.offsets[r + 1] - self.offsets[r])), 0, 0]
                       for r in order if self.offsets[r + 1] > self.offsets[r]]
        self._rng = rng
        self._turn = 0

    @property
    def size(self) -> int:
        """Return the number of cells."""
        return len(self.state)

    def index(self, region: int, x: float, y: float, yaw: float) -> int:
        """Return the cell of a placement, or -1 when (x, y) lies in none of region's cells."""
        return int(self._cells(region, np.array([x]), np.array([y]), np.array([yaw]))[0])

    def states(self, region: int, x: np.ndarray, y: np.ndarray, yaw: np.ndarray) -> np.ndarray:
        """Return (N,) the states of the cells of N placements on region (-1: in no cell)."""
        cells = self._cells(region, x, y, yaw)
        out = np.full(len(cells), -1, dtype=np.int64)
        found = cells >= 0
        out[found] = self.state[cells[found]]
        return out

    def _cells(self, region: int, x: np.ndarray, y: np.ndarray, yaw: np.ndarray) -> np.ndarray:
        """Return (N,) the cells of N placements on region (-1: in none of its cells)."""
        keys = self._keys[region]
        wanted = _cell_keys(np.asarray(x, dtype=np.float64).reshape(-1),
                            np.asarray(y, dtype=np.float64).reshape(-1), self.step)
        local = np.minimum(np.searchsorted(keys, wanted), max(0, len(keys) - 1))
        hit = keys[local] == wanted if len(keys) else np.zeros(len(wanted), bool)
        parts = np.rint((np.asarray(yaw, dtype=np.float64).reshape(-1) + math.pi)
                        / (2 * math.pi) * self.yaws).astype(np.int64) % self.yaws
        return np.where(hit, self.offsets[region] + local * self.yaws + parts, -1)

    def mark(self, index: int, state: int) -> None:
        """Set an OPEN cell's state (a FEASIBLE cell stays FEASIBLE)."""
        if index >= 0 and self.state[index] in (self.OPEN, self.REFUTED):
            if self.state[index] == self.OPEN or state == self.FEASIBLE:
                self.state[index] = state

    def refute(self, cells: np.ndarray) -> None:
        """Mark the OPEN ones of cells (M,) REFUTED."""
        cells = np.asarray(cells, dtype=np.int64)
        cells = cells[cells >= 0]
        states = self.state[cells]
        self.state[cells[states == self.OPEN]] = self.REFUTED

    def prune(self, region: int) -> None:
        """Mark the OPEN cells of region PRUNED."""
        cells = self.state[self.offsets[region]:self.offsets[region + 1]]
        cells[cells == self.OPEN] = self.PRUNED

    def covered(self) -> float:
        """Share of cells no longer OPEN [1] (1 for an empty lattice)."""
        return 1.0 - float(np.count_nonzero(self.state == self.OPEN)) / max(1, self.size)

    def exhausted(self) -> bool:
        """Return True when no cell is OPEN."""
        return not np.any(self.state == self.OPEN)

    def _open_after(self, entry: list, count: int) -> np.ndarray:
        """
        Return up to count OPEN cells of entry's region from its cursor on; move the cursor.

        The sweep order is a Fisher-Yates shuffle drawn as far as it is read (a uniformly
        random order, without drawing all of a large region's cells for its first chunk).
        """
        region, order, cursor, ready = entry
        base = int(self.offsets[region])
        found = []
        while cursor < len(order) and count > 0:
            end = min(len(order), cursor + 2 * count)
            if end > ready:
                _shuffle_forward(order, ready, self._rng.integers(np.arange(ready, end),
                                                                  len(order)))
                ready = entry[3] = end
            cells = base + order[cursor:end]
            hits = np.flatnonzero(self.state[cells] == self.OPEN)[:count]
            found.append(cells[hits])
            count -= len(hits)
            cursor = cursor + int(hits[-1]) + 1 if count == 0 else end
        entry[2] = cursor
        return np.concatenate(found) if found else np.zeros(0, dtype=np.int64)

    def next_open(self, count: int, skip=frozenset()) -> tuple:
        """
        Return up to count OPEN cells in sweep order: (region, cells (M,), x, y, yaw (M,)).

        All from one region; the regions take turns, in decreasing priority (one chunk each per
        round), so that a large region early in the order does not hold back the others;
        regions in skip are passed over (their cells stay OPEN); region -1 when none is left.
        x, y: the cells' centres [m]; yaw: the yaw cells' centres [rad] in [-pi, pi).
        """
        passed = 0
        while self._queue:
            self._turn %= len(self._queue)
            entry = self._queue[self._turn]
            region = entry[0]
            if region in skip:
                passed += 1
                if passed >= len(self._queue):
                    break
                self._turn += 1
                continue
            cells = self._open_after(entry, count)
            if len(cells):
                self._turn += 1
                base = int(self.offsets[region])
                local = (cells - base) // self.yaws
                part = (cells - base) % self.yaws
                centres = self._centres[region][local]
                yaw = -math.pi + part * 2 * math.pi / self.yaws
                return region, cells, centres[:, 0], centres[:, 1], yaw
            self._queue.pop(self._turn)
        empty = np.zeros(0)
        return -1, empty.astype(np.int64), empty, empty, empty
