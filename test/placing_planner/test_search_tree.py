# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""The search tree: PCA-quadrant splits (thesis Fig. 3.12), yaw intervals, leaves, samples."""

import math

import numpy as np
from placing_common.scene import Region
from placing_planner.search_tree import _cell_keys, _unique_cell_keys, Lattice, SearchSpace, \
    SearchTreeConfig
import pytest


def tilted_region(rng, count=2000, angle=0.5):
    """Points of a 0.4 x 0.1 m rectangle rotated by angle about z."""
    local = rng.uniform([-0.2, -0.05], [0.2, 0.05], (count, 2))
    c, s = math.cos(angle), math.sin(angle)
    xy = local @ np.array([[c, s], [-s, c]]) + [0.05, -0.1]
    points = np.column_stack([xy, np.full(count, 0.3)]).astype(np.float32)
    region = Region(id=7, height=0.3, centroid=[*xy.mean(axis=0), 0.3],
                    major_axis=[c, s, 0.0], minor_axis=[-s, c, 0.0], area=0.04, tilt=0.0,
                    curvature=0.0, outline=np.zeros((0, 2)), point_indices=np.arange(count))
    return points, region


def test_children_split_by_the_signs_on_the_principal_axes():
    rng = np.random.default_rng(0)
    points, region = tilted_region(rng)
    space = SearchSpace((region,), points)
    node = space.add_child(space.root, rng)
    assert node.region == 0 and (node.yaw_low, node.yaw_high) == (-math.pi, math.pi)
    keys = space.child_keys(node)
    assert len(keys) == 4 * 4
    axes = np.array([region.major_axis[:2], region.minor_axis[:2]])
    coords = points[:, :2].astype(float) @ axes.T
    signs = coords >= coords.mean(axis=0)
    seen = []
    for quadrant in range(4):
        child = space.make_child(node, (quadrant, 0))
        expected = np.flatnonzero((signs[:, 0] == bool(quadrant & 1))
                                  & (signs[:, 1] == bool(quadrant & 2)))
        np.testing.assert_array_equal(np.sort(child.cell.indices), expected)
        seen.append(child.cell.indices)
    assert sorted(np.concatenate(seen).tolist()) == list(range(len(points)))
    # Yaw: k equal parts of the parent's interval.
    parts = [space.make_child(node, (0, j)) for j in range(4)]
    edges = [(p.yaw_low, p.yaw_high) for p in parts]
    np.testing.assert_allclose([e[1] - e[0] for e in edges], math.pi / 2)
    assert edges[0][0] == -math.pi and math.isclose(edges[-1][1], math.pi)


def test_depth_is_bounded_by_the_yaw_resolution():
    rng = np.random.default_rng(1)
    points, region = tilted_region(rng, count=20000)
    space = SearchSpace((region,), points, SearchTreeConfig(position_resolution=1e-4))
    leaf = space.random_leaf(space.add_child(space.root, rng), rng)
    assert leaf.leaf and leaf.depth == 1 + 4                       # 2 pi / 4^4 = 2 pi / 256
    assert math.isclose(leaf.yaw_high - leaf.yaw_low, 2 * math.pi / 256)
    coarse = SearchSpace((region,), points, SearchTreeConfig(position_resolution=0.15))
    shallow = coarse.random_leaf(coarse.add_child(coarse.root, rng), rng)
    assert shallow.depth < 1 + 4 and shallow.cell.extent <= 0.15


def test_samples_lie_in_the_leaf():
    rng = np.random.default_rng(2)
    points, region = tilted_region(rng)
    config = SearchTreeConfig(position_jitter=0.003)
    space = SearchSpace((region,), points, config)
    node = space.add_child(space.root, rng)
    for _ in range(50):
        leaf = space.random_leaf(node, rng)
        index, x, y, yaw = space.sample(leaf, rng)
        assert index == 0 and leaf.yaw_low <= yaw < leaf.yaw_high
        gap = np.linalg.norm(points[leaf.cell.indices, :2] - [x, y], axis=1).min()
        assert gap <= config.position_jitter + 1e-6


