# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Soak test: a bag's frames at 30 Hz through perception_node for minutes, place calls meanwhile.

    python -m placing_eval.tools.soak --minutes 10

Starts perception_node and planner_node as processes, streams the bag's frames in a loop (each
restamped with the current time, as a live camera would), calls the place service every few
seconds, and samples both nodes' resident memory. Prints a table and, as its last line, a JSON
object: RSS growth per node after the warm-up, frames sent and scenes received, and service
latency in the first and the last third of the run.
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import random
import statistics
import subprocess
import sys
import time

from msg_adapters.bags import raw_clouds
from msg_adapters.cdr import with_header_stamp
from placing_common.resources import data_root
from placing_interfaces.msg import Scene
from placing_tools.place_client import PlaceClient
import rclpy
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import PointCloud2

__all__ = ['main', 'run_soak', 'rss_mib']

REPO = data_root()
TOPIC = '/camera/camera/depth/color/points'


def rss_mib(pid: int) -> float:
    """Return the resident set size of a process [MiB] (Linux /proc)."""
    with open(f'/proc/{pid}/status', encoding='ascii') as status:
        for line in status:
            if line.startswith('VmRSS:'):
                return int(line.split()[1]) / 1024.0
    return float('nan')


def _bag_frames(bag: pathlib.Path) -> list[bytes]:
    return [raw for raw, _ in raw_clouds(bag, topic=TOPIC)]


def run_soak(bag: pathlib.Path, seconds: float, call_every: float, rate: float,
             log_folder: pathlib.Path) -> dict:
    """Run the soak for seconds; return the figures."""
    frames = _bag_frames(bag)
    log_folder.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ)
    env.setdefault('ROS_DOMAIN_ID', str(random.randint(1, 101)))
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    os.environ.update({k: env[k] for k in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE')})
    logs, processes = [], {}
    for name, module in (('perception_node', 'placing_perception.node'),
                         ('planner_node', 'placing_planner.node')):
        log = open(log_folder / f'soak_{name}.log', 'w', encoding='utf-8')
        logs.append(log)
        processes[name] = subprocess.Popen([sys.executable, '-m', module, '--ros-args', '-p',
                                            'publish_markers:=false'],
                                           stdout=log, stderr=subprocess.STDOUT, env=env)
    rclpy.init()
    node = rclpy.create_node('soak')
    scenes = []
    node.create_subscription(Scene, '/perception_node/scene', lambda m: scenes.append(
        time.monotonic()), QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                                      durability=DurabilityPolicy.TRANSIENT_LOCAL))
    camera = node.create_publisher(PointCloud2, TOPIC,
                                   QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
    client = PlaceClient(node)
    samples, latencies, statuses = [], [], []
    sent = 0
    try:
        deadline = time.monotonic() + 60.0
        while camera.get_subscription_count() == 0 or not client.client.service_is_ready():
            if time.monotonic() > deadline:
                raise TimeoutError('the nodes did not come up within 60 s')
            rclpy.spin_once(node, timeout_sec=0.05)
        start = time.monotonic()
        next_frame, next_call, next_sample = start, start + call_every, start
        while time.monotonic() - start < seconds:
            now = time.monotonic()
            if now >= next_frame:
                camera.publish(with_header_stamp(frames[sent % len(frames)], time.time_ns()))
                sent += 1
                next_frame += 1.0 / rate
            if now >= next_sample:
                samples.append((now - start, {n: rss_mib(p.pid) for n, p in processes.items()}))
                next_sample += max(1.0, seconds / 60)
            if now >= next_call and scenes:
                began = time.monotonic()
                result = client.place('box_26x16', time_budget=0.5, max_candidates=1)
                latencies.append((began - start, time.monotonic() - began))
                statuses.append(result.status.name)
                next_call = time.monotonic() + call_every
            for name, process in processes.items():
                if process.poll() is not None:
                    raise RuntimeError(f'{name} exited with {process.returncode}')
            wait = min(next_frame, next_call) - time.monotonic()
            rclpy.spin_once(node, timeout_sec=max(0.0, wait))
        elapsed = time.monotonic() - start
    finally:
        for process in processes.values():
            process.terminate()
        for process in processes.values():
            try:
                process.wait(timeout=5)
            except subprocess.TimeoutExpired:
                process.kill()
        for log in logs:
            log.close()
        node.destroy_node()
        rclpy.try_shutdown()
    return _figures(samples, latencies, statuses, sent, len(scenes), elapsed)


def _figures(samples, latencies, statuses, sent, received, elapsed) -> dict:
    # After a warm-up of a fifth of the run, compare the median of the first and the last
    # quarter of the samples: one sample swings by the few 8-25 MB frame buffers in flight.
    warm = [s for s in samples if s[0] >= 0.2 * elapsed] or samples
    quarter = max(1, len(warm) // 4)
    growth = {}
    for name in samples[0][1]:
        first = statistics.median(s[1][name] for s in warm[:quarter])
        last = statistics.median(s[1][name] for s in warm[-quarter:])
        growth[name] = {'rss_mib_start': round(first, 1), 'rss_mib_end': round(last, 1),
                        'growth_percent': round(100.0 * (last - first) / first, 2)}
    third = elapsed / 3
    early = [d for t, d in latencies if t < third]
    late = [d for t, d in latencies if t >= 2 * third]
    return {
        'seconds': round(elapsed, 1), 'frames_sent': sent, 'scenes_received': received,
        'frame_rate_hz': round(sent / elapsed, 1),
        'scene_rate_hz': round(received / elapsed, 1),
        'rss': growth, 'calls': len(latencies),
        'calls_by_status': {s: statuses.count(s) for s in sorted(set(statuses))},
        'latency_ms_median_first_third': round(1e3 * statistics.median(early), 1) if early
        else None,
        'latency_ms_median_last_third': round(1e3 * statistics.median(late), 1) if late
        else None,
        'rss_samples': [(round(t, 1), {n: round(v, 1) for n, v in r.items()})
                        for t, r in samples],
    }


def main(argv=None) -> int:
    """Run the soak and print its figures; exit 1 if a target is missed."""
    parser = argparse.ArgumentParser(description='Soak perception_node and planner_node.')
    parser.add_argument('--bag', default=str(REPO / 'bags' / 'semi_filled'))
    parser.add_argument('--minutes', type=float, default=10.0)
    parser.add_argument('--call-every', type=float, default=5.0, help='[s] between calls')
    parser.add_argument('--rate', type=float, default=30.0, help='frames per second')
    parser.add_argument('--out', default=str(REPO / 'out' / 'soak'))
    args = parser.parse_args(argv)
    figures = run_soak(pathlib.Path(args.bag), 60.0 * args.minutes, args.call_every, args.rate,
                       pathlib.Path(args.out))
    for t, rss in figures['rss_samples']:
        print(f'{t:8.1f} s  ' + '  '.join(f'{n} {v:7.1f} MiB' for n, v in rss.items()))
    summary = {k: v for k, v in figures.items() if k != 'rss_samples'}
    print(json.dumps(summary))
    growth_ok = all(g['growth_percent'] < 5.0 for g in figures['rss'].values())
    return 0 if growth_ok and figures['calls'] > 0 else 1


if __name__ == '__main__':
    sys.exit(main())
