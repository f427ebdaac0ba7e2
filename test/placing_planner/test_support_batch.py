# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""The batch support counts agree with the exact support check, face by face."""

import numpy as np
from placing_planner.support import SupportChecker, SupportConfig
from placing_planner.support_batch import BatchSupport
import pytest


def bumpy_cloud(rng: np.random.Generator) -> np.ndarray:
    """
    Return (P, 3) points: a 0.5 x 0.4 m plate at z = 0.1 m with 1 mm noise and a hole.

    A 12 mm step up in one corner and 40 bumps of 2-8 mm: faces over them are released
    above the plate, where their other corners may lose their support.
    """
    xs, ys = np.meshgrid(np.arange(0.0, 0.5, 0.006), np.arange(0.0, 0.4, 0.006))
    xy = np.column_stack([xs.ravel(), ys.ravel()]) + rng.normal(0, 0.001, (xs.size, 2))
    z = 0.1 + rng.normal(0.0, 0.001, len(xy))
    z[(xy[:, 0] > 0.3) & (xy[:, 1] > 0.25)] += 0.012
    bumps = rng.choice(len(xy), 40, replace=False)
    z[bumps] += rng.uniform(0.002, 0.008, len(bumps))
    keep = rng.random(len(xy)) > 0.15
    keep &= np.hypot(xy[:, 0] - 0.12, xy[:, 1] - 0.3) > 0.04
    return np.column_stack([xy, z])[keep]


def faces(rng: np.random.Generator, count: int) -> np.ndarray:
    """Return (count, 4, 2) box faces 0.06-0.26 m long at random places and yaws."""
    size = rng.uniform(0.06, 0.26, (count, 2))
    corners = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) / 2
    yaw = rng.uniform(0, np.pi, count)
    turn = np.stack([np.stack([np.cos(yaw), -np.sin(yaw)], -1),
                     np.stack([np.sin(yaw), np.cos(yaw)], -1)], -2)
    local = corners[None] * size[:, None, :]
    centre = rng.uniform([-0.03, -0.03], [0.53, 0.43], (count, 2))
    return np.einsum('nij,nkj->nki', turn, local) + centre[:, None, :]


def exact_counts_pass(checker: SupportChecker, face: np.ndarray, height: float,
                      reach: float) -> bool:
    """Whether SupportChecker refuses face for a reason other than its centre of mass."""
    release = checker.release_height(face, height, reach)
    solid = np.column_stack([face, np.full(len(face), release)])
    result = checker.check(solid, np.r_[face.mean(axis=0), release + 0.05],
                           max(height, release))
    return result.stable or result.reason.startswith('centre of mass')


@pytest.mark.parametrize('config', [SupportConfig(), SupportConfig(vertex_band=0.004),
                                    SupportConfig(edge_spacing=0.0, min_points=5)])
def test_batch_verdicts_equal_the_exact_check(config):
    rng = np.random.default_rng(7)
    checker = SupportChecker(bumpy_cloud(rng), config)
    batch = checker.batch
    candidates = faces(rng, 400)
    passed = 0
    for height in (0.1, 0.112):
        verdicts = batch.check(candidates, height, 0.02)
        exact = np.array([exact_counts_pass(checker, face, height, 0.02)
                          for face in candidates])
        # Never refuses what the exact check lets pass; here not even one undecided face.
        assert not np.any(exact & ~verdicts)
        np.testing.assert_array_equal(verdicts, exact)
        passed += int(exact.sum())
    assert 20 <= passed <= 2 * len(candidates) - 20


def test_a_face_raised_by_a_ledge_loses_its_far_corners():
    # Plate at 0.1 m, a ledge under one end of the face: the face rests on the ledge. Its
    # other corners keep points within 1.5 cm in 3-D 1 cm above the plate, not 1.9 cm.
    xs, ys = np.meshgrid(np.arange(0.0, 0.3, 0.005), np.arange(0.0, 0.2, 0.005))
    xy = np.column_stack([xs.ravel(), ys.ravel()])
    for rise, supported in ((0.01, True), (0.019, False)):
        z = np.where(xy[:, 0] < 0.06, 0.1 + rise, 0.1)
        checker = SupportChecker(np.column_stack([xy, z]), SupportConfig(edge_spacing=0.0))
        face = np.array([[0.04, 0.05], [0.24, 0.05], [0.24, 0.15], [0.04, 0.15]])
        assert checker.release_height(face, 0.1, 0.02) == pytest.approx(0.1 + rise)
        assert bool(checker.batch.check(face[None], 0.1, 0.02)[0]) is supported
        assert exact_counts_pass(checker, face, 0.1, 0.02) is supported


def test_no_points_and_no_faces():
    empty = BatchSupport(np.zeros((0, 3)), 0.015, 3, 0.015, 0.0)
    assert empty.check(np.zeros((2, 4, 2)), 0.0, 0.02).tolist() == [True, True]
    some = BatchSupport(np.zeros((5, 3)), 0.015, 3, 0.015, 0.0)
    assert some.check(np.zeros((0, 4, 2)), 0.0, 0.02).shape == (0,)


def test_the_buckets_hold_every_point_of_their_cell_in_its_order():
    points = bumpy_cloud(np.random.default_rng(5))
    batch = BatchSupport(points, 0.015, 3, 0.015, 0.0)
    rows, cols = batch.shape
    cells = np.floor((points[:, :2] - batch.low) / batch.radius).astype(np.int64)
    flat = cells[:, 0] * cols + cells[:, 1]
    assert batch.starts[0] == 0 and batch.starts[-1] == len(points)
    assert len(batch.starts) == rows * cols + 1
    for cell in np.unique(flat):
        np.testing.assert_array_equal(
            batch.points[batch.starts[cell]:batch.starts[cell + 1]], points[flat == cell])
    assert np.all(np.diff(batch.starts) >= 0)
