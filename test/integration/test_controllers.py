"""Every law in the real graph: the built-ins and a plug-in installed from its own package, the
same numbers as in process, replayable, and a broken law named in one line."""

from __future__ import annotations

import importlib
from pathlib import Path
import re
import shlex
import shutil
import subprocess
import sys
import textwrap

from nav_msgs.msg import Odometry
import numpy as np
from numpy.testing import assert_allclose
import pyarrow.parquet as pq
import pytest
from rclpy.executors import SingleThreadedExecutor
from sensor_msgs.msg import JointState
import yaml

from quad_ftc_ros.bags.diff import first_divergence
from quad_ftc_ros.bags.reader import read_bag
from quad_ftc_ros.campaigns.sweeps import fault_envelope
from quad_ftc_ros.core.closed_loop import simulate
from quad_ftc_ros.core.controllers import registry
from quad_ftc_ros.core.controllers.host import ControllerHost
from quad_ftc_ros.core.controllers.registry import parse_controller
from quad_ftc_ros.core.scenario import load_scenario
from quad_ftc_ros.core.vehicle import load_model_config
from quad_ftc_ros.ros import conversions
from quad_ftc_ros.ros.qos import CONTRACT_QOS
from quad_ftc_ros.ros.run.replay import replay_node
from test.conftest import REPO, spin_until

CLI = [sys.executable, '-m', 'quad_ftc_ros.cli']
CONFIG = load_model_config()
SCENARIO = textwrap.dedent('''\
    name: law_check
    duration: 2.0
    reference: {x: 1.0, y: -1.0, z: 0.5, yaw: 0.2}
    faults:
      - {rotor: 3, k: 0.7, start: 0.5}
    delays: table1
    ''')
def cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(CLI + list(args), capture_output=True, text=True, timeout=300)


