"""The no-plant run's summary names what did not arrive: the source, or the commands."""

from __future__ import annotations

import numpy as np
import pytest
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import get_typestore, Stores

from quad_ftc_ros.core.errors import EXIT_FAILED, EXIT_OK
from quad_ftc_ros.ros import conversions
from quad_ftc_ros.ros.conversions.cdr import cdr_bytes
from quad_ftc_ros.ros.run.summary import summarize_wall
from quad_ftc_ros.ros.topics import load_topic_map

MOCAP = load_topic_map('mocap')
TYPES = get_typestore(Stores.ROS2_JAZZY)
START_NS = 1_700_000_000_000_000_000
PERIOD_NS = 10_000_000


def bag_of(path, states: int, commands: int):
    """A bag with ``states`` odometry samples on the map's source and ``commands`` answers."""
    writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    odom = writer.add_connection(MOCAP.name('state_in'), 'nav_msgs/msg/Odometry',
                                 typestore=TYPES)
    cmd = writer.add_connection(MOCAP.name('thrust_cmd'), 'sensor_msgs/msg/JointState',
                                typestore=TYPES)
    for k in range(states):
        stamp = START_NS + k * PERIOD_NS
        msg = conversions.odometry_from_state(np.zeros(12), stamp)
        writer.write(odom, stamp, cdr_bytes(msg, 'nav_msgs/msg/Odometry'))
        if k < commands:
            effort = conversions.joint_state_from_thrusts(np.full(4, 4.0), stamp)
            writer.write(cmd, stamp + 1_000_000, cdr_bytes(effort, 'sensor_msgs/msg/JointState'))
    writer.close()
    return path


@pytest.mark.parametrize('states, commands, said', [
    (1, 1, '1 messages arrived on /mocap/odom'),
    (20, 0, '20 messages arrived on /mocap/odom but no command on /quad/thrust_cmd'),
])
def test_a_run_without_answers_says_which_topic_is_empty(tmp_path, capsys, states, commands,
                                                         said):
    assert summarize_wall(bag_of(tmp_path / 'bag', states, commands), MOCAP) == EXIT_FAILED
    err = capsys.readouterr().err
    assert said in err and len(err.strip().splitlines()) == 1


def test_a_run_with_answers_passes(tmp_path, capsys):
    assert summarize_wall(bag_of(tmp_path / 'bag', 20, 20), MOCAP) == EXIT_OK
    assert 'state stamp -> command at the recorder: median 1.00 ms' in capsys.readouterr().out
