# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Live rate check: a recording streamed into perception_node like a live D435, for a minute.

    python -m placing_eval.tools.live_rate [--seconds 60] [--resolution 1280x720] [--rate 30]
        [--steps] [--rviz] [--node-param NAME:=VALUE] [--node-path OTHER_CHECKOUT]

Streams the frames of a recording (bags/generated/<scene> at the resolution, made on the fly
when missing) at the rate in a loop, each restamped with the current time as a live camera
would, into perception_node started as a process with its defaults (the newest frame only);
the planner is not running. The stand-in camera is kept light: its frames stay serialized in
bytearrays whose 8 stamp bytes are patched before each send (msg_adapters.cdr.set_header_stamp)
and the scenes are taken raw, only their stamps read; a frame that is late is sent at once and
the next one a period after it (no bursts). Prints, last, one JSON line: rate_hz (scenes per
second), drop_rate (share of the frames sent that gave no scene), latency_ms_median (cloud
stamp to the scene's reception by DDS), cpu_share (the node's CPU time over the wall time,
1.0 = one core), and beside them send_rate_hz, publisher_cpu_share (this process: the stand-in
camera and the scene listener), publish_ms_median (one send of a frame), node_cpu_ms_per_scene,
the load, stop_signals (SIGINTs the node needed to stop; 3: it was killed),
page_faults_per_frame (the node's minor page faults per frame sent: an 18 MB cloud's buffer
faulted in anew is about 4,500), publisher_page_faults_per_frame (the same for this process) and
thread_cpu_share: the node's CPU share per thread ('spin' is its main thread, which takes the
frames from DDS and runs the callbacks; the others by their names, such as Fast DDS's
'dds.shm' reception thread, numbered ones added up): a spin thread near 1.0 is the limit.
--steps runs the node at debug log level and adds steps_ms_median and steps_cpu_ms_median: the
node's median wall and CPU time per step of a frame (placing_perception.node.STEPS); --rviz
subscribes to ~/markers as RViz would; --node-path runs another checkout's node on the same
stand-in (before and after).
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import random
import re
import signal
import statistics
import subprocess
import sys
import time

from msg_adapters.bags import raw_clouds
from msg_adapters.cdr import header_stamp_ns, set_header_stamp
from msg_adapters.serialized import publish_serialized
from placing_common.resources import bags_dir
from placing_eval.perception.bench import ensure_bags
from placing_interfaces.msg import Scene
from placing_perception.node import STEPS
import rclpy
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import PointCloud2
from visualization_msgs.msg import MarkerArray

__all__ = ['run_live', 'cpu_seconds', 'page_faults', 'thread_cpu_seconds', 'thread_shares',
           'step_medians', 'main']

TOPIC = '/camera/camera/depth/color/points'
_STEP_LINE = re.compile(r'frame steps \[ms, wall/cpu\]: (.*)$')


def cpu_seconds(pid: int) -> float:
    """Return the user + system CPU time of a process so far [s] (Linux /proc)."""
    return _cpu_of(_stat_fields(pathlib.Path(f'/proc/{pid}/stat')))


def page_faults(pid: int) -> int:
    """Return the minor page faults of a process so far (Linux /proc)."""
    return int(_stat_fields(pathlib.Path(f'/proc/{pid}/stat'))[7])


def _stat_fields(stat: pathlib.Path) -> list[str]:
    """Return the fields of a process's or thread's stat file after its name (state first)."""
    return stat.read_text(encoding='ascii').rsplit(')', 1)[1].split()


def _cpu_of(fields: list[str]) -> float:
    """Return the user + system CPU time [s] of _stat_fields."""
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def thread_cpu_seconds(pid: int) -> dict:
    """
    Return {thread id: (name, user + system CPU time so far [s])} of a process (Linux /proc).

    A thread that ends while it is read is left out.
    """
    times = {}
    for task in pathlib.Path(f'/proc/{pid}/task').iterdir():
        try:
            name = (task / 'comm').read_text(encoding='utf-8').strip()
            fields = _stat_fields(task / 'stat')
        except (FileNotFoundError, ProcessLookupError):
            continue
        times[int(task.name)] = (name, _cpu_of(fields))
    return times


