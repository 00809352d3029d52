"""The vehicle markers for 3D views: the bytes the plant publishes are the MarkerArray."""

from __future__ import annotations

import numpy as np
from rclpy.serialization import deserialize_message, serialize_message
from visualization_msgs.msg import MarkerArray

from quad_ftc_ros.bags import messages
from quad_ftc_ros.core.reference import Reference
from quad_ftc_ros.core.vehicle import load_model_config, rotor_positions
from quad_ftc_ros.ros import conversions

OS4_ROTORS = rotor_positions(load_model_config().vehicle)


def test_the_markers_bytes_are_the_markers_message():
    cdr = conversions.MarkersCdr(OS4_ROTORS)
    rng = np.random.default_rng(2)
    for k in range(20):
        state = rng.normal(scale=0.5, size=12)
        thrusts = rng.uniform(-0.5, 3.0, 4)             # outside [0, F_max] too
        reference = Reference(*rng.normal(size=4))
        stamp = int(rng.integers(0, 2**60))            # within the int32 seconds of a stamp
        raw = cdr.fill(state, thrusts, 2.54, reference, stamp)
        message = conversions.markers_from_state(state, thrusts, 2.54, reference, stamp,
                                                 conversions.markers_message(OS4_ROTORS))
        wire = deserialize_message(serialize_message(message), MarkerArray)
        assert deserialize_message(raw, MarkerArray) == wire, k
        assert messages.header_stamp_ns(raw, messages.MARKERS_TYPE) == stamp


def test_rotors_are_coloured_by_their_share_of_f_max_and_sit_on_the_arms():
    message = conversions.markers_from_state(np.zeros(12), [0.0, 2.54, 1.27, 5.0], 2.54,
                                             Reference(x=1.0), 0,
                                             conversions.markers_message(OS4_ROTORS))
    body, arms, rotors, reference = message.markers
    assert [m.header.frame_id for m in message.markers] == ['world'] * 4
    assert [(c.r, c.b) for c in rotors.colors] == [(0.0, 1.0), (1.0, 0.0), (0.5, 0.5),
                                                   (1.0, 0.0)]
    assert [(p.x, p.y) for p in rotors.points] == [(0.23, 0.0), (0.0, -0.23), (-0.23, 0.0),
                                                   (0.0, 0.23)]
    assert len(arms.points) == 4 and reference.pose.position.x == 1.0


def test_the_markers_draw_the_vehicles_own_geometry():
    """An X frame's rotors sit where its file puts them, and its arms join the rotors across
    the centre (PX4 quad-X: 1 front right with 2 rear left, 3 front left with 4 rear right)."""
    x450 = load_model_config('rflymad_x450').vehicle
    body, arms, rotors, _ = conversions.markers_message(rotor_positions(x450)).markers
    assert [(p.x, p.y, p.z) for p in rotors.points] == rotor_positions(x450)
    a = 0.159099
    assert [(p.x, p.y) for p in arms.points] == [(a, -a), (-a, a), (a, a), (-a, -a)]
    assert len(conversions.MarkersCdr(rotor_positions(x450)).template) == len(
        conversions.MarkersCdr(OS4_ROTORS).template)


def test_cdr_bytes_are_what_a_bag_reader_takes_where_rclpys_are_not():
    import pytest
    from rosbags.serde import SerdeError
    from rosbags.typesys import get_typestore, Stores

    from quad_ftc_ros.core.estimators.base import FaultEstimate

    store = get_typestore(Stores.ROS2_JAZZY)
    thrust = conversions.joint_state_from_thrusts([1.0, 2.0, 3.0, 4.0], 5_000_000)
    with pytest.raises(SerdeError):          # rclpy pads after the empty position, velocity
        store.deserialize_cdr(serialize_message(thrust), 'sensor_msgs/msg/JointState')
    back = store.deserialize_cdr(conversions.cdr_bytes(thrust, 'sensor_msgs/msg/JointState'),
                                 'sensor_msgs/msg/JointState')
    assert list(back.effort) == [1.0, 2.0, 3.0, 4.0] and back.name == conversions.ROTOR_NAMES
    assert back.header.stamp.nanosec == 5_000_000 and back.header.frame_id == 'base_link'
    estimate = FaultEstimate(np.array([0.5, 1, 1, 1]), np.zeros(4), np.array([1, 0, 0, 0]))
    status = store.deserialize_cdr(conversions.cdr_bytes(
        conversions.decision_diagnostics('n', estimate, 7), 'diagnostic_msgs/msg/DiagnosticArray'),
        'diagnostic_msgs/msg/DiagnosticArray').status
    assert [s.level for s in status] == [2, 0, 0, 0]          # a byte, as an int
    assert status[0].message == 'declared faulty: loss of effectiveness'
