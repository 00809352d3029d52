"""quad-ftc fdi: a fault estimator over a bag's odometry and commands on a uniform grid, scored
against a flight log's label; the scoring rules each on both sides, and mm on every shipped HIL
log of RflyMAD, its label stripped."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
from numpy.testing import assert_allclose, assert_array_equal
import pytest
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.typesys import get_typestore, Stores

from quad_ftc_ros import cli
from quad_ftc_ros.bags.flight_log import import_log
from quad_ftc_ros.bags.reader import BagData, read_bag, TopicData
from quad_ftc_ros.core.estimators.registry import parse_estimator
from quad_ftc_ros.core.model import YAW
from quad_ftc_ros.core.vehicle import load_model_config
from quad_ftc_ros.evaluation import flight_fdi
from quad_ftc_ros.evaluation.flight_fdi import (
    DECLARED_BY,
    Estimates,
    grid_inputs,
    HELD_TO,
    HOVER_AFTER,
    K_MAX,
    K_WINDOW,
    Label,
    score,
)
from test.conftest import REPO

HIL = sorted((REPO / 'data' / 'rflymad').glob('hil_*.ulg'))
VEHICLE = load_model_config('rflymad_x450').vehicle
S = 1_000_000_000
DT = 0.004
STORE = get_typestore(Stores.ROS2_JAZZY)


# -- the score, on made-up estimates ----------------------------------------------------------
TAKEOFF, HEALTHY, FAULTY = 1 * S, 10 * S, int(10.1 * S)
LABEL = Label(HEALTHY, FAULTY, (0,), (0.0,), TAKEOFF)


def estimates(declared: dict[int, list[tuple[float, float]]], k_hat: float = 0.1) -> Estimates:
    """A 12 s run on a 4 ms grid; ``declared``: per motor (0-based) the (from, to) times [s
    from the first faulty sample] it is declared a loss, k_hat ``k_hat`` while declared."""
    stamps = (np.arange(int(12.0 / DT)) * DT * S).astype(np.int64)
    t = (stamps - FAULTY) / S
    decision = np.zeros((len(t), 4), dtype=np.int64)
    for motor, spans in declared.items():
        for start, end in spans:
            decision[(t >= start) & (t <= end), motor] = 1
    k = np.where(decision > 0, k_hat, 1.0)
    return Estimates(stamps, k, np.zeros_like(k), decision, np.full(k.shape, np.nan))


FOUND = {0: [(0.02, 1.0)]}


def test_a_motor_found_in_time_held_and_alone_meets_the_targets():
    got = score(estimates(FOUND), LABEL)
    assert got.isolated and got.false_alarms == 0 and got.meets_targets
    assert got.detection == pytest.approx(0.02, abs=DT) and got.kind == 1
    assert got.k_hat == pytest.approx(0.1) and got.others == () and got.motors == (1,)


@pytest.mark.parametrize('declared, isolated', [
    ({0: [(DECLARED_BY - DT, 1.0)]}, True),
    ({0: [(DECLARED_BY + 2 * DT, 1.0)]}, False),             # declared too late
    ({0: [(0.02, HELD_TO + DT)]}, True),
    ({0: [(0.02, HELD_TO - 2 * DT)]}, False),                # released before HELD_TO
    ({0: [(0.02, 0.12), (0.14, 1.0)]}, False),               # a gap between 130 and 150 ms
    ({**FOUND, 1: [(HELD_TO - 2 * DT, 1.0)]}, False),        # another motor, by HELD_TO
    ({**FOUND, 1: [(HELD_TO + 2 * DT, 1.0)]}, True),         # ... after it
    ({**FOUND, 1: [(-0.08, -0.06)]}, False),                 # ... after the last healthy sample
    ({**FOUND, 1: [(-0.2, -0.15)]}, True),                   # ... before it (a false alarm)
])
def test_isolation_asks_the_motor_by_130_ms_held_to_150_and_no_other(declared, isolated):
    got = score(estimates(declared), LABEL)
    assert got.isolated is isolated
    assert got.held is (isolated or 1 in declared)
    assert (1 in declared and 2 in got.others) is (
        1 in declared and not isolated and declared[0] == FOUND[0])


@pytest.mark.parametrize('at, counted', [
    (HOVER_AFTER + 0.1, True), (HOVER_AFTER - 0.1, False),       # from takeoff + 2 s
    (9.0 - 2 * DT, True), (9.0 + 2 * DT, False)])                # to the last healthy sample
def test_false_alarms_are_counted_in_the_hover_alone(at, counted):
    since = (TAKEOFF - FAULTY) / S + at                # ``at`` is from takeoff
    got = score(estimates({**FOUND, 2: [(since, since + 0.01)]}), LABEL)
    assert (got.false_alarms == 1) is counted
    assert (got.first_false_alarm == pytest.approx(at, abs=1.5 * DT)) is counted
    # one begun after the last healthy sample is no false alarm but another motor declared
    assert got.others == (() if at < 9.0 else (3,))
    assert got.meets_targets is (not counted and at < 9.0)


@pytest.mark.parametrize('k_hat, meets', [(K_MAX - 0.01, True), (K_MAX + 0.01, False)])
def test_k_hat_over_its_window_at_most_k_max(k_hat, meets):
    got = score(estimates(FOUND, k_hat=k_hat), LABEL)
    assert got.k_hat == pytest.approx(k_hat) and got.meets_targets is meets


def test_k_hat_is_averaged_over_its_window_alone():
    run = estimates(FOUND)
    t = (run.stamps - FAULTY) / S
    run.k_hat[(t > K_WINDOW[1]), 0] = 0.9            # outside the window: not averaged
    run.k_hat[(t >= K_WINDOW[0]) & (t < 0.125), 0] = 0.3
    inside = (t >= K_WINDOW[0]) & (t <= K_WINDOW[1])
    assert score(run, LABEL).k_hat == pytest.approx(run.k_hat[inside, 0].mean())


def test_never_declared_is_no_detection():
    got = score(estimates({}), LABEL)
    assert math.isnan(got.detection) and not got.isolated and not got.meets_targets


# -- the grid ---------------------------------------------------------------------------------
def bag_of(odometry_stamps, state, command_stamps, efforts) -> BagData:
    def topic(stamps, **values):
        stamps = np.asarray(stamps, dtype=np.int64)
        return TopicData('x', stamps, stamps, {k: np.asarray(v, dtype=float)
                                              for k, v in values.items()})
    return BagData(Path('made.bag'), {
        flight_fdi.ODOMETRY: topic(odometry_stamps, state=state),
        flight_fdi.COMMANDS: topic(command_stamps, effort=efforts)}, {})


def test_the_grid_interpolates_the_state_and_holds_the_command_of_the_period_before():
    rng = np.random.default_rng(1)
    stamps = (np.arange(200) * 4e6 + rng.uniform(-5e5, 5e5, 200)).astype(np.int64)
    stamps[50:55] = stamps[50]                         # a dropped stretch, then on
    stamps = np.unique(stamps)
    state = np.outer(stamps / S, np.arange(1, 13))     # linear in time: interpolated exactly
    state[:, YAW] = np.angle(np.exp(1j * (3.0 + 2.0 * stamps / S)))   # wraps at pi
    commands = np.arange(0, 800e6, 10e6).astype(np.int64)
    efforts = np.outer(np.arange(len(commands)), np.ones(4))
    got = grid_inputs(bag_of(stamps, state, commands, efforts), rate=250.0)
    assert got.rate == 250.0 and np.all(np.diff(got.stamps) == 4_000_000)
    assert got.source_rate == pytest.approx(250.0, rel=0.01)
    linear = np.delete(np.arange(12), YAW)
    assert_allclose(got.state[:, linear], np.outer(got.stamps / S, linear + 1.0), rtol=1e-9)
    assert_allclose(got.state[:, YAW], 3.0 + 2.0 * got.stamps / S, atol=1e-9)   # unwrapped
    previous = np.concatenate([got.stamps[:1], got.stamps[:-1]])
    newest = np.searchsorted(commands, previous, side='right') - 1
    assert_array_equal(got.commands[:, 0], newest)
    assert got.commands[10, 0] == (got.stamps[9] // 10_000_000)


def test_the_grid_period_defaults_to_the_odometrys_median_to_the_microsecond():
    stamps = (np.arange(100) * 3.95e6).astype(np.int64)
    got = grid_inputs(bag_of(stamps, np.zeros((100, 12)), [0], [[1.0] * 4]))
    assert got.rate == pytest.approx(1e3 / 3.95, rel=1e-12)       # 3.950 ms, to the us
    assert got.source_rate == pytest.approx(1e3 / 3.95)
    assert np.all(np.diff(got.stamps) == 3_950_000)


# -- on RflyMAD's HIL logs --------------------------------------------------------------------
@pytest.fixture(scope='module')
def scored(tmp_path_factory):
    """mm on each shipped HIL log: its bag, estimates and score."""
    spec = parse_estimator('mm', 'test')
    out = {}
    for path in HIL:
        bag_path = tmp_path_factory.mktemp('hil') / path.stem
        import_log(path, VEHICLE, bag_path)
        bag = read_bag(bag_path)
        run = flight_fdi.run_estimator(grid_inputs(bag), spec, VEHICLE)
        out[path.name] = (bag_path, run, score(run, flight_fdi.bag_label(bag)))
    return out


@pytest.mark.parametrize('name', [p.name for p in HIL])
def test_mm_on_a_hil_log_finds_motor_1_in_time_without_a_false_alarm(scored, name):
    _, run, got = scored[name]
    assert got.false_alarms == 0, got
    assert got.detection <= DECLARED_BY, got
    assert got.kind in (1, 2) and got.k_hat <= K_MAX, got
    t = (run.stamps - flight_fdi.bag_label(read_bag(scored[name][0])).first_faulty_ns) / S
    held = (t >= DECLARED_BY) & (t <= HELD_TO)
    assert held.sum() >= 4 and np.all(run.decision[held, 0] > 0)


def strip_label(source: Path, target: Path) -> None:
    """A copy of a bag without /quad/fault_state and without the label in its record."""
    with Reader(source) as reader:
        writer = Writer(target, version=9, storage_plugin=StoragePlugin.MCAP)
        writer.open()
        kept = {c.id: writer.add_connection(c.topic, c.msgtype, typestore=STORE)
                for c in reader.connections if c.topic != flight_fdi.LABEL}
        for connection, stamp, data in reader.messages():
            if connection.id in kept:
                writer.write(kept[connection.id], stamp, data)
        record = json.loads(read_bag(source).custom_data[flight_fdi.RECORD_KEY])
        record['label'] = None
        writer.set_custom_data(flight_fdi.RECORD_KEY, json.dumps(record))
        writer.close()


def test_fdi_on_a_stripped_log_gives_the_same_estimates_and_writes_them(scored, tmp_path,
                                                                          capsys):
    bag_path, run, _ = scored[HIL[0].name]
    strip_label(bag_path, tmp_path / 'stripped')
    assert cli.main(['fdi', str(tmp_path / 'stripped'), '--estimator', 'mm', '--bag',
                     str(tmp_path / 'out')]) == 0
    assert 'no fault label (/quad/fault_state): estimates not scored' in capsys.readouterr().out
    written = read_bag(tmp_path / 'out')
    estimate = written['/quad/fault_estimate']
    assert_array_equal(estimate.stamp_ns, run.stamps)
    assert_array_equal(estimate.values['position'], run.k_hat)           # k_hat
    assert_array_equal(estimate.values['velocity'], run.decision)        # the codes
    changes = 1 + np.count_nonzero(np.any(np.diff(run.decision, axis=0) != 0, axis=1))
    assert len(written['/diagnostics']) >= changes
    assert json.loads(written.custom_data['quad_ftc_ros.fdi'])['estimator'] == 'mm'


def test_fdi_prints_the_score_of_a_labelled_log(scored, capsys):
    bag_path, _, got = scored[HIL[0].name]
    assert cli.main(['fdi', str(bag_path), '--estimator', 'mm']) == 0
    out = capsys.readouterr().out
    assert 'motor 1 at k 0.00' in out and f'{got.k_hat:.2f} (label 0.00)' in out
    assert f'{got.detection * 1e3:.1f}' in out


@pytest.mark.parametrize('args, says', [
    (['--estimator', 'oracle'], 'the oracle estimates nothing'),
    (['--estimator', 'nosuch'], 'nosuch'),
    (['--estimator', 'mm', '--rate', '-1'], 'expected a positive rate'),
])
def test_fdi_refuses_what_it_cannot_run_in_one_line(scored, capsys, args, says):
    bag_path = scored[HIL[0].name][0]
    assert cli.main(['fdi', str(bag_path), *args]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and says in err, err


def test_fdi_on_a_bag_without_odometry_or_vehicle_or_into_a_bag_that_exists(scored, tmp_path,
                                                                             capsys):
    bag_path = scored[HIL[0].name][0]
    (tmp_path / 'exists').mkdir()
    assert cli.main(['fdi', str(bag_path), '--estimator', 'mm', '--bag',
                     str(tmp_path / 'exists')]) == 2
    assert 'already exists' in capsys.readouterr().err
    with Reader(bag_path) as reader:
        writer = Writer(tmp_path / 'imu_only', version=9, storage_plugin=StoragePlugin.MCAP)
        writer.open()
        imu = next(c for c in reader.connections if c.topic == '/imu')
        out = writer.add_connection(imu.topic, imu.msgtype, typestore=STORE)
        for _, stamp, data in reader.messages(connections=[imu]):
            writer.write(out, stamp, data)
        writer.close()
    assert cli.main(['fdi', str(tmp_path / 'imu_only'), '--estimator', 'mm']) == 2
    assert 'names no vehicle' in capsys.readouterr().err
    assert cli.main(['fdi', str(tmp_path / 'imu_only'), '--estimator', 'mm', '--vehicle',
                     'rflymad_x450']) == 2
    err = capsys.readouterr().err
    assert 'no topic /quad/odom' in err and len(err.strip().splitlines()) == 1


def test_an_estimator_that_fails_mid_log_is_held_and_fdi_says_so_exit_1(monkeypatch, tmp_path,
                                                                       capsys):
    from quad_ftc_ros.core.estimators.registry import ESTIMATORS

    monkeypatch.setattr(ESTIMATORS, 'plugins', lambda: {
        'late_raise_estimator':
            'test.plugins.quad_ftc_test_laws.quad_ftc_test_laws:LateRaiseEstimator'})
    ESTIMATORS.cache_clear()
    try:
        status = cli.main(['fdi', str(REPO / 'bags' / 'golden' / 'hover_fault_mm'),
                           '--estimator', 'late_raise_estimator', '--vehicle', 'os4',
                           '--bag', str(tmp_path / 'out')])
    finally:
        ESTIMATORS.cache_clear()
    failure = ("estimator 'late_raise_estimator' failed at 0.500 s: update raised "
               'RuntimeError: covariance not positive definite; its last good estimate was '
               'held from then on')
    assert status == 1 and capsys.readouterr().err == f'quad-ftc fdi: {failure}\n'
    written = read_bag(tmp_path / 'out')['/quad/fault_estimate']   # every step, held
    assert len(written) == 4000 and np.all(written.values['position'] == 1.0)