def thread_shares(pid: int, start: dict, end: dict, elapsed: float) -> dict:
    """
    Return {thread name: CPU share [cores]} between two thread_cpu_seconds snapshots.

    The thread whose id is pid is 'spin'; a trailing number in a name is dropped (Fast DDS
    names its reception threads after their ports) and threads of one name are added up.
    """
    shares: dict = {}
    for tid, (name, seconds) in end.items():
        used = seconds - start.get(tid, (name, 0.0))[1]
        key = 'spin' if tid == pid else re.sub(r'[.\-_]?\d+$', '', name) or name
        shares[key] = shares.get(key, 0.0) + used / elapsed
    return {key: round(value, 3) for key, value in sorted(shares.items(), key=lambda kv: -kv[1])
            if value > 0}


def step_medians(log_text: str, skip: int = 0) -> tuple[dict, dict]:
    """
    Return the node's median step times: ({step: wall [ms]}, {step: CPU [ms]}).

    Read from its debug 'frame steps' lines after the first skip lines of log_text.
    """
    wall: dict = {}
    cpu: dict = {}
    for line in log_text.splitlines()[skip:]:
        found = _STEP_LINE.search(line)
        if not found:
            continue
        for pair in found.group(1).split():
            step, _, values = pair.partition('=')
            times = [float(value) for value in values.split('/')]
            wall.setdefault(step, []).append(times[0])
            if len(times) > 1:
                cpu.setdefault(step, []).append(times[1])
    return tuple({step: round(statistics.median(table[step]), 2) for step in STEPS
                  if step in table} for table in (wall, cpu))


class _Listener:
    """
    The scenes' arrival times and stamp-to-arrival latencies, read from their raw bytes.

    A scene arrives when DDS received it (its message info), not when this process's executor,
    which also sends the frames, gets to its callback.
    """

    def __init__(self) -> None:
        self.latencies: list = []
        self.arrivals: list = []

    def __call__(self, raw: bytes, info: dict) -> None:
        arrival = info.get('received_timestamp') or time.time_ns()
        self.arrivals.append(arrival)
        self.latencies.append((arrival - header_stamp_ns(raw)) / 1e6)

    def clear(self) -> None:
        self.latencies.clear()
        self.arrivals.clear()


def _start_node(env: dict, log: pathlib.Path, steps: bool, params: tuple = (),
                node_path: pathlib.Path | None = None) -> subprocess.Popen:
    command = [sys.executable, '-m', 'placing_perception.node', '--ros-args']
    for param in params:
        command += ['-p', param]
    if steps:
        command += ['--log-level', 'perception_node:=debug']
    cwd = None
    if node_path is not None:  # another checkout's node, for a side-by-side comparison
        env = dict(env, PYTHONPATH=os.pathsep.join(
            [str(node_path.resolve())] + [p for p in [env.get('PYTHONPATH')] if p]))
        # python -m puts its working folder first on sys.path: started from this checkout,
        # it would import this checkout's node whatever PYTHONPATH says
        cwd = str(node_path.resolve())
    with open(log, 'w', encoding='utf-8') as stream:
        return subprocess.Popen(command, stdout=stream, stderr=subprocess.STDOUT, env=env,
                                cwd=cwd)


def _stop(process: subprocess.Popen, wait: float = 10.0) -> int:
    """Stop the node with SIGINT (a second one, then SIGKILL, if it does not stop in wait [s])."""
    for count in (1, 2):
        process.send_signal(signal.SIGINT)
        try:
            process.wait(timeout=wait)
            return count
        except subprocess.TimeoutExpired:
            continue
    process.kill()
    process.wait()
    return 3


