# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Live rate check: a recording streamed into perception_node like a live D435, for a minute.

    python -m placing_eval.tools.live_rate [--seconds 60] [--resolution 1280x720] [--rate 30]

Streams the frames of a recording (bags/generated/<scene> at the resolution, made on the fly
when missing) at the rate in a loop, each restamped with the current time as a live camera
would, into perception_node started as a process with its defaults (the newest frame only);
the planner is not running. Prints, last, one JSON line: rate_hz (scenes per second),
drop_rate (share of the frames sent that gave no scene), latency_ms_median (cloud stamp to
scene received), cpu_share (the node's CPU time over the wall time, 1.0 = one core).
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import random
import signal
import statistics
import subprocess
import sys
import time

from msg_adapters.bags import raw_clouds
from msg_adapters.cdr import with_header_stamp
from msg_adapters.factories import stamp_to_ns
from placing_common.resources import bags_dir
from placing_eval.perception.bench import ensure_bags
from placing_interfaces.msg import Scene
import rclpy
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import PointCloud2

__all__ = ['run_live', 'cpu_seconds', 'main']

TOPIC = '/camera/camera/depth/color/points'


def cpu_seconds(pid: int) -> float:
    """Return the user + system CPU time of a process so far [s] (Linux /proc)."""
    with open(f'/proc/{pid}/stat', encoding='ascii') as stat:
        fields = stat.read().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def run_live(bag: pathlib.Path, seconds: float, rate: float, log: pathlib.Path) -> dict:
    """Stream bag's frames at rate [Hz] for seconds into perception_node; return the figures."""
    frames = [raw for raw, _ in raw_clouds(bag, topic=TOPIC)]
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    env.setdefault('ROS_DOMAIN_ID', str(random.randint(1, 101)))
    log.parent.mkdir(parents=True, exist_ok=True)
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=int(env['ROS_DOMAIN_ID']))
    node = rclpy.create_node('live_camera', context=context)
    latencies, arrivals = [], []

    def on_scene(msg) -> None:
        now = time.time_ns()
        arrivals.append(now)
        latencies.append((now - stamp_to_ns(msg.header.stamp)) / 1e6)

    node.create_subscription(Scene, '/perception_node/scene', on_scene, QoSProfile(
        depth=10, reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL))
    camera = node.create_publisher(PointCloud2, TOPIC,
                                   QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
    executor = rclpy.executors.SingleThreadedExecutor(context=context)
    executor.add_node(node)
    with open(log, 'w', encoding='utf-8') as stream:
        process = subprocess.Popen([sys.executable, '-m', 'placing_perception.node',
                                    '--ros-args', '-p', 'publish_markers:=false'],
                                   stdout=stream, stderr=subprocess.STDOUT, env=env)
    sent = 0
    try:
        deadline = time.monotonic() + 60.0
        while camera.get_subscription_count() == 0 or not arrivals:
            if time.monotonic() > deadline or process.poll() is not None:
                raise RuntimeError(f'perception_node did not come up; see {log}')
            if camera.get_subscription_count():
                camera.publish(with_header_stamp(frames[0], time.time_ns()))
            executor.spin_once(timeout_sec=0.2)
        latencies.clear()
        arrivals.clear()
        start = time.monotonic()
        cpu_start = cpu_seconds(process.pid)
        next_frame = start
        while time.monotonic() - start < seconds:
            if time.monotonic() >= next_frame:
                camera.publish(with_header_stamp(frames[sent % len(frames)], time.time_ns()))
                sent += 1
                next_frame += 1.0 / rate
            executor.spin_once(timeout_sec=max(0.0, next_frame - time.monotonic()))
        elapsed = time.monotonic() - start
        cpu = cpu_seconds(process.pid) - cpu_start
        end = time.monotonic() + 0.5
        while time.monotonic() < end:  # the frames still in flight
            executor.spin_once(timeout_sec=0.05)
    finally:
        process.send_signal(signal.SIGINT)
        process.wait(timeout=10.0)
        executor.shutdown()
        node.destroy_node()
        context.try_shutdown()
    return {'seconds': round(elapsed, 2), 'frames_sent': sent, 'scenes': len(arrivals),
            'rate_hz': len(arrivals) / elapsed, 'drop_rate': max(0.0, 1 - len(arrivals) / sent),
            'latency_ms_median': statistics.median(latencies) if latencies else None,
            'cpu_share': cpu / elapsed, 'exit_code': process.returncode}


def main(argv: list[str] | None = None) -> int:
    """Run the check and print its figures."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--seconds', type=float, default=60.0)
    parser.add_argument('--rate', type=float, default=30.0, help='frames per second [Hz]')
    parser.add_argument('--resolution', default='1280x720')
    parser.add_argument('--scene', default='semi_filled')
    parser.add_argument('--generated', type=pathlib.Path, default=bags_dir() / 'generated')
    parser.add_argument('--out', type=pathlib.Path, default=pathlib.Path('out') / 'live_rate')
    parser.add_argument('--dds-profile', type=pathlib.Path, default=None,
                        help='a Fast DDS profile for both sides, e.g. '
                        'config/fastdds_large_clouds.xml')
    args = parser.parse_args(argv)
    if args.dds_profile is not None:  # before rclpy starts its participant
        os.environ['FASTRTPS_DEFAULT_PROFILES_FILE'] = str(args.dds_profile.resolve())
    ensure_bags(args.generated, [args.scene], args.resolution, 10)
    figures = run_live(args.generated / args.scene, args.seconds, args.rate,
                       args.out / 'perception_node.log')
    figures['resolution'] = args.resolution
    load = os.getloadavg()
    figures['load_average'] = [round(v, 2) for v in load]
    print(json.dumps(figures))
    return 0


if __name__ == '__main__':
    sys.exit(main())