def test_children_are_opened_in_random_order_without_repeats():
    rng = np.random.default_rng(3)
    points, region = tilted_region(rng)
    space = SearchSpace((region,), points)
    node = space.add_child(space.root, rng)
    keys = [(c.path[-1], round(c.yaw_low, 6)) for c in
            (space.add_child(node, rng) for _ in range(16))]
    assert len(set(keys)) == 16
    assert keys != sorted(keys)


def test_the_lattice_holds_every_cell_of_a_region_point_and_finds_it_again():
    rng = np.random.default_rng(4)
    points, region = tilted_region(rng, count=500)
    step, yaws = 0.01, 32
    lattice = Lattice((region,), points, step, yaws, rng)
    cells = {(int(a), int(b)) for a, b in np.rint(points[:, :2] / step).astype(np.int64)}
    assert lattice.size == len(cells) * yaws
    centres = {(int(a), int(b)) for a, b in np.rint(lattice._centres[0] / step)}
    assert centres == cells
    lattice.state[:] = rng.integers(0, 4, lattice.size)
    x = np.concatenate([points[:, 0], rng.uniform(-0.5, 0.5, 300)])
    y = np.concatenate([points[:, 1], rng.uniform(-0.5, 0.5, 300)])
    yaw = rng.uniform(-math.pi, math.pi, len(x))
    states = lattice.states(0, x, y, yaw)
    for k in range(len(x)):
        index = lattice.index(0, x[k], y[k], yaw[k])
        inside = (int(round(x[k] / step)), int(round(y[k] / step))) in cells
        assert (index >= 0) == inside
        assert states[k] == (lattice.state[index] if inside else -1)
    # The cell of a centre is that centre's, at the yaw cell of the yaw.
    region_cells, xs, ys, cell_yaws = lattice.next_open(50)[1:]
    for cell, cx, cy, cyaw in zip(region_cells, xs, ys, cell_yaws):
        assert lattice.index(0, cx, cy, cyaw) == cell


def test_the_sweep_visits_every_open_cell_once_in_a_uniformly_random_order():
    rng = np.random.default_rng(6)
    points, region = tilted_region(rng, count=300)
    lattice = Lattice((region, region), points, 0.01, 8, rng)
    taken, closed = [], set()
    while True:
        region_index, cells = lattice.next_open(int(rng.integers(1, 40)))[:2]
        if region_index < 0:
            break
        assert not closed & set(cells.tolist())   # a cell found feasible elsewhere is skipped
        taken.extend(cells.tolist())
        lattice.state[cells] = Lattice.REFUTED
        others = rng.integers(0, lattice.size, 3)
        others = others[lattice.state[others] == Lattice.OPEN]
        lattice.state[others] = Lattice.FEASIBLE
        closed |= set(others.tolist())
    assert len(taken) == len(set(taken))
    assert len(taken) + len(closed) == lattice.size
    # Where a region's first cell lies in its list, over many seeds: uniform (chi-square,
    # 10 bins, 2000 draws; the 0.999 quantile of chi-square with 9 degrees is 27.9).
    size = Lattice((region,), points, 0.01, 8, rng).size
    firsts = [Lattice((region,), points, 0.01, 8, np.random.default_rng(k)).next_open(1)[1][0]
              for k in range(2000)]
    counts = np.bincount(np.asarray(firsts) * 10 // size, minlength=10)
    assert np.sum((counts - 200.0) ** 2 / 200.0) < 27.9


@pytest.mark.parametrize('spread', [0.05, 0.4, 30.0])
def test_the_lattice_cells_are_numpys_distinct_cell_keys(spread):
    # Compact regions go through the dense grid, a sparse spread-out one through sorting;
    # both give np.unique's keys, negative cells and cells on a rounding tie included.
    rng = np.random.default_rng(int(spread * 10))
    x = rng.uniform(-spread, spread / 2, 3000)
    y = rng.uniform(-spread / 3, spread, 3000)
    x[:20] = np.arange(20) * 0.01 + 0.005               # halfway between two cells
    expected = np.unique(_cell_keys(x, y, 0.01))
    np.testing.assert_array_equal(_unique_cell_keys(x, y, 0.01), expected)
