# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
The end-to-end demo: a recorded bag through perception_node and planner_node, then a place call.

Starts perception_node and planner_node as processes, plays the bag with bag_player in a loop
(stamps shifted each round) until as many scenes as the recording has frames have arrived, the
last of its last frame or later, whatever the machine's load, asks for a placement like a task
executive, prints the answer, writes pictures (scene, placement, arm path) into a folder it
names, and stops every process it started.
"""

from __future__ import annotations

import argparse
import os
import pathlib
import random
import signal
import subprocess
import sys
import time

from msg_adapters.bags import BagSource
from msg_adapters.factories import stamp_to_ns
from msg_adapters.scene import msg_to_scene
from placing_common.cell import load_cell
from placing_common.resources import data_root
from placing_eval.planner.experiments import rollout_planner_file
from placing_eval.tools.figures import write_all
from placing_interfaces.msg import Scene
from placing_planner.catalog import load_catalog
from placing_tools.place_client import format_result, PlaceClient
import rclpy
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

__all__ = ['main']

REPO = data_root()
CAMERA_TOPIC = '/camera/camera/depth/color/points'
START_TIMEOUT = 300.0  # [s] for a node to come up: a first start compiles every kernel


def _start(name: str, module: str, arguments: list, log_folder: pathlib.Path, env: dict):
    log = open(log_folder / f'{name}.log', 'w', encoding='utf-8')
    process = subprocess.Popen([sys.executable, '-m', module, '--ros-args', *arguments],
                               stdout=log, stderr=subprocess.STDOUT, env=env)
    return process, log


def _stop(processes: list) -> None:
    for process, _ in processes:
        if process.poll() is None:
            process.send_signal(signal.SIGINT)
    deadline = time.monotonic() + 5.0
    for process, log in processes:
        try:
            process.wait(timeout=max(0.1, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()
        log.close()


def _planner_arguments(rollouts: int, out: pathlib.Path) -> list:
    """Return planner_node's arguments: the package's planner file, in rollout mode if asked."""
    if rollouts <= 0:
        return []
    path = rollout_planner_file(out / 'planner_rollouts.yaml', rollouts)
    return ['-p', f'planner_file:={path}']


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--bag', default=str(REPO / 'bags' / 'semi_filled'),
                        help='rosbag2 folder to play (default: bags/semi_filled)')
    parser.add_argument('--object', default='water_bottles',
                        help='catalog object to place (config/objects.yaml)')
    parser.add_argument('--budget', type=float, default=10.0,
                        help='planning budget [s]; with --rollouts the search stops after that '
                        'many placements, so this only bounds a slow machine')
    parser.add_argument('--rollouts', type=int, default=500,
                        help="the planner's rollout mode: placements checked (a search that "
                        "does not depend on the machine's speed); 0 = deadline mode, the "
                        'search uses the budget')
    parser.add_argument('--candidates', type=int, default=3, help='ranked candidates wanted')
    parser.add_argument('--out', default='', help='folder for pictures and logs '
                        '(default: out/demo/<bag>_<object>)')
    return parser


def _tail(path: str, lines: int = 15) -> str:
    with open(path, encoding='utf-8', errors='replace') as stream:
        return ''.join(stream.readlines()[-lines:])


def _wait(what: str, done, spin, timeout: float, processes: list) -> None:
    """Spin until done(); a process that exits, or the timeout, is an error naming its log."""
    deadline = time.monotonic() + timeout
    while not done():
        for process, log in processes:
            if process.poll() is not None:
                raise RuntimeError(f'{pathlib.Path(log.name).stem} exited with '
                                   f'{process.returncode} while waiting for {what}; see '
                                   f'{log.name}:\n{_tail(log.name)}')
        if time.monotonic() > deadline:
            logs = '\n'.join(f'--- {log.name}\n{_tail(log.name)}' for _, log in processes)
            raise TimeoutError(f'timed out after {timeout:.0f} s waiting for {what}; the '
                               f"processes' logs end with:\n{logs}")
        spin(0.05)


def run(args) -> int:
    """Run the demo; return the process exit code."""
    bag = pathlib.Path(args.bag)
    if not (bag / 'metadata.yaml').is_file():
        print(f'demo: no rosbag2 at {bag} (regenerate: python -m placing_eval.sim.generate --out '
              'bags)', file=sys.stderr)
        return 2
    out = pathlib.Path(args.out or REPO / 'out' / 'demo' / f'{bag.name}_{args.object}')
    out.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ)
    env.setdefault('ROS_DOMAIN_ID', str(random.randint(1, 101)))
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    os.environ.update({k: env[k] for k in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE')})
    started = time.monotonic()
    processes = []
    rclpy.init()
    node = rclpy.create_node('demo_executive')
    scenes = []
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    node.create_subscription(Scene, '/perception_node/scene', scenes.append, latched)

    def spin(seconds: float) -> None:
        rclpy.spin_once(node, timeout_sec=seconds)

    try:
        print(f'demo: ROS_DOMAIN_ID {env["ROS_DOMAIN_ID"]}; logs in {out}')
        processes.append(_start('perception_node', 'placing_perception.node',
                                ['-p', 'process_latest_only:=false'], out, env))
        processes.append(_start('planner_node', 'placing_planner.node',
                                _planner_arguments(args.rollouts, out), out, env))
        client = PlaceClient(node)
        print('demo: waiting for the nodes (the first start after an install compiles their '
              'kernels: a minute or two on 2 cores; later starts take seconds)')
        _wait('perception_node to subscribe', lambda: node.count_subscribers(CAMERA_TOPIC) > 0,
              spin, START_TIMEOUT, processes)
        _wait('planner_node to offer ~/place', client.client.service_is_ready, spin,
              START_TIMEOUT, processes)
        print(f'demo: nodes up after {time.monotonic() - started:.1f} s; playing {bag} in a loop')
        with BagSource(bag, [CAMERA_TOPIC]) as source:
            last_recorded, frames = source.end_ns, source.count
        # Replay (stamps shifted each round) until as many scenes as the bag has frames, the
        # last of the bag's last frame or later: the temporal filter has then filtered at least
        # a whole recording's worth of frames, whatever the load (a cold start may drop some).
        player = _start('bag_player', 'placing_tools.bag_player',
                        ['-p', f'bag:={bag}', '-p', 'loop:=true'], out, env)
        processes.append(player)
        _wait(f'{frames} scenes, the last of the whole recording',
              lambda: len(scenes) >= frames
              and stamp_to_ns(scenes[-1].header.stamp) >= last_recorded,
              spin, 120.0, processes)
        _stop([player])
        processes.remove(player)
        if player[0].returncode != 0:
            raise RuntimeError(f'bag_player exited with {player[0].returncode}; see '
                               f'{player[1].name}:\n{_tail(player[1].name)}')
        scene = msg_to_scene(scenes[-1])
        print(f'demo: scene with {len(scene.regions)} regions and '
              f'{len(scene.obstacle_centers)} obstacle boxes ({len(scenes)} scenes received)')
        result = client.place(args.object, time_budget=args.budget,
                              max_candidates=args.candidates)
        print(format_result(result, args.object))
        catalog = load_catalog()
        size = catalog[args.object].size if args.object in catalog else (0.1, 0.1, 0.1)
        written = write_all(out, scene, result, size, load_cell(),
                            f'{bag.name}, {args.object}')
        print('demo: pictures: ' + ', '.join(str(p) for p in written))
        print(f'demo: finished in {time.monotonic() - started:.1f} s')
        return 0 if result.status.name == 'SUCCESS' else 1
    finally:
        _stop(processes)
        node.destroy_node()
        rclpy.try_shutdown()


def main(argv=None) -> int:
    """Entry point of `make demo` and `ros2 run placing demo`."""
    args = _parser().parse_args(argv)
    try:
        return run(args)
    except (RuntimeError, TimeoutError) as err:
        print(f'demo: {err}', file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


if __name__ == '__main__':
    sys.exit(main())
