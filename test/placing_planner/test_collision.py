# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""CollisionWorld against coal (Pinocchio's own collision library) as an independent oracle."""

import math

import fcl
import numpy as np
import pinocchio as pin
from placing_common.cell import Container, Table
from placing_planner.collision import convex_shape, ObstacleHeightmap
from placing_planner.object_model import box_object, top_grasp
from placing_planner.placement import PlacementProblem
import pytest

coal = pytest.importorskip('coal')


def random_configurations(robot, rng, count, spread=1.2):
    return [np.clip(robot.preplace + rng.normal(0.0, spread, robot.dof), robot.lower,
                    robot.upper) for _ in range(count)]


def coal_oracle(robot, pairs, boxes=()):
    """Return a Pinocchio GeometryModel of the arm, fixed boxes (base frame) and pairs."""
    model = robot.geometry.copy()
    model.removeAllCollisionPairs()
    arm = len(model.geometryObjects)
    for k, (centre, size) in enumerate(boxes):
        placement = pin.SE3(np.eye(3), np.asarray(centre, float))
        model.addGeometryObject(pin.GeometryObject(f'box{k}', 0, 0, placement,
                                                   coal.Box(*size)))
    for i, j in pairs:
        model.addCollisionPair(pin.CollisionPair(i, j))
    for k in range(len(boxes)):
        for g in range(arm):
            if robot.geometry_joints[g] != 0:
                model.addCollisionPair(pin.CollisionPair(g, arm + k))
    return model, model.createData()


def test_self_collision_agrees_with_coal(robot, make_world):
    world = make_world()
    model, data = coal_oracle(robot, robot.self_collision_pairs)
    rng = np.random.default_rng(11)
    ours, theirs = [], []
    for q in random_configurations(robot, rng, 400, spread=1.5):
        ours.append(world.arm_collision(q, attached=False) != '')
        theirs.append(pin.computeCollisions(robot.model, robot.data, model, data, q, True))
    ours, theirs = np.array(ours), np.array(theirs)
    assert theirs.sum() >= 20                     # the sample does fold the arm onto itself
    assert np.all(ours[theirs])                   # every coal contact is found
    assert (ours & ~theirs).sum() <= 0.05 * len(ours)   # merged finger hulls are a bit larger


def test_environment_collision_agrees_with_coal(robot, make_world):
    rng = np.random.default_rng(5)
    boxes = [(rng.uniform([-0.3, -0.4, 0.1], [0.3, 0.4, 0.7]), rng.uniform(0.05, 0.3, 3))
             for _ in range(25)]
    centres = np.array([c for c, _ in boxes])
    sizes = np.array([s for _, s in boxes])
    world = make_world(centres, sizes)
    base = np.linalg.inv(robot.world_T_base)
    local = [(base[:3, :3] @ c + base[:3, 3], s) for c, s in boxes]
    model, data = coal_oracle(robot, [], local)
    ours, theirs = [], []
    for q in random_configurations(robot, rng, 300):
        hit = world.arm_collision(q, attached=False)
        ours.append(hit == 'the arm hits the scene')
        theirs.append(pin.computeCollisions(robot.model, robot.data, model, data, q, True))
        if hit and hit != 'the arm hits the scene':
            ours[-1] = None                        # self-collision answered first: skip
    keep = np.array([o is not None for o in ours])
    ours = np.array([bool(o) for o in ours])[keep]
    theirs = np.array(theirs)[keep]
    assert theirs.sum() >= 20 and (~theirs).sum() >= 20
    assert np.all(ours[theirs])
    assert (ours & ~theirs).sum() <= 0.05 * len(ours)


def test_a_box_at_the_hand_collides_and_one_away_does_not(robot, make_world):
    tool = robot.tool_pose(robot.preplace)[:3, 3]
    world = make_world([tool + [0, 0, 0.05]], [[0.05, 0.05, 0.05]])
    assert 'panda_hand' in world.arm_collision(robot.preplace, explain=True)
    world = make_world([tool + [0.0, 0.5, 0.0]], [[0.05, 0.05, 0.05]])
    assert world.arm_collision(robot.preplace) == ''


