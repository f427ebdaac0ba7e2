# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""
Stop the executables with signals, as `ros2 launch` and a terminal do, and count what goes wrong.

    python -m placing_eval.tools.stops [--count 20] [--bag bags/semi_filled]

Each of perception_node (while a looped bag feeds it), planner_node and bag_player is started
--count times per signal (SIGINT, SIGTERM, and SIGINT twice 10 ms apart as `ros2 launch` with a
terminal sends it), stopped once it runs, and checked: exit code 0, no traceback, stopped
within 2 s. Prints a table and, last, one JSON line.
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

__all__ = ['READY', 'process_env', 'start_and_stop', 'main']

READY = {  # what each executable logs once it runs
    'placing_perception.node': 'scene 1:',
    'placing_planner.node': 'serving',
    'placing_tools.bag_player': 'playing',
}
STOP_LIMIT = 2.0  # [s]


def process_env(domain: int) -> dict:
    """Return the environment of a started executable: its own domain, localhost only."""
    return dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
                PYTHONUNBUFFERED='1')


def _player_arguments(bag: pathlib.Path) -> list:
    return ['--ros-args', '-p', f'bag:={bag}', '-p', 'loop:=true', '-p',
            'wait_for_subscribers:=0.0']


def start_and_stop(module: str, signals: tuple, domain: int, arguments: list = (),
                   ready: str | None = None, timeout: float = 60.0, settle: float = 0.5):
    """
    Start `python -m module arguments`, wait for its ready line, send signals; return results.

    signals: one or more signals, 10 ms apart. Returns (exit code, output, seconds from the
    first signal to the exit).
    """
    ready = ready or READY[module]
    process = subprocess.Popen([sys.executable, '-m', module, *arguments],
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                               env=process_env(domain))
    output: list[str] = []
    deadline = time.monotonic() + timeout
    os.set_blocking(process.stdout.fileno(), False)
    while not any(ready in line for line in output):
        if process.poll() is not None or time.monotonic() > deadline:
            process.kill()
            process.wait()
            raise RuntimeError(f'{module} did not start:\n' + ''.join(output)
                               + (process.stdout.read() or ''))
        line = process.stdout.readline()
        if line:
            output.append(line)
        else:
            time.sleep(0.05)
    time.sleep(settle)
    sent = time.monotonic()
    for index, sig in enumerate(signals):
        if index:
            time.sleep(0.01)
        if process.poll() is None:
            process.send_signal(sig)
    try:
        process.wait(timeout=10.0)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait()
    stopped = time.monotonic() - sent
    os.set_blocking(process.stdout.fileno(), True)
    output.append(process.stdout.read())
    return process.returncode, ''.join(output), stopped


def run(count: int, bag: pathlib.Path, domain: int) -> dict:
    """
    Return {'executable signal': {'runs', 'tracebacks', 'leaks', 'nonzero', 'slow', 'max_s'}}.

    leaks: stops whose output holds a leak report (nanobind's, of OMPL's bindings).
    """
    ways = {'SIGINT': (signal.SIGINT,), 'SIGTERM': (signal.SIGTERM,),
            'SIGINTx2': (signal.SIGINT, signal.SIGINT)}
    figures = {}
    feeder = subprocess.Popen([sys.executable, '-m', 'placing_tools.bag_player',
                               *_player_arguments(bag)], stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL, env=process_env(domain + 1))
    try:
        for module in READY:
            arguments = _player_arguments(bag) if module == 'placing_tools.bag_player' else []
            # perception_node runs beside the feeding player; the others on their own.
            run_domain = domain + 1 if module == 'placing_perception.node' else domain
            for way, signals in ways.items():
                row = {'runs': 0, 'tracebacks': 0, 'leaks': 0, 'nonzero': 0, 'slow': 0,
                       'max_s': 0.0}
                for _ in range(count):
                    code, output, seconds = start_and_stop(module, signals, run_domain,
                                                           arguments)
                    row['runs'] += 1
                    row['tracebacks'] += 'Traceback' in output
                    row['leaks'] += 'leaked' in output
                    row['nonzero'] += code != 0
                    row['slow'] += seconds > STOP_LIMIT
                    row['max_s'] = max(row['max_s'], round(seconds, 3))
                figures[f'{module} {way}'] = row
                print(f'{module:28s} {way:9s} {row}', flush=True)
    finally:
        feeder.send_signal(signal.SIGINT)
        feeder.wait(timeout=10.0)
    return figures


def main(argv: list[str] | None = None) -> int:
    """Run the stops; exit 1 if any went wrong."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--count', type=int, default=20, help='stops per executable and way')
    parser.add_argument('--bag', type=pathlib.Path, default=bags_dir() / 'semi_filled')
    args = parser.parse_args(argv)
    domain = int(os.environ.get('ROS_DOMAIN_ID', random.randint(1, 99)))
    figures = run(args.count, args.bag, min(domain, 99))
    bad = sum(r['tracebacks'] + r['leaks'] + r['nonzero'] + r['slow'] for r in figures.values())
    print(json.dumps({'stops': sum(r['runs'] for r in figures.values()),
                      'tracebacks': sum(r['tracebacks'] for r in figures.values()),
                      'leak_reports': sum(r['leaks'] for r in figures.values()),
                      'nonzero_exits': sum(r['nonzero'] for r in figures.values()),
                      'slower_than_2s': sum(r['slow'] for r in figures.values()),
                      'max_stop_s': max(r['max_s'] for r in figures.values())}))
    return 1 if bad else 0


if __name__ == '__main__':
    sys.exit(main())
