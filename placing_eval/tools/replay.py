# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Looped replay check: a bag played in a loop by bag_player into perception_node, as a CI would.

    python -m placing_eval.tools.replay [--bag bags/semi_filled] [--seconds 60]

Starts perception_node (every frame processed in order) and bag_player with loop:=true as
processes, records every scene's region count, and counts the node's "stamp went backwards"
errors. Prints, last, one JSON line: scenes, backwards_errors, the largest frame-to-frame change
of the region count after the first 5 scenes (region_count_jump_max), the counts seen.
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import random
import signal
import subprocess
import sys
import time

from placing_common.resources import bags_dir
from placing_interfaces.msg import Scene
import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy

__all__ = ['run_replay', 'main']

WARM_UP = 5  # scenes before the temporal filter has settled


def run_replay(bag: pathlib.Path, seconds: float, log_folder: pathlib.Path) -> dict:
    """Replay bag in a loop for seconds into perception_node; return the figures."""
    log_folder.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    env.setdefault('ROS_DOMAIN_ID', str(random.randint(1, 101)))
    counts: list[int] = []
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=int(env['ROS_DOMAIN_ID']))
    node = rclpy.create_node('replay_check', context=context)
    node.create_subscription(Scene, '/perception_node/scene',
                             lambda msg: counts.append(len(msg.regions)),
                             QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
    executor = rclpy.executors.SingleThreadedExecutor(context=context)
    executor.add_node(node)
    commands = {
        'perception_node': ['placing_perception.node', '--ros-args', '-p',
                            'process_latest_only:=false', '-p', 'publish_markers:=false'],
        'bag_player': ['placing_tools.bag_player', '--ros-args', '-p', f'bag:={bag}',
                       '-p', 'loop:=true'],
    }
    processes, logs = {}, {}
    try:
        for name, command in commands.items():
            logs[name] = log_folder / f'replay_{name}.log'
            with open(logs[name], 'w', encoding='utf-8') as log:
                processes[name] = subprocess.Popen([sys.executable, '-m', *command], env=env,
                                                   stdout=log, stderr=subprocess.STDOUT)
        began = time.monotonic()
        while not counts and time.monotonic() - began < 60.0:
            executor.spin_once(timeout_sec=0.05)
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
    finally:
        for process in processes.values():
            process.send_signal(signal.SIGINT)
        for process in processes.values():
            process.wait(timeout=10.0)
        executor.shutdown()
        node.destroy_node()
        context.try_shutdown()
    text = logs['perception_node'].read_text(encoding='utf-8')
    settled = counts[WARM_UP:]
    jumps = [abs(b - a) for a, b in zip(settled, settled[1:])]
    return {'scenes': len(counts), 'backwards_errors': text.count('stamp went backwards'),
            'region_count_jump_max': max(jumps, default=0),
            'region_counts': sorted(set(settled)),
            'exit_codes': {name: p.returncode for name, p in processes.items()}}


def main(argv: list[str] | None = None) -> int:
    """Run the check; exit 1 when a stamp went backwards or the region count jumped."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--bag', type=pathlib.Path, default=bags_dir() / 'semi_filled')
    parser.add_argument('--seconds', type=float, default=60.0)
    parser.add_argument('--out', type=pathlib.Path, default=pathlib.Path('out') / 'replay')
    args = parser.parse_args(argv)
    figures = run_replay(args.bag, args.seconds, args.out)
    print(json.dumps(figures))
    ok = (figures['scenes'] > WARM_UP and figures['backwards_errors'] == 0
          and figures['region_count_jump_max'] <= 1)
    return 0 if ok else 1


if __name__ == '__main__':
    sys.exit(main())