def test_held_object_collides_with_the_container_wall(robot, make_world):
    model = box_object([0.26, 0.205, 0.12])
    problem = PlacementProblem(model, top_grasp(model))
    world = make_world(container=Container())
    world.attach(problem.full_shape, problem.tool_T_object)
    assert world.arm_collision(robot.preplace) == ''
    inside = problem.object_pose(0.0, 0.0, 0.0, 0.0)
    assert not world.object_collides(problem.check_object, inside)
    into_wall = problem.object_pose(0.25, 0.0, 0.0, 0.0)      # 26 cm long, wall at x = 0.30
    assert world.object_collides(problem.check_object, into_wall)
    # The object must clear the wall (inner face at x = 0.30) by object_margin = 5 mm.
    margin = problem.config.object_margin
    assert world.object_collides(problem.check_object,
                                 problem.object_pose(0.30 - 0.13 - 0.6 * margin, 0, 0, 0))
    assert not world.object_collides(problem.check_object,
                                     problem.object_pose(0.30 - 0.13 - 1.6 * margin, 0, 0, 0))
    # The contact slab: resting on the floor is no collision, sunk deeper than the slab is.
    slab = problem.config.contact_tolerance
    sunk = problem.object_pose(0.0, 0.0, -(slab + 0.01), 0.0)
    assert world.object_collides(problem.check_object, sunk)


def test_an_object_over_a_low_rim_is_not_inside_the_walls(make_world):
    """A 5 mm rim is lower than the contact slab: only the inside test meets it."""
    model = box_object([0.19, 0.08, 0.05])
    problem = PlacementProblem(model, top_grasp(model))
    rim = Container(inner_size=(0.6, 0.5), wall_height=0.005)
    world = make_world(container=rim)
    margin = problem.config.object_margin
    over = problem.object_pose(0.30 - 0.095 + 0.004, 0.0, 0.0, 0.0)  # 4 mm over the rim
    assert not world.object_collides(problem.check_object, over, problem.check_shape)
    assert not world.object_inside_walls(problem.check_shape, over)
    clear = problem.object_pose(0.30 - 0.095 - 1.5 * margin, 0.0, 0.0, 0.0)
    assert world.object_inside_walls(problem.check_shape, clear)
    turned = problem.object_pose(0.0, 0.25 - 0.095 - 1.5 * margin, 0.0, math.pi / 2)
    assert world.object_inside_walls(problem.check_shape, turned)
    assert not world.object_inside_walls(
        problem.check_shape, problem.object_pose(0.0, 0.25 - 0.095 + 0.004, 0.0, math.pi / 2))
    # a table has no walls: any pose is inside
    table = make_world(container=Table(inner_size=(0.6, 0.5)))
    assert table.object_inside_walls(problem.check_shape, over)


def test_hand_overlap_detects_an_object_through_the_gripper(robot, make_world):
    model = box_object([0.26, 0.205, 0.12])
    world = make_world()
    problem = PlacementProblem(model, top_grasp(model))
    assert not world.hand_overlaps(problem.full_shape, problem.tool_T_object)
    centred = np.eye(4)                              # box centre at the tool: 6 cm up into it
    assert world.hand_overlaps(problem.full_shape, centred)


def test_convex_shape_refuses_flat_input():
    with pytest.raises(ValueError):
        convex_shape(np.zeros((3, 3)))