def pip(*args: str) -> None:
    done = subprocess.run([sys.executable, '-m', 'pip', *args, '--quiet'],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr


@pytest.fixture(scope='module')
def plugin_laws(tmp_path_factory):
    """The README's worked example and a package of broken laws (test/plugins), copied out of
    the repository and pip-installed into this venv (not editable: as a user would install
    them) for the tests of this module."""
    folder = tmp_path_factory.mktemp('plugins')
    packages = [REPO / 'examples' / 'quad_ftc_hover_law',
                REPO / 'test' / 'plugins' / 'quad_ftc_test_laws']
    copies = [shutil.copytree(package, folder / package.name,
                              ignore=shutil.ignore_patterns('__pycache__', '*.egg-info', 'build'))
              for package in packages]
    pip('install', '--no-deps', *map(str, copies))
    forget_installed_laws()
    yield
    pip('uninstall', '-y', 'quad-ftc-hover-law', 'quad-ftc-test-laws')
    forget_installed_laws()


def forget_installed_laws() -> None:
    """This test process looked up the installed laws before (they are cached per process)."""
    importlib.invalidate_caches()
    registry.LAWS.cache_clear()


@pytest.fixture
def scenario_file(tmp_path) -> Path:
    path = tmp_path / 'law_check.yaml'
    path.write_text(SCENARIO)
    return path


def assert_graph_equals_library(bag: Path, scenario_file: Path, law: str) -> None:
    data = read_bag(bag)
    result = simulate(load_scenario(str(scenario_file), controller=law), CONFIG)
    assert len(data['/quad/odom']) == 400
    assert_allclose(data['/quad/odom'].values['state'], result.state, rtol=0, atol=1e-9)
    assert_allclose(data['/quad/thrust_cmd'].values['effort'], result.thrust_cmd, rtol=0,
                    atol=1e-9)
    assert_allclose(data['/quad/thrust_applied'].values['effort'], result.thrust_applied,
                    rtol=0, atol=1e-9)


@pytest.mark.parametrize('law', ['lqr', 'aftsmc'])
def test_a_built_in_law_in_the_graph_equals_the_library(tmp_path, scenario_file, law):
    bag = tmp_path / 'bag'
    done = cli('run', str(scenario_file), '--controller', law, '--bag', str(bag))
    assert done.returncode == 0, done.stdout + done.stderr
    assert f'{law}, lockstep' in done.stdout
    assert f'control law: {law}' in (bag / 'run' / 'smc_controller.log').read_text()
    assert_graph_equals_library(bag, scenario_file, law)


def test_a_plugin_law_runs_by_name_in_process_in_the_graph_and_replays(
        plugin_laws, tmp_path, scenario_file):
    sim = cli('sim', str(scenario_file), '--controller', 'cascaded_pd')
    assert sim.returncode == 0 and 'cascaded_pd' in sim.stdout, sim.stderr
    separate, composed = tmp_path / 'separate', tmp_path / 'composed'
    for bag, extra in ((separate, []), (composed, ['--composed'])):
        done = cli('run', str(scenario_file), '--controller', 'cascaded_pd', '--bag', str(bag),
                   *extra)
        assert done.returncode == 0, done.stdout + done.stderr
        assert_graph_equals_library(bag, scenario_file, 'cascaded_pd')
    reports, failures = replay_node(separate, 'smc_controller', CONFIG)
    assert failures == []
    assert first_divergence(reports) is None, first_divergence(reports)
    # and in a sweep (a plug-in that does not run batches goes run by run)
    scenario = load_scenario(str(scenario_file), controller='cascaded_pd')
    envelope = fault_envelope(scenario, ks=[1.0, 0.9], rotors=(1,), workers=1)
    assert set(envelope) == {1}


def test_a_plugin_that_raises_is_refused_before_the_graph_starts(plugin_laws, tmp_path,
                                                                 scenario_file):
    for command in (['sim'], ['run', '--bag', str(tmp_path / 'bag')]):
        done = cli(*command[:1], str(scenario_file), *command[1:], '--controller', 'raising')
        assert done.returncode == 2, done.stdout + done.stderr
        lines = done.stderr.strip().splitlines()
        assert lines == [f"quad-ftc {command[0]}: error: controller 'raising' at 0.000 s: "
                         "update raised KeyError: 'gain table'"], done.stderr
        assert 'ROS_DOMAIN_ID' not in done.stdout
    assert not (tmp_path / 'bag').exists()


FAILURES = {
    'late_nan': "controller 'late_nan' failed at 0.500 s: non-finite efforts [nan, nan, nan, "
                "nan] for a finite state; the fallback thrust flew from then on",
    'late_raise': "controller 'late_raise' failed at 0.500 s: update raised ZeroDivisionError: "
                  "division by zero; the fallback thrust flew from then on"}


@pytest.mark.parametrize('law', FAILURES)
@pytest.mark.parametrize('composed', [False, True], ids=['separate', 'composed'])
def test_a_law_that_fails_mid_run_flies_the_fallback_to_the_end_and_the_run_says_so(
        plugin_laws, tmp_path, scenario_file, law, composed):
    # No fault: these laws hold no attitude, and a fault would tumble the vehicle.
    scenario_file.write_text(SCENARIO.replace('faults:\n  - {rotor: 3, k: 0.7, start: 0.5}\n',
                                              'faults: []\n'))
    assert 'faults: []' in scenario_file.read_text()
    bag = tmp_path / 'bag'
    done = cli('run', str(scenario_file), '--controller', law, '--bag', str(bag),
               *(['--composed'] if composed else []))
    assert done.returncode == 1, done.stdout + done.stderr
    assert done.stderr.splitlines() == [f'quad-ftc run: {FAILURES[law]}'], done.stderr
    assert 'from the bag' in done.stdout                # the run finished and was summarized
    data = read_bag(bag)
    assert data.failures == [FAILURES[law]]
    commands = data['/quad/thrust_cmd']
    late = commands.stamp_ns >= 500_000_000
    assert late.sum() == 300                            # every step answered, none lost
    assert_allclose(commands.values['effort'][late], 0.9 * CONFIG.vehicle.hover_thrust)
    assert_allclose(commands.values['effort'][~late], CONFIG.vehicle.hover_thrust)
    # the in-process loop flies the same fallback and says the same
    result = simulate(load_scenario(str(scenario_file), controller=law), CONFIG)
    assert result.law_failure == FAILURES[law]
    assert_allclose(data['/quad/odom'].values['state'], result.state, rtol=0, atol=1e-9)
    sim = cli('sim', str(scenario_file), '--controller', law)
    assert sim.returncode == 1 and sim.stderr == f'quad-ftc sim: {FAILURES[law]}\n', sim.stderr
    info = cli('info', str(bag))
    assert info.returncode == 0 and f'Failed:       {FAILURES[law]}' in info.stdout
    compared = cli('compare', str(bag))
    assert compared.returncode == 0 and f'law_check ({law}): {FAILURES[law]}' in compared.stdout


def test_an_active_law_waits_for_the_fault_state_of_its_stamp(start_node, ros):
    """aftsmc alone: the odometry of t_k is answered only once /quad/fault_state of t_(k-1)
    has come, and with that state."""
    period = 5_000_000
    start_node('quad_ftc_ros.ros.nodes.smc_controller',
               {'controller': 'aftsmc', 'min_subscribers': {'effort': 0, 'thrust_cmd': 0}})
    node = ros.create_node('fault_probe')
    odom = node.create_publisher(Odometry, '/quad/odom_delayed', CONTRACT_QOS)
    faults = node.create_publisher(JointState, '/quad/fault_state', CONTRACT_QOS)
    received = []
    node.create_subscription(JointState, '/quad/thrust_cmd', received.append, CONTRACT_QOS)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        assert spin_until(executor, lambda: odom.get_subscription_count() > 0
                          and faults.get_subscription_count() > 0, 20.0)
        state = np.zeros(12)
        state[4] = -0.05
        odom.publish(conversions.odometry_from_state(state, 0))
        assert spin_until(executor, lambda: len(received) == 1, 10.0)   # t_0: nothing to wait
        odom.publish(conversions.odometry_from_state(state, period))
        assert not spin_until(executor, lambda: len(received) == 2, 1.0)  # waits for t_0's
        k = [0.6, 1.0, 1.0, 1.0]
        faults.publish(conversions.fault_state_message(k, 0))
        assert spin_until(executor, lambda: len(received) == 2, 10.0)
        host = ControllerHost(parse_controller('aftsmc', 'test'), CONFIG.vehicle,
                              control_rate=200.0)
        reference = load_scenario('nominal').reference.__class__()
        host.step(0, state, reference, np.ones(4))
        expected = host.step(period, state, reference, np.array(k)).thrusts
        assert_allclose(received[1].effort, expected, rtol=0, atol=1e-12)
        assert conversions.ns_from_time(received[1].header.stamp) == period
    finally:
        executor.shutdown()
        node.destroy_node()


def test_the_readmes_plugin_law_installs_and_flies_exactly_as_written(tmp_path):
    """The README's section "Write a control law", taken as its text says: the files from its
    code blocks (each names its path in its first line), the empty files its layout lists, then
    its commands, run as written from the folder that holds my_laws/ (.venv/bin/ is this venv's
    bin/)."""
    text = (REPO / 'README.md').read_text()
    section = text.split('\n## Write a control law\n', 1)[1].split('\n## ', 1)[0]
    blocks = re.findall(r'```(\w*)\n(.*?)```', section, re.S)
    layout, *files, (_, commands) = blocks
    assert [kind for kind, _ in files] == ['python', 'toml']
    for line in layout[1].splitlines():
        if '(empty)' in line:
            path = tmp_path / 'my_laws' / line.split()[0]
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text('')
    for _, body in files:
        first, _, rest = body.partition('\n')
        assert first.startswith('# my_laws/'), first
        path = tmp_path / first[2:]
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(body)
    bin_dir = str(Path(sys.executable).parent) + '/'
    try:
        outputs = []
        for command in commands.strip().splitlines():
            argv = shlex.split(command.replace('.venv/bin/', bin_dir))
            done = subprocess.run(argv, capture_output=True, text=True, cwd=tmp_path,
                                  timeout=600)
            assert done.returncode == 0, (command, done.stdout[-2000:], done.stderr[-2000:])
            outputs.append(done.stdout)
        _, sim, run, compare = outputs
        assert 'in process, my_hover' in sim
        assert 'my_hover, lockstep' in run and '4000 on each of the 7 per-step topics' in run
        assert re.search(r'(?m)^my_hover\s+hover_fault', compare), compare
    finally:
        pip('uninstall', '-y', 'my-laws')
        forget_installed_laws()


CAMPAIGN_OF_LAWS = textwrap.dedent('''\
    name: failing_laws
    base: {base}
    set: {{duration: 1.0, faults: []}}
    grid:
      controller.name: [hover, late_raise, late_nan, broken]
      reference.z: [0.0, 0.2]
    ''')


def test_a_campaign_keeps_going_past_failing_laws_and_counts_them(plugin_laws, tmp_path,
                                                                    scenario_file):
    campaign = tmp_path / 'failing_laws.yaml'
    campaign.write_text(CAMPAIGN_OF_LAWS.format(base=scenario_file))
    out = tmp_path / 'out'
    done = cli('campaign', str(campaign), '--out', str(out), '--workers', '2', '--chunk', '3')
    assert done.returncode == 1, done.stdout + done.stderr
    text = done.stdout + done.stderr
    assert 'Traceback' not in text and 'distributed' not in text, text
    *progress, last = done.stderr.splitlines()
    assert all(line.startswith('campaign failing_laws: ') for line in progress), done.stderr
    assert last == ("quad-ftc campaign: 6 runs failed (status error): c2, c3, c4, c5, c6 and 1 "
                    f"more; c2: {FAILURES['late_raise']}"), done.stderr
    rows = {row['run_id']: row for row in pq.read_table(out / 'results.parquet').to_pylist()}
    assert len(rows) == 8
    by_law = {}
    for row in rows.values():
        by_law.setdefault(row['controller.name'], set()).add((row['status'], row['error']))
    assert by_law['hover'] == {('ok', '')}
    assert by_law['late_raise'] == {('error', FAILURES['late_raise'])}
    assert by_law['late_nan'] == {('error', FAILURES['late_nan'])}
    (status, error), = by_law['broken']
    assert status == 'error' and error == ('the simulation raised ConfigError: controller: '
                                           'broken: its factory raised RuntimeError: no '
                                           'licence file'), error
    again = cli('campaign', str(campaign), '--out', str(out), '--resume')
    assert again.returncode == 1 and 'nothing to do' in again.stdout, again.stdout + again.stderr
    retried = cli('campaign', str(campaign), '--out', str(out), '--resume', '--retry-errors')
    assert retried.returncode == 1 and '6 runs on' in retried.stdout, retried.stdout
    assert sorted(pq.read_table(out / 'results.parquet').column('run_id').to_pylist()) == \
        sorted(rows)                                    # the error rows replaced, not added
    compared = cli('compare', '--laws', 'hover', 'late_raise', '--scenarios', str(scenario_file))
    assert compared.returncode == 1, compared.stdout + compared.stderr
    assert compared.stderr.splitlines() == [f"quad-ftc compare: law_check: "
                                            f"{FAILURES['late_raise']}"], compared.stderr


ESTIMATOR_FAILURE = ("estimator 'late_raise_estimator' failed at 0.500 s: update raised "
                     'RuntimeError: covariance not positive definite; its last good estimate '
                     'was held from then on')


def test_an_estimator_that_fails_mid_run_is_held_and_every_command_says_so(
        plugin_laws, tmp_path, scenario_file):
    scenario_file.write_text(SCENARIO + 'controller: aftsmc\nestimator: late_raise_estimator\n')
    bag = tmp_path / 'bag'
    done = cli('run', str(scenario_file), '--bag', str(bag))
    assert done.returncode == 1, done.stdout + done.stderr
    assert done.stderr.splitlines() == [f'quad-ftc run: {ESTIMATOR_FAILURE}'], done.stderr
    data = read_bag(bag)
    assert data.failures == [ESTIMATOR_FAILURE]
    assert len(data['/quad/fault_estimate']) == 400          # held, every step answered
    result = simulate(load_scenario(str(scenario_file)), CONFIG)
    assert result.estimator_failure == ESTIMATOR_FAILURE
    assert_allclose(data['/quad/odom'].values['state'], result.state, rtol=0, atol=1e-9)
    sim = cli('sim', str(scenario_file))
    assert sim.returncode == 1 and sim.stderr == f'quad-ftc sim: {ESTIMATOR_FAILURE}\n'
    campaign = tmp_path / 'estimators.yaml'
    campaign.write_text(f'name: estimators\nbase: {scenario_file}\n'
                        'grid: {estimator.name: [ekf, late_raise_estimator]}\n')
    ran = cli('campaign', str(campaign), '--out', str(tmp_path / 'out'), '--workers', '1')
    assert ran.returncode == 1, ran.stdout + ran.stderr
    rows = pq.read_table(tmp_path / 'out' / 'results.parquet').to_pylist()
    by = {row['estimator.name']: row for row in rows}
    assert by['ekf']['status'] == 'ok' and by['ekf']['isolated'] == 1.0
    assert by['late_raise_estimator']['status'] == 'error'
    assert by['late_raise_estimator']['error'] == ESTIMATOR_FAILURE
    # replayed, the node fails again: said, and no PASS
    replayed = cli('replay', str(bag), '--node', 'fault_estimator')
    assert replayed.returncode == 1, replayed.stdout + replayed.stderr
    assert replayed.stdout.splitlines()[0] == (f'FAIL fault_estimator: during the replay '
                                               f'{ESTIMATOR_FAILURE}'), replayed.stdout
    assert 'PASS' not in replayed.stdout


NAN_DECISIONS = ("estimator 'nan_decisions' failed at 0.500 s: decisions [nan, nan, nan, nan] "
                 'are not each one of 0, 1, 2 (0 healthy, 1 loss of effectiveness, 2 stuck); its '
                 'last good estimate was '
                 'held from then on')


def test_nan_decisions_fail_the_graph_and_the_campaign_row(plugin_laws, tmp_path,
                                                           scenario_file):
    scenario_file.write_text(SCENARIO + 'controller: aftsmc\nestimator: nan_decisions\n')
    bag = tmp_path / 'bag'
    done = cli('run', str(scenario_file), '--composed', '--bag', str(bag))
    assert done.returncode == 1, done.stdout + done.stderr
    assert done.stderr.splitlines() == [f'quad-ftc run: {NAN_DECISIONS}'], done.stderr
    assert re.search(r'false alarm +no', done.stdout), done.stdout
    decisions = read_bag(bag)['/quad/fault_estimate'].values['velocity']
    assert not decisions.any()                              # nothing was read as declared
    campaign = tmp_path / 'nan.yaml'
    campaign.write_text(f'name: nan\nbase: {scenario_file}\n'
                        'grid: {estimator.name: [ekf, nan_decisions]}\n')
    ran = cli('campaign', str(campaign), '--out', str(tmp_path / 'out'), '--workers', '1')
    assert ran.returncode == 1, ran.stdout + ran.stderr
    by = {row['estimator.name']: row for row in
          pq.read_table(tmp_path / 'out' / 'results.parquet').to_pylist()}
    assert by['ekf']['status'] == 'ok'
    assert by['nan_decisions']['status'] == 'error'
    assert by['nan_decisions']['error'] == NAN_DECISIONS


def test_an_estimator_too_slow_for_the_wall_clock_is_one_line(plugin_laws, tmp_path,
                                                               scenario_file):
    """50 ms a step against a 5 ms period: the node stops with one line, the run fails;
    the graph does not stall behind it."""
    scenario_file.write_text(SCENARIO + 'controller: aftsmc\nestimator: slow_estimator\n')
    done = cli('run', str(scenario_file), '--realtime', '--bag', str(tmp_path / 'bag'))
    assert done.returncode == 1, done.stdout + done.stderr
    line = re.search(r"estimator 'slow_estimator' took ([\d.]+) ms of processor time per period "
                     r"of input, "
                     r'the period is 5 ms: it cannot keep up on the wall clock',
                     done.stdout + done.stderr)
    assert line and float(line.group(1)) >= 50.0, done.stdout + done.stderr
    assert 'node fault_estimator exited (status 1)' in done.stdout + done.stderr


STATE_ESTIMATOR_FAILURE = (
    "state estimator 'late_raise_state_estimator' failed at 0.500 s: update raised "
    'RuntimeError: covariance not positive definite; its last good estimate was held from '
    'then on, marked stale (infinite std): the fallback flew')


def test_a_state_estimator_that_fails_mid_run_is_held_and_the_run_says_so(plugin_laws,
                                                                           tmp_path):
    suite = load_scenario('hover_fault_suite')
    data = {**suite.record(), 'name': 'state_failure', 'duration': 1.0, 'faults': [],
            'state_estimator': 'late_raise_state_estimator'}
    data.pop('source')
    scenario_file = tmp_path / 'state_failure.yaml'
    scenario_file.write_text(yaml.safe_dump(data))
    bag = tmp_path / 'bag'
    done = cli('run', str(scenario_file), '--bag', str(bag))
    assert done.returncode == 1, done.stdout + done.stderr
    assert done.stderr.splitlines() == [f'quad-ftc run: {STATE_ESTIMATOR_FAILURE}'], done.stderr
    recorded = read_bag(bag)
    assert recorded.failures == [STATE_ESTIMATOR_FAILURE]
    estimate = recorded['/quad/odom_est']
    assert len(estimate) == 200                            # held, every step answered
    assert np.all(estimate.values['state'][100:] == estimate.values['state'][99])
    assert np.all(np.isinf(estimate.values['std'][100:]))  # stale: the fallback flew
    assert_allclose(recorded['/quad/thrust_cmd'].values['effort'][100:],
                    0.9 * CONFIG.vehicle.hover_thrust, rtol=0, atol=1e-12)
    sim = cli('sim', str(scenario_file))
    assert sim.returncode == 1 and sim.stderr == f'quad-ftc sim: {STATE_ESTIMATOR_FAILURE}\n'
    campaign = tmp_path / 'state_estimators.yaml'
    campaign.write_text(f'name: state_estimators\nbase: {scenario_file}\n'
                        'grid: {state_estimator.name: [ekf, late_raise_state_estimator]}\n')
    ran = cli('campaign', str(campaign), '--out', str(tmp_path / 'out'), '--workers', '1')
    assert ran.returncode == 1, ran.stdout + ran.stderr
    rows = pq.read_table(tmp_path / 'out' / 'results.parquet').to_pylist()
    by = {row['state_estimator.name']: row for row in rows}
    assert by['ekf']['status'] == 'ok'
    assert by['late_raise_state_estimator']['status'] == 'error'
    assert by['late_raise_state_estimator']['error'] == STATE_ESTIMATOR_FAILURE
