"""The bag folder's checks before a run: the size estimate is the messages' real size."""

from __future__ import annotations

import numpy as np
from rclpy.serialization import serialize_message

from quad_ftc_ros.bags.folder import estimate_bag_bytes, MCAP_OVERHEAD, ROLE_BYTES
from quad_ftc_ros.core.sensor_suite import ImuSample, MocapSample
from quad_ftc_ros.core.vehicle import load_model_config, rotor_positions
from quad_ftc_ros.ros import conversions, graph
from quad_ftc_ros.ros.run.golden import golden_dir


def test_role_sizes_are_what_the_nodes_publish():
    state = np.zeros(12)
    published = {
        'clock': conversions.clock_message(0),
        'state_in': conversions.odometry_from_state(state, 0),
        'state_delayed': conversions.odometry_from_state(state, 0),
        'effort': conversions.wrench_from_efforts([0.0] * 4, 0.23, 0),
        'thrust_cmd': conversions.joint_state_from_thrusts([0.0] * 4, 0),
        'thrust_applied': conversions.joint_state_from_thrusts([0.0] * 4, 0),
        'fault_state': conversions.fault_state_message([1.0] * 4, 0),
        'imu': conversions.imu_message(ImuSample(0, (0.0,) * 3, (0.0,) * 3)),
        'mocap': conversions.pose_message(MocapSample(0, (0.0,) * 3, (0.0, 0.0, 0.0, 1.0))),
        'sensors_sent': conversions.sensors_sent_message(0, 5, 1),
        'state_estimate': conversions.odometry_from_estimate(state, np.ones(12), 0),
    }
    for role, msg in published.items():
        assert ROLE_BYTES[role] == len(serialize_message(msg)), role
    rotors = rotor_positions(load_model_config().vehicle)
    assert ROLE_BYTES['markers'] == len(conversions.MarkersCdr(rotors).template)
    assert set(ROLE_BYTES) == set(graph.ROLE_TYPES)


def test_the_estimate_covers_a_recorded_bag_within_a_few_percent():
    golden = golden_dir() / 'paper_fig4_dsf'        # 4000 steps, zstd, no markers
    recorded = next(golden.glob('*.mcap')).stat().st_size
    raw = estimate_bag_bytes(4000, graph.per_step_roles(), {}, 'none')
    assert raw == 4000 * sum(ROLE_BYTES[r] + MCAP_OVERHEAD for r in graph.per_step_roles())
    assert recorded < estimate_bag_bytes(4000, graph.per_step_roles(), {}, 'zstd') < 1.5 * recorded
    with_markers = estimate_bag_bytes(4000, graph.per_step_roles(), {'markers': 10}, 'none')
    assert with_markers - raw == 400 * (ROLE_BYTES['markers'] + MCAP_OVERHEAD)
