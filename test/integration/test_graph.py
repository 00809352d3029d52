"""The whole graph through `quad-ftc run`: exact bags, both readers, agreement with the library."""

from __future__ import annotations

import subprocess
import sys

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from numpy.testing import assert_allclose, assert_array_equal
import pytest

from quad_ftc_ros.bags.messages import efforts_from_wrench_rows
from quad_ftc_ros.bags.reader import read_bag
from quad_ftc_ros.core.closed_loop import simulate
from quad_ftc_ros.core.scenario import load_scenario
from quad_ftc_ros.ros.topics import PER_STEP_TOPICS

SCENARIO = 'paper_fig4_dsf'


@pytest.fixture(scope='module')
def dsf_run(tmp_path_factory):
    bag = tmp_path_factory.mktemp('graph') / 'dsf'
    done = subprocess.run([sys.executable, '-m', 'quad_ftc_ros.cli', 'run', SCENARIO,
                           '--bag', str(bag)], capture_output=True, text=True, timeout=300)
    return bag, done


@pytest.fixture(scope='module')
def dsf_bag(dsf_run):
    bag, done = dsf_run
    assert done.returncode == 0, done.stdout + done.stderr
    return read_bag(bag)


def test_run_succeeds_and_prints_metrics_from_the_bag(dsf_run):
    bag, done = dsf_run
    assert done.returncode == 0, done.stdout + done.stderr
    assert 'real-time factor' in done.stdout and 'x settling 2% [s]' in done.stdout
    assert str(bag) in done.stdout
    assert (bag / 'metadata.yaml').is_file() and list(bag.glob('*.mcap'))


def test_bag_holds_one_message_per_topic_per_step_with_matching_stamps(dsf_bag):
    scenario = load_scenario(SCENARIO)
    expected = scenario.stamps_ns()
    for topic in PER_STEP_TOPICS:
        data = dsf_bag[topic]
        assert len(data) == scenario.steps, topic
        assert_array_equal(data.stamp_ns, expected, err_msg=topic)
        assert_array_equal(data.log_ns, expected, err_msg=topic)   # log time = sim time


def test_mcap_reader_decodes_the_bag_from_its_own_schemas(dsf_run, dsf_bag):
    bag, _ = dsf_run
    counts: dict[str, int] = {}
    last_x = None
    with open(next(bag.glob('*.mcap')), 'rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            assert schema.encoding == 'ros2msg'
            assert schema.name == dsf_bag[channel.topic].msgtype
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            if channel.topic == '/quad/odom':
                last_x = decoded.pose.pose.position.x
                assert message.log_time == decoded.header.stamp.sec * 10**9 + \
                    decoded.header.stamp.nanosec
    assert {t: counts[t] for t in PER_STEP_TOPICS} == {t: 4000 for t in PER_STEP_TOPICS}
    assert last_x == dsf_bag['/quad/odom'].values['state'][-1, 0]


def test_graph_and_library_agree_to_1e9(dsf_bag):
    result = simulate(load_scenario(SCENARIO))
    assert_allclose(dsf_bag['/quad/odom'].values['state'], result.state, rtol=0, atol=1e-9)
    assert_allclose(dsf_bag['/quad/odom_delayed'].values['state'], result.state_delayed,
                    rtol=0, atol=1e-9)
    assert_allclose(dsf_bag['/quad/thrust_cmd'].values['effort'], result.thrust_cmd,
                    rtol=0, atol=1e-9)
    assert_allclose(dsf_bag['/quad/thrust_applied'].values['effort'], result.thrust_applied,
                    rtol=0, atol=1e-9)
    assert_allclose(dsf_bag['/quad/fault_state'].values['position'], result.fault_k, atol=0)
    efforts = efforts_from_wrench_rows(dsf_bag['/quad/control_effort'].values['wrench'],
                          result.config.vehicle.arm_length)
    assert_allclose(efforts, result.effort, rtol=0, atol=1e-9)


def test_the_vehicle_markers_are_recorded_every_tenth_step_and_decode(dsf_run, dsf_bag):
    """/quad/markers (a decimated topic, N in the bag's metadata), read by the independent
    mcap reader: the vehicle at the step's state, rotors coloured by the applied thrust."""
    bag, _ = dsf_run
    every = int(dsf_bag.custom_data['quad_ftc_ros.markers_every'])
    assert every == 10
    result = simulate(load_scenario(SCENARIO))
    vehicle = result.config.vehicle
    seen = 0
    with open(next(bag.glob('*.mcap')), 'rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        for schema, _, message, decoded in reader.iter_decoded_messages(topics=['/quad/markers']):
            assert schema.name == 'visualization_msgs/msg/MarkerArray'
            body, arms, rotors, reference = decoded.markers
            stamp = body.header.stamp.sec * 10**9 + body.header.stamp.nanosec
            assert message.log_time == stamp and stamp % (every * 5_000_000) == 0
            k = stamp // 5_000_000
            assert body.header.frame_id == 'world'
            assert abs(body.pose.position.x - result.state[k, 0]) < 1e-9
            share = result.thrust_applied[k] / vehicle.max_thrust
            assert_allclose([c.r for c in rotors.colors], share, atol=1e-6)
            assert (reference.pose.position.x, reference.pose.position.y) == (10.0, 10.0)
            seen += 1
    assert seen == 400 == len(dsf_bag['/quad/markers'])
