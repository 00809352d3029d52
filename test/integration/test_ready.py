"""The watch that tells a source when a graph without a plant is ready (ros.run.ready): it
says so once every topic has all its readers, and not before."""

from __future__ import annotations

import subprocess
import sys

from quad_ftc_ros.ros.run.domains import DomainLease, ros_environment
from quad_ftc_ros.ros.run.ready import READY, watch
from test.conftest import Lines, stop_process

TOPIC = '/quad_ftc_ready_test'
SUBSCRIBER = f'''
import rclpy
from std_msgs.msg import Empty
rclpy.init()
node = rclpy.create_node('reader')
node.create_subscription(Empty, {TOPIC!r}, lambda msg: None, 10)
print('subscribed', flush=True)
rclpy.spin(node)
'''


def watched(tmp_path, readers: int, wanted: int, timeout: float):
    """``readers`` subscriber processes on TOPIC, then the watch for ``wanted`` of them:
    (its exit code, what it said on stdout, on stderr)."""
    lease = DomainLease()
    env = ros_environment(lease.domain, tmp_path / 'ros_log')
    started = []
    try:
        for _ in range(readers):
            reader = subprocess.Popen([sys.executable, '-c', SUBSCRIBER], env=env, text=True,
                                      stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
            started.append(reader)
            Lines(reader.stdout).until('subscribed', timeout=60)
        probe = watch(env, {TOPIC: wanted}, timeout=timeout, stdout=subprocess.PIPE,
                      stderr=subprocess.PIPE, text=True)
        out, err = probe.communicate(timeout=timeout + 60)
        return probe.returncode, out, err
    finally:
        for reader in started:
            stop_process(reader)
        lease.release()


def test_the_watch_says_ready_once_every_reader_is_matched(tmp_path):
    code, out, err = watched(tmp_path, readers=2, wanted=2, timeout=60)
    assert code == 0 and out.strip() == READY, out + err


def test_the_watch_does_not_say_ready_while_a_reader_is_missing(tmp_path):
    # one reader of the two it waits for: it gives up after its timeout and says which
    code, out, err = watched(tmp_path, readers=1, wanted=2, timeout=15)
    assert code == 1 and READY not in out, out + err
    assert f'{TOPIC} has 1 of 2 subscribers' in err, err