def test_objects_over_a_field_of_columns_agree_with_coal(robot, make_world):
    """The exact-box culling of held and placed hulls answers as coal does, pose by pose."""
    rng = np.random.default_rng(21)
    grid = np.stack(np.meshgrid(np.arange(-0.2, 0.2, 0.02), np.arange(-0.15, 0.15, 0.02)),
                    axis=-1).reshape(-1, 2)
    tops = rng.uniform(0.02, 0.12, len(grid))
    centres = np.column_stack([grid, tops / 2])
    sizes = np.column_stack([np.full((len(grid), 2), 0.02), tops])
    world = make_world(centres, sizes)
    half = np.array([0.13, 0.1, 0.06])
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * half
    shape = convex_shape(corners)
    item = fcl.CollisionObject(shape, fcl.Transform())
    box = coal.Box(*(2 * half))
    columns = [(coal.Box(*size), coal.Transform3s(np.eye(3), centre))
               for centre, size in zip(centres, sizes)]
    ours, broad, theirs = [], [], []
    for k in range(400):
        pose = np.eye(4)
        pose[:3, :3] = pin.rpy.rpyToMatrix(*rng.normal(0.0, 0.3 if k % 2 else 0.02, 3))
        pose[:3, 3] = [*rng.uniform(-0.15, 0.15, 2), rng.uniform(0.12, 0.24)]
        ours.append(world.object_collides(item, pose, shape))
        broad.append(world.object_collides(item, pose))
        placed = coal.Transform3s(pose[:3, :3], pose[:3, 3])
        theirs.append(any(
            coal.collide(box, placed, column, where, coal.CollisionRequest(),
                         coal.CollisionResult()) > 0 for column, where in columns))
    ours, broad, theirs = np.array(ours), np.array(broad), np.array(theirs)
    assert theirs.sum() >= 40 and (~theirs).sum() >= 40
    assert np.array_equal(ours, theirs)
    assert np.array_equal(ours, broad)


def test_culling_the_links_near_a_held_object_changes_no_answer(robot, make_world):
    world = make_world()
    long_box = np.array([[x, y, z] for x in (-0.05, 0.05) for y in (-0.05, 0.05)
                         for z in (0.1, 0.5)])
    world.attach(convex_shape(long_box), np.eye(4))
    rng = np.random.default_rng(17)
    culled, every = [], []
    for q in random_configurations(robot, rng, 300, spread=1.5):
        culled.append(world.held_object_hits_arm(q))
        sphere = world._attached_sphere
        world._attached_sphere = np.array([0.0, 0.0, 0.0, np.inf])
        every.append(world.held_object_hits_arm(q))
        world._attached_sphere = sphere
    assert culled == every
    assert 20 <= sum(bool(hit) for hit in culled) <= 280


def _heightmap_reference(centres, sizes, step, floor_z):
    """Return the ObstacleHeightmap raster, one cuboid at a time with numpy slices."""
    low, high = centres - sizes / 2, centres + sizes / 2
    origin = low[:, :2].min(axis=0)
    extent = high[:, :2].max(axis=0) - origin
    top = np.full(tuple(np.ceil(extent / step).astype(int) + 1), -np.inf)
    for lo, hi in zip(low, high):
        first = np.ceil((lo[:2] - origin) / step - 1e-9).astype(int)
        last = np.floor((hi[:2] - origin) / step + 1e-9).astype(int)
        if lo[2] <= floor_z and np.all(last > first):
            cells = top[first[0]:last[0], first[1]:last[1]]
            np.maximum(cells, hi[2], out=cells)
    return top


def test_the_heightmap_keeps_the_highest_top_of_the_cuboids_covering_each_cell():
    rng = np.random.default_rng(7)
    for count in (1, 40, 300):
        centres = rng.uniform([-0.3, -0.4, 0.0], [0.3, 0.4, 0.3], (count, 3))
        sizes = rng.uniform([0.001, 0.001, 0.001], [0.2, 0.2, 0.3], (count, 3))
        # Most stand on the floor; the rest float (left out); some are thinner than a cell.
        floating = rng.random(count) < 0.2
        centres[~floating, 2] = sizes[~floating, 2] / 2
        heightmap = ObstacleHeightmap(centres, sizes, 0.005, 0.005)
        expected = _heightmap_reference(centres, sizes, 0.005, 0.005)
        np.testing.assert_array_equal(heightmap.top, expected)
        assert count == 1 or np.isfinite(heightmap.top).any()
    empty = ObstacleHeightmap(np.zeros((0, 3)), np.zeros((0, 3)))
    assert not np.isfinite(empty.top).any()