def run_live(bag: pathlib.Path, seconds: float, rate: float, log: pathlib.Path,
             steps: bool = False, rviz: bool = False, params: tuple = (),
             node_path: pathlib.Path | None = None) -> dict:
    """
    Stream bag's frames at rate [Hz] for seconds into perception_node; return the figures.

    params: 'name:=value' parameters of the node; node_path: a source folder whose
    placing_perception is run instead of this one's.
    """
    frames = [bytearray(raw) for raw, _ in raw_clouds(bag, topic=TOPIC)]
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    env.setdefault('ROS_DOMAIN_ID', str(random.randint(1, 101)))
    log.parent.mkdir(parents=True, exist_ok=True)
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=int(env['ROS_DOMAIN_ID']))
    node = rclpy.create_node('live_camera', context=context)
    listener = _Listener()
    latched = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    node.create_subscription(Scene, '/perception_node/scene', listener, latched, raw=True)
    if rviz:
        node.create_subscription(MarkerArray, '/perception_node/markers', lambda raw: None,
                                 latched, raw=True)
    camera = node.create_publisher(PointCloud2, TOPIC,
                                   QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
    executor = rclpy.executors.SingleThreadedExecutor(context=context)
    executor.add_node(node)
    process = _start_node(env, log, steps, params, node_path)
    period, sent, publish_ms = 1.0 / rate, 0, []

    def send(frame: bytearray) -> None:
        begin = time.perf_counter_ns()
        set_header_stamp(frame, time.time_ns())
        publish_serialized(camera, frame)
        publish_ms.append((time.perf_counter_ns() - begin) / 1e6)

    try:
        deadline = time.monotonic() + 60.0
        while camera.get_subscription_count() == 0 or not listener.arrivals:
            if time.monotonic() > deadline or process.poll() is not None:
                raise RuntimeError(f'perception_node did not come up; see {log}')
            if camera.get_subscription_count():
                send(frames[0])
            executor.spin_once(timeout_sec=0.2)
        executor.spin_once(timeout_sec=0.5)
        listener.clear()
        publish_ms.clear()
        log_lines = len(log.read_text(encoding='utf-8').splitlines())
        start = time.monotonic()
        cpu_start, own_start = cpu_seconds(process.pid), time.process_time()
        threads_start = thread_cpu_seconds(process.pid)
        faults_start = page_faults(process.pid)
        own_faults_start = page_faults(os.getpid())
        next_frame = start
        while time.monotonic() - start < seconds:
            now = time.monotonic()
            if now >= next_frame:
                send(frames[sent % len(frames)])
                sent += 1
                next_frame = max(next_frame + period, now)
            executor.spin_once(timeout_sec=max(0.0, next_frame - time.monotonic()))
        elapsed = time.monotonic() - start
        cpu = cpu_seconds(process.pid) - cpu_start
        threads = thread_shares(process.pid, threads_start, thread_cpu_seconds(process.pid),
                                elapsed)
        faults = page_faults(process.pid) - faults_start
        own_faults = page_faults(os.getpid()) - own_faults_start
        own = time.process_time() - own_start
        end = time.monotonic() + 0.5
        while time.monotonic() < end:  # the frames still in flight
            executor.spin_once(timeout_sec=0.05)
    finally:
        stop_signals = _stop(process)
        executor.shutdown()
        node.destroy_node()
        context.try_shutdown()
    scenes, latencies = len(listener.arrivals), listener.latencies
    figures = {
        'seconds': round(elapsed, 2), 'frames_sent': sent, 'scenes': scenes,
        'rate_hz': scenes / elapsed, 'drop_rate': max(0.0, 1 - scenes / sent),
        'latency_ms_median': statistics.median(latencies) if latencies else None,
        'cpu_share': cpu / elapsed, 'exit_code': process.returncode,
        'stop_signals': stop_signals,
        'send_rate_hz': sent / elapsed, 'publisher_cpu_share': own / elapsed,
        'publish_ms_median': statistics.median(publish_ms) if publish_ms else None,
        'node_cpu_ms_per_scene': 1e3 * cpu / scenes if scenes else None,
        'thread_cpu_share': threads,
        'page_faults_per_frame': faults / sent if sent else None,
        'publisher_page_faults_per_frame': own_faults / sent if sent else None}
    if steps:
        figures['steps_ms_median'], figures['steps_cpu_ms_median'] = step_medians(
            log.read_text(encoding='utf-8'), log_lines)
    return figures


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
    parser.add_argument('--steps', action='store_true',
                        help="log the node's step times (debug level) and report their medians")
    parser.add_argument('--rviz', action='store_true',
                        help='subscribe to ~/markers as RViz would')
    parser.add_argument('--node-param', action='append', default=[], metavar='NAME:=VALUE',
                        help='a parameter of perception_node (repeatable)')
    parser.add_argument('--node-path', type=pathlib.Path, default=None,
                        help='run the perception_node of this source folder (another '
                        'checkout, to compare two versions on the same stand-in)')
    args = parser.parse_args(argv)
    if args.dds_profile is not None:  # before rclpy starts its participant
        os.environ['FASTRTPS_DEFAULT_PROFILES_FILE'] = str(args.dds_profile.resolve())
    ensure_bags(args.generated, [args.scene], args.resolution, 10)
    load_start = os.getloadavg()
    figures = run_live(args.generated / args.scene, args.seconds, args.rate,
                       args.out / 'perception_node.log', args.steps, args.rviz,
                       tuple(args.node_param), args.node_path)
    figures['resolution'] = args.resolution
    load = os.getloadavg()
    figures['load_average'] = [round(v, 2) for v in load]
    figures['load_average_start'] = [round(v, 2) for v in load_start]
    print(json.dumps(figures))
    return 0


if __name__ == '__main__':
    sys.exit(main())
