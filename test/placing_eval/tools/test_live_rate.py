# Copyright 2026 The placing authors.
# Licensed under the Apache License, Version 2.0.
"""The live rate check: a short stream into perception_node, and its step-time summary."""

import os
import pathlib
import subprocess

from placing_eval.tools.live_rate import (_start_node, run_live, step_medians, thread_cpu_seconds,
                                          thread_shares)
import pytest

BAG = pathlib.Path(__file__).resolve().parents[3] / 'bags' / 'toolbox'


def test_step_medians_read_the_debug_lines_after_the_skipped_ones():
    head = '[DEBUG] [1.0] [perception_node]: frame steps [ms, wall/cpu]: '
    log = '\n'.join([
        head + 'wait=90.00 read=9.00/8.00 total=99.00/9.00',
        '[INFO] [2.0] [perception_node]: scene 1: 2 regions',
        head + 'wait=1.00 read=2.00/1.00 total=3.00/2.00',
        head + 'wait=3.00 read=4.00/2.00 total=9.00/5.00',
    ])
    wall, cpu = step_medians(log, skip=1)
    assert wall == {'wait': 2.0, 'read': 3.0, 'total': 6.0}
    assert cpu == {'read': 1.5, 'total': 3.5}


def test_thread_shares_name_the_spin_thread_and_add_up_numbered_ones():
    start = {7: ('python', 1.0), 8: ('dds.shm.7413', 0.5), 9: ('dds.shm.7415', 0.0),
             10: ('dds.ev.0', 0.2)}
    end = {7: ('python', 3.0), 8: ('dds.shm.7413', 0.9), 9: ('dds.shm.7415', 0.2),
           10: ('dds.ev.0', 0.2), 11: ('numba_worker', 0.1)}
    shares = thread_shares(7, start, end, 2.0)
    assert shares == {'spin': 1.0, 'dds.shm': 0.3, 'numba_worker': 0.05}
    assert list(shares) == ['spin', 'dds.shm', 'numba_worker']  # the busiest first


def test_thread_cpu_seconds_reads_this_process_threads():
    times = thread_cpu_seconds(os.getpid())
    assert os.getpid() in times
    name, seconds = times[os.getpid()]
    assert name and seconds >= 0


def test_node_path_runs_the_node_of_that_folder_also_from_this_checkout(
        tmp_path, monkeypatch):
    # the other checkout here is a package whose node only says where it was imported from
    other = tmp_path / 'other_checkout' / 'placing_perception'
    other.mkdir(parents=True)
    (other / '__init__.py').write_text('')
    (other / 'node.py').write_text('print("node from", __file__)\n')
    monkeypatch.chdir(pathlib.Path(__file__).resolve().parents[3])  # this checkout's root
    log = tmp_path / 'node.log'
    process = _start_node(dict(os.environ), log, False, (), other.parent)
    try:
        process.wait(timeout=60)
    except subprocess.TimeoutExpired:  # this checkout's real node started instead
        process.kill()
        process.wait()
    assert f'node from {other / "node.py"}' in log.read_text(), log.read_text()


@pytest.mark.ros
def test_a_short_stream_gives_scenes_and_every_figure(tmp_path):
    if not BAG.is_dir():
        pytest.skip('bag toolbox not generated')
    figures = run_live(BAG, 4.0, 10.0, tmp_path / 'perception_node.log', steps=True)
    assert figures['exit_code'] == 0, figures
    assert 35 <= figures['frames_sent'] <= 41, figures
    assert figures['scenes'] >= 10 and 0.0 <= figures['drop_rate'] < 1.0, figures
    assert 0 < figures['latency_ms_median'] < 2000, figures
    assert figures['cpu_share'] > 0 and figures['publisher_cpu_share'] > 0, figures
    steps, cpu = figures['steps_ms_median'], figures['steps_cpu_ms_median']
    assert set(steps) == {'wait', 'read', 'pipeline', 'scene', 'publish', 'markers', 'total'}
    assert set(cpu) == set(steps) - {'wait'}
    assert steps['pipeline'] < steps['total'] and 0 < cpu['pipeline'] < cpu['total'], figures
    threads = figures['thread_cpu_share']
    assert threads['spin'] > 0, figures  # the callbacks run on the node's main thread
    assert sum(threads.values()) == pytest.approx(figures['cpu_share'], abs=0.05), figures
    # the node keeps its freed cloud buffers (retain_freed_memory): no frame faults one in anew
    assert 0 <= figures['page_faults_per_frame'] < 1000, figures
