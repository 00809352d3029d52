"""Composed mode: the same nodes in one process record the same bag as one process each."""

from __future__ import annotations

import signal
import subprocess
import sys
import time

from rosbags.highlevel import AnyReader
from rosbags.typesys import get_typestore, Stores

from quad_ftc_ros.bags.reader import bag_folder, describe, read_bag
from quad_ftc_ros.ros import graph
from quad_ftc_ros.ros.topics import PER_STEP_TOPICS
from test.conftest import processes_on_domain, wait_for_bytes
from test.integration.test_launch import domain_of, start_run

SCENARIO = '''\
name: composed_check
duration: 2.0
control_rate: 200.0
reference: {x: 1.0, y: -1.0, z: 0.5, yaw: 0.2}
faults:
  - {rotor: 3, k: 0.7, start: 0.5}
delays: table1
'''


def recorded(bag) -> dict[str, list[tuple[int, bytes]]]:
    """Every message of the bag as (log time, serialized bytes), by topic."""
    out: dict[str, list[tuple[int, bytes]]] = {}
    with AnyReader([bag_folder(bag)], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as bag:
        for connection, log_ns, raw in bag.messages():
            out.setdefault(connection.topic, []).append((log_ns, bytes(raw)))
    return out


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, '-m', 'quad_ftc_ros.cli', 'run', *args],
                          capture_output=True, text=True, timeout=180)


def test_composed_and_separate_processes_record_identical_bags(tmp_path):
    scenario = tmp_path / 'composed_check.yaml'
    scenario.write_text(SCENARIO)
    separate, composed = tmp_path / 'separate', tmp_path / 'composed'
    first = run(str(scenario), '--bag', str(separate))
    assert first.returncode == 0, first.stderr
    second = run(str(scenario), '--bag', str(composed), '--composed')
    assert second.returncode == 0, second.stderr
    assert 'composed (one process)' in second.stdout
    assert sorted(p.name for p in (composed / 'run').glob('*.log')) == ['composed.log']

    expected, got = recorded(separate), recorded(composed)
    assert set(PER_STEP_TOPICS) <= set(expected)
    assert sorted(got) == sorted(expected)
    for topic in expected:
        assert len(got[topic]) == len(expected[topic]), topic
        for index, (want, have) in enumerate(zip(expected[topic], got[topic])):
            assert have == want, f'{topic} message {index} differs'
    assert read_bag(composed).recorded_counts() == read_bag(separate).recorded_counts()


def test_composed_refuses_an_unknown_node():
    done = subprocess.run([sys.executable, '-m', 'quad_ftc_ros.ros.run.composed', 'plant',
                           'autopilot'], capture_output=True, text=True, timeout=60)
    assert done.returncode == 2
    assert done.stderr.strip() == ("[composed] error: nodes ['autopilot']: choose from "
                                   + ', '.join(spec.name for spec in graph.NODES))


def test_sigint_to_a_composed_run_closes_the_bag_and_leaves_no_process(tmp_path):
    scenario = tmp_path / 'long.yaml'
    scenario.write_text(SCENARIO.replace('duration: 2.0', 'duration: 120.0'))
    bag = tmp_path / 'interrupted'
    proc = start_run(str(scenario), '--bag', str(bag), '--composed')
    domain = domain_of(proc)
    # mid-run: once a chunk of the loop is on the disk (an event, whatever the machine's
    # speed), well inside the ~12 s the whole run would take
    wait_for_bytes(proc, bag, 200_000, lambda: ''.join(proc.communicate()))
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    data = read_bag(bag)
    assert 0 < len(data['/quad/odom']) < 24000
    counts = data.recorded_counts()
    assert counts and all(c['received'] == c['written'] for c in counts.values()), counts
    assert 'Complete:     no' in describe(bag)
    deadline = time.monotonic() + 10         # the entry script has stopped them all
    while processes_on_domain(domain) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert processes_on_domain(domain) == []
