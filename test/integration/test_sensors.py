"""Real sensors: an outside odometry source on the wall clock, without the plant."""

from __future__ import annotations

import os
from pathlib import Path
import subprocess
import sys

import numpy as np
from numpy.testing import assert_allclose
import pytest

from quad_ftc_ros.bags.reader import read_bag
from quad_ftc_ros.core.delays import TABLE_I
from quad_ftc_ros.core.errors import ConfigError
from quad_ftc_ros.core.model import STATE_NAMES
from quad_ftc_ros.core.timebase import seconds_to_ns
from quad_ftc_ros.core.vehicle import load_model_config
from quad_ftc_ros.ros.run.domains import DomainLease
from quad_ftc_ros.ros.run.params_files import STALE_AFTER
from quad_ftc_ros.ros.topics import load_topic_map, parse_topic_map
from test.conftest import play_golden_into_no_plant, processes_on_domain, stop_process
from test.integration.mocap_trajectory import trajectory

CLI = [sys.executable, '-m', 'quad_ftc_ros.cli']
SENSOR_RATE = 100.0        # [Hz]
SENSOR_SECONDS = 2.0       # the sensor publishes its trajectory this long, then stops
PRIMING_SECONDS = 3.5      # the longest it holds the first sample waiting for an answer
RECORD_SECONDS = 6.0       # the run records this long from the first state
FAULT = {'rotor': 2, 'k': 0.5, 'start': 1.0}
SCENARIO = f'''name: mocap_hover
duration: {RECORD_SECONDS}
control_rate: 200.0
reference: {{x: 0.0, y: 0.0, z: 1.0}}
faults: [{{rotor: {FAULT["rotor"]}, k: {FAULT["k"]}, start: {FAULT["start"]}}}]
delays: table1
'''

# A known trajectory, published by a separate process as a motion-capture system would. Like a
# tracker streaming a vehicle at rest, it repeats the first sample until the graph answers one
# (its nodes act once those they feed are matched, which a loaded machine may take seconds
# to do), then runs the trajectory from its second sample.
SENSOR = f'''
import sys, time
import rclpy
from nav_msgs.msg import Odometry
from rclpy.qos import qos_profile_sensor_data
from quad_ftc_ros.ros import conversions
from quad_ftc_ros.ros.qos import CONTRACT_QOS
from test.integration.mocap_trajectory import trajectory
rclpy.init()
node = rclpy.create_node('mocap')
pub = node.create_publisher(Odometry, '/mocap/odom', qos_profile_sensor_data)
answers = []
node.create_subscription(Odometry, '/quad/odom_delayed', answers.append, CONTRACT_QOS)
from test.integration.standin_ready import wait_for_nodes
wait_for_nodes(node, ('recorder', 'delay', 'fault_injector', 'smc_controller'),
               {{pub: 2}})                            # the delay node and the recorder
deadline = time.monotonic() + {PRIMING_SECONDS}
while not answers:
    if time.monotonic() > deadline:
        sys.exit('no answer on /quad/odom_delayed within {PRIMING_SECONDS} s')
    pub.publish(conversions.odometry_from_state(trajectory(0.0), time.time_ns()))
    rclpy.spin_once(node, timeout_sec=1 / {SENSOR_RATE})
start = time.monotonic()
for k in range(1, int({SENSOR_SECONDS} * {SENSOR_RATE})):
    due = start + k / {SENSOR_RATE}
    time.sleep(max(0.0, due - time.monotonic()))
    now = time.time_ns()
    pub.publish(conversions.odometry_from_state(trajectory(k / {SENSOR_RATE}), now))
print('sensor done', flush=True)
'''



