# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""The generator: deterministic for a seed, bags in the realsense-ros layout, truth loadable."""

from __future__ import annotations

from msg_adapters.pointcloud import pointcloud2_to_organized
import numpy as np
from placing_eval.sim.bag_io import TOPIC
from placing_eval.sim.camera import CameraModel
from placing_eval.sim.errors import SimConfigError
from placing_eval.sim.generate import generate_scene, GeneratorOptions, main, stamp_ns
from placing_eval.sim.ground_truth import load
import pytest
from rosbags.highlevel import AnyReader


SMALL = GeneratorOptions(frames=2, camera=CameraModel(212, 120), seed=3, zstd_level=1,
                         png=False)


def _files(folder):
    return {p.relative_to(folder).as_posix(): p.read_bytes()
            for p in sorted(folder.rglob('*')) if p.is_file()}


def test_same_seed_gives_byte_identical_files(tmp_path):
    generate_scene('pet_food', tmp_path / 'a', SMALL)
    generate_scene('pet_food', tmp_path / 'b', SMALL)
    a, b = _files(tmp_path / 'a'), _files(tmp_path / 'b')
    assert set(a) == {'pet_food/metadata.yaml', 'pet_food/pet_food.mcap',
                      'pet_food.truth.json', 'pet_food.truth.npz'}
    assert a == b


def test_another_seed_changes_the_noise_not_the_scene(tmp_path):
    generate_scene('pet_food', tmp_path / 'a', SMALL)
    other = GeneratorOptions(frames=2, camera=SMALL.camera, seed=4, zstd_level=1, png=False)
    generate_scene('pet_food', tmp_path / 'b', other)
    a, b = _files(tmp_path / 'a'), _files(tmp_path / 'b')
    assert a['pet_food/pet_food.mcap'] != b['pet_food/pet_food.mcap']
    assert a['pet_food.truth.npz'] == b['pet_food.truth.npz']  # same meshes


def test_cli_writes_a_readable_bag_with_truth_and_picture(tmp_path, capsys):
    status = main(['--out', str(tmp_path), '--scenes', 'boxes', '--frames', '3',
                   '--resolution', '64x40', '--zstd-level', '1'])
    assert status == 0
    assert 'boxes' in capsys.readouterr().out
    assert (tmp_path / 'boxes.png').stat().st_size > 1000
    with AnyReader([tmp_path / 'boxes']) as reader:
        messages = [reader.deserialize(raw, c.msgtype)
                    for c, _, raw in reader.messages()]
        assert [c.topic for c in reader.connections] == [TOPIC]
    assert [pointcloud2_to_organized(m).stamp_ns for m in messages] == [
        stamp_ns(i) for i in range(3)]
    truth = load(tmp_path / 'boxes')
    assert truth.recording['frames'] == 3 and truth.camera.width == 64
    # Existing bags are kept unless forced.
    assert main(['--out', str(tmp_path), '--scenes', 'boxes', '--frames', '1',
                 '--resolution', '64x40']) == 2
    assert main(['--out', str(tmp_path), '--scenes', 'boxes', '--frames', '1',
                 '--resolution', '64x40', '--zstd-level', '1', '--force', '--no-png']) == 0


def test_stamps_are_30_hz():
    steps = np.diff([stamp_ns(i) for i in range(31)])
    assert steps.min() >= 33_333_333 and steps.max() <= 33_333_334
    assert stamp_ns(30) - stamp_ns(0) == 1_000_000_000


def test_options_are_validated():
    with pytest.raises(SimConfigError):
        GeneratorOptions(frames=0)
    with pytest.raises(SimConfigError):
        GeneratorOptions(seed=-1)
    assert main(['--out', 'unused', '--resolution', 'big']) == 2
