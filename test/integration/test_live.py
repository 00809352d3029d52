"""The live view: a run with --live serves its topics on a Foxglove WebSocket server while it
flies; a plain WebSocket client (subprotocol foxglove.sdk.v1) subscribes to /quad/odom and
decodes what it receives, as the ROS 2 messages they are, with rosbags."""

from __future__ import annotations

import asyncio
import json
import socket
import struct
import subprocess
import sys
import time

import numpy as np
from rosbags.typesys import get_typestore, Stores
from tornado.httpclient import HTTPRequest
from tornado.websocket import websocket_connect

from quad_ftc_ros.bags.reader import read_bag
from quad_ftc_ros.core.model import STATE_NAMES
from test.conftest import stop_process

CLI = [sys.executable, '-m', 'quad_ftc_ros.cli']
SUBPROTOCOL = 'foxglove.sdk.v1'
MESSAGE_DATA = 0x01        # the server's binary opcode for a subscribed message
WANTED = 300               # messages of /quad/odom the client takes, then it leaves


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(('127.0.0.1', 0))
        return probe.getsockname()[1]


async def watch(port: int, topic: str, deadline: float, run: subprocess.Popen):
    """Connect (the server comes up with the recorder), subscribe to ``topic``, return its
    channel as advertised and the (log time, payload) of WANTED messages."""
    request = HTTPRequest(f'ws://127.0.0.1:{port}', request_timeout=5.0)
    while True:
        try:
            connection = await websocket_connect(request, subprotocols=[SUBPROTOCOL])
            break
        except OSError:
            assert run.poll() is None, 'the run ended before its live view could be reached'
            assert time.monotonic() < deadline, 'no live view within the deadline'
            await asyncio.sleep(0.05)
    assert connection.selected_subprotocol == SUBPROTOCOL
    channel, received = None, []
    while len(received) < WANTED:
        frame = await asyncio.wait_for(connection.read_message(), deadline - time.monotonic())
        assert frame is not None, 'the server closed the connection'
        if isinstance(frame, str):
            message = json.loads(frame)
            if message['op'] == 'advertise' and channel is None:
                found = [c for c in message['channels'] if c['topic'] == topic]
                if found:
                    channel = found[0]
                    connection.write_message(json.dumps({'op': 'subscribe', 'subscriptions': [
                        {'id': 7, 'channelId': channel['id']}]}))
            continue
        opcode, subscription, log_time = struct.unpack_from('<BIQ', frame)
        if opcode == MESSAGE_DATA:
            assert subscription == 7
            received.append((log_time, bytes(frame[13:])))
    connection.close()
    return channel, received


def test_a_live_run_serves_its_odometry_to_a_websocket_client(tmp_path):
    port, bag = free_port(), tmp_path / 'bag'
    run = subprocess.Popen(CLI + ['run', 'nominal', '--live', str(port), '--bag', str(bag)],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        channel, received = asyncio.run(watch(port, '/quad/odom', time.monotonic() + 120, run))
        out, err = run.communicate(timeout=300)
    finally:
        stop_process(run)
    assert run.returncode == 0, out + err
    assert f'live view: ws://127.0.0.1:{port}' in out
    assert (channel['encoding'], channel['schemaName'], channel['schemaEncoding']) == (
        'cdr', 'nav_msgs/msg/Odometry', 'ros2msg')
    assert 'geometry_msgs/PoseWithCovariance pose' in channel['schema']
    typestore = get_typestore(Stores.ROS2_JAZZY)
    recorded = read_bag(bag)['/quad/odom']
    state_at = dict(zip(recorded.stamp_ns.tolist(), recorded.values['state']))
    x, z = STATE_NAMES.index('x'), STATE_NAMES.index('z')
    stamps = []
    for log_time, payload in received:
        msg = typestore.deserialize_cdr(payload, 'nav_msgs/msg/Odometry')
        stamp = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
        assert log_time == stamp            # lockstep: logged at the header stamp, as the bag
        position = msg.pose.pose.position
        np.testing.assert_array_equal([position.x, position.z], state_at[stamp][[x, z]])
        stamps.append(stamp)
    assert len(stamps) == WANTED and np.all(np.diff(stamps) == 5_000_000)   # none lost


def test_a_live_port_that_is_taken_is_refused_before_any_node_starts(tmp_path):
    with socket.socket() as taken:
        taken.bind(('127.0.0.1', 0))
        taken.listen()
        port = taken.getsockname()[1]
        done = subprocess.run(CLI + ['run', 'nominal', '--live', str(port), '--bag',
                                     str(tmp_path / 'bag')], capture_output=True, text=True,
                              timeout=60)
    assert done.returncode == 2, done.stdout + done.stderr
    assert f'--live {port}: 127.0.0.1:{port} cannot be served' in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1 and 'ROS_DOMAIN_ID' not in done.stdout