@pytest.fixture(scope='module')
def mocap_run(tmp_path_factory):
    """The no-plant graph on the mocap map, fed by a sensor process that stops midway."""
    tmp = tmp_path_factory.mktemp('mocap')
    scenario = tmp / 'mocap_hover.yaml'
    scenario.write_text(SCENARIO)
    lease = DomainLease()
    env = {**os.environ, 'ROS_DOMAIN_ID': str(lease.domain),
           'PYTHONPATH': str(Path(__file__).resolve().parents[2])}
    bag = tmp / 'bag'
    run = subprocess.Popen(CLI + ['run', str(scenario), '--realtime', '--no-plant', '--topics',
                                  'mocap', '--domain', str(lease.domain), '--bag', str(bag)],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        sensor = subprocess.run([sys.executable, '-c', SENSOR], env=env, capture_output=True,
                                text=True, timeout=120, cwd=Path(__file__).resolve().parents[2])
        out, err = run.communicate(timeout=120)
    finally:
        stop_process(run)
        lease.release()
    assert 'sensor done' in sensor.stdout, sensor.stderr
    assert run.returncode == 0, out + err
    return bag, out, lease.domain


def test_delayed_odometry_is_the_sensor_delayed_per_table_i_by_header_stamps(mocap_run):
    bag, out, _ = mocap_run
    data = read_bag(bag)
    source, delayed = data['/mocap/odom'], data['/quad/odom_delayed']
    assert len(source) >= 0.95 * SENSOR_SECONDS * SENSOR_RATE         # best effort, local
    lost = np.flatnonzero(~np.isin(source.stamp_ns, delayed.stamp_ns))
    # How many best-effort samples a loaded machine delivers is not the delay node's to say
    # (another real-time graph beside this one lost 12 in a row): most are answered, and each
    # answer is judged below by its stamps.
    assert len(delayed) >= 0.5 * len(source), ('no answer to the samples', lost)
    # Which sample k each recorded one is (x = sin(k / 200) is increasing; the first, k = 0, is
    # repeated until the graph answers): the sensor's stream is best effort, so the recorder
    # and the delay node may each miss a sample the other has.
    samples = np.array([trajectory(k / SENSOR_RATE)
                        for k in range(int(SENSOR_SECONDS * SENSOR_RATE))])
    recorded_k = np.abs(source.values['state'][:, :1] - samples[:, 0]).argmin(axis=1)
    assert_allclose(source.values['state'], samples[recorded_k], rtol=0, atol=1e-9)
    assert np.all(np.diff(recorded_k) >= 0) and np.all(np.diff(recorded_k[recorded_k > 0]) > 0)
    # The node answers every sample it receives (stamp for stamp), so its answers' stamps are
    # the samples it holds: each release is the newest of those at or before t - tau (before
    # the first, the first). Which sample k a held stamp is: the recorder's, where it has that
    # stamp; else one between the recorded samples around it.
    held = np.asarray(delayed.stamp_ns)
    assert np.all(np.diff(held) > 0)
    for stamp, released in zip(held, delayed.values['state']):
        for i, name in enumerate(STATE_NAMES):
            # Integer nanoseconds, as the node computes: float64 has 256 ns steps at epoch times.
            wanted = int(stamp) - seconds_to_ns(TABLE_I[name])
            newest = held[max(0, int(np.searchsorted(held, wanted, side='right')) - 1)]
            at = int(np.searchsorted(source.stamp_ns, newest))
            if at < len(source) and source.stamp_ns[at] == newest:
                low = high = recorded_k[at]
            else:
                low = recorded_k[at - 1] + 1 if at > 0 else 0
                high = recorded_k[at] - 1 if at < len(source) else len(samples) - 1
                if low > high:              # between two of the first sample's repeats
                    low = high = recorded_k[max(at - 1, 0)]
            candidates = samples[low:high + 1, i]
            assert np.min(np.abs(candidates - released[i])) < 1e-9, (name, stamp)
    assert 'source /mocap/odom: ' in out and 'median' in out


def test_controller_answers_each_state_and_the_fault_schedule_is_applied(mocap_run):
    bag, _, _ = mocap_run
    data = read_bag(bag)
    delayed, commands = data['/quad/odom_delayed'], data['/quad/thrust_cmd']
    applied = data['/quad/thrust_applied']
    answered = np.isin(delayed.stamp_ns, commands.stamp_ns)
    assert answered.all()
    # U1..U4 and F1..F4 go out together, one stamp each; the wall clock that ends the recording
    # may fall between the two publishes of the last answer, so either topic may hold one more.
    effort_stamps = np.asarray(data['/quad/control_effort'].stamp_ns)
    both = min(len(effort_stamps), len(commands))
    assert abs(len(effort_stamps) - len(commands)) <= 1
    assert np.array_equal(effort_stamps[:both], np.asarray(commands.stamp_ns)[:both])
    origin = commands.stamp_ns[0]           # faults count from the first command
    effort = dict(zip(commands.stamp_ns, commands.values['effort']))
    faulted = healthy = 0
    for stamp, produced in zip(applied.stamp_ns, applied.values['effort']):
        k = np.ones(4)
        if stamp - origin >= FAULT['start'] * 1e9:
            k[FAULT['rotor'] - 1] = FAULT['k']
            faulted += 1
        else:
            healthy += 1
        assert_allclose(produced, k * effort[stamp], rtol=0, atol=1e-12)
    assert faulted > 0 and healthy > 0      # both sides of the onset (how many: the start-up)


def test_stale_input_brings_the_fallback_within_the_limit(mocap_run):
    bag, _, domain = mocap_run
    data = read_bag(bag)
    config = load_model_config()
    delayed, commands = data['/quad/odom_delayed'], data['/quad/thrust_cmd']
    last_input = delayed.log_ns[-1]
    fallback = np.all(np.isclose(commands.values['effort'], 0.9 * config.vehicle.hover_thrust),
                      axis=1)
    # An answer carries its state's stamp; a fallback is stamped with the wall clock.
    answers = np.isin(commands.stamp_ns, delayed.stamp_ns)
    assert fallback[~answers].all() and not fallback[answers].any()
    fallback_times = commands.log_ns[~answers]
    # Every fallback comes after an input gap of at least the limit (the recorder sees both
    # through the same DDS hop, so 20 ms of slack covers its own jitter) ...
    for when in fallback_times:
        previous = delayed.log_ns[delayed.log_ns <= when]
        assert len(previous) and (when - previous[-1]) / 1e9 >= STALE_AFTER - 0.02
    # ... and once the sensor stops, the fallback starts within the limit.
    after = fallback_times[fallback_times > last_input]
    assert len(after) > 50
    delay = (after[0] - last_input) / 1e9
    assert STALE_AFTER - 0.01 <= delay <= STALE_AFTER + 0.05, delay
    log = (bag / 'run' / 'smc_controller.log').read_text()
    assert 'stale input: no /quad/odom_delayed for more than 100 ms' in log
    assert 'health: /quad/odom_delayed' in log and 'stamp-to-publish latency median' in log
    assert processes_on_domain(domain) == []


def test_a_golden_bag_played_into_the_no_plant_graph_gives_the_golden_commands(tmp_path):
    # Played at the control rate (the graph sustains it); 20 s of bag, 3 s of margin.
    golden, play, run, bag = play_golden_into_no_plant('paper_fig4_dsf', tmp_path)
    assert play.returncode == 0 and 'played 4000 messages' in play.stdout, play.stderr
    assert run.returncode == 0, run.stdout + run.stderr
    recorded, expected = read_bag(bag), read_bag(golden)
    controller_log = (bag / 'run' / 'smc_controller.log').read_text()
    # The delay node and the controller act on header stamps, never on arrival times, so
    # wall-clock timing cannot change a value: every golden step must come back to 1e-9
    # (what the lockstep graph guarantees); a missing step would be a lost message. One
    # exception: a player stalled past the stale-input limit makes the controller command its
    # fallback (stamped on the wall clock, so not a golden stamp), and the next step's law
    # starts from that thrust, the rotors' true last command (FT-SMC's residual rotor speed);
    # the step after carries 1e-5 of that difference (a stalled player: 4e-3 N, then 7e-8 N).
    for topic, key in (('/quad/odom_delayed', 'state'), ('/quad/thrust_cmd', 'effort'),
                       ('/quad/control_effort', 'wrench'), ('/quad/thrust_applied', 'effort')):
        got, want = recorded[topic], expected[topic]
        keep = np.isin(got.stamp_ns, want.stamp_ns)
        assert keep.sum() == len(want) == 4000, topic
        fallback_then_law = np.flatnonzero(~keep[:-1] & keep[1:]) + 1
        after_fallback = np.zeros(len(got) + 1, dtype=bool)
        after_fallback[fallback_then_law] = True
        after_fallback[fallback_then_law + 1] = True
        exact = ~after_fallback[:-1][keep]
        assert (~keep).sum() == 0 or 'stale input' in controller_log, topic
        assert exact.sum() >= 3990, (topic, 'fallbacks', (~keep).sum())
        assert_allclose(got.values[key][keep][exact], want.values[key][exact], rtol=0,
                        atol=1e-9, err_msg=topic)


@pytest.mark.parametrize('change, message', [
    (('name: /mocap/odom', 'name: mocap/odom'), 'topics.state_in.name: expected an absolute'),
    (('type: nav_msgs/msg/Odometry, qos: sensor_data', 'type: geometry_msgs/msg/PoseStamped, '
      'qos: sensor_data'), 'the state_in role carries nav_msgs/msg/Odometry'),
    (('qos: sensor_data}', 'qos: fast}'), "no QoS profile 'fast'"),
    (('best_effort', 'sometimes'), 'reliability: must be one of reliable, best_effort'),
])
def test_bad_topic_maps_are_refused(tmp_path, change, message):
    text = (Path(load_topic_map('mocap').source)).read_text().replace(*change)
    path = tmp_path / 'map.yaml'
    path.write_text(text)
    done = subprocess.run(CLI + ['run', 'nominal', '--realtime', '--no-plant', '--topics',
                                 str(path), '--bag', str(tmp_path / 'bag')],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2 and message in done.stderr, done.stderr
    assert len(done.stderr.strip().splitlines()) == 1


def test_no_plant_needs_the_wall_clock():
    done = subprocess.run(CLI + ['run', 'nominal', '--no-plant'], capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 2 and '--no-plant needs --realtime' in done.stderr


def test_topic_map_missing_a_role_is_refused():
    data = {'topics': {'state_in': {'name': '/x', 'type': 'nav_msgs/msg/Odometry', 'qos': {}}}}
    with pytest.raises(ConfigError, match='missing role'):
        parse_topic_map(data, 'test')
