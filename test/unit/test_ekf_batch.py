"""The inertial EKF of a batch (core.state_estimators.ekf_batch) equals each vehicle's own
InertialEkf: on the rig stand-in's stream as a node on a stalling wall clock is given it (poses
between two states, bursts, long gaps: every rare path of the filter), on simulated runs with
sensor faults, and however its ring of states has to grow."""

from __future__ import annotations

import ast
import dataclasses
import subprocess
import sys

import numba
import numpy as np
import pytest

from quad_ftc_ros.core.sensor_suite import (
    batch_rows,
    imu_array,
    ImuSample,
    MocapSample,
    SampleBatch,
)
from quad_ftc_ros.core.state_estimators import ekf_batch, kernels
from quad_ftc_ros.core.state_estimators.ekf import InertialEkf, InertialEkfParams
from quad_ftc_ros.core.state_estimators.ekf_batch import InertialEkfBatch
from quad_ftc_ros.core.state_estimators.host import (
    StateEstimatorBatch,
    StateEstimatorError,
)
from quad_ftc_ros.core.state_estimators.registry import StateEstimatorSpec
from quad_ftc_ros.core.vehicle import load_model_config
from test.unit.test_ekf_known_answers import bunched_steps

VEHICLE = load_model_config().vehicle
RATE = 200.0
PARAMS = InertialEkfParams(gyro_noise=0.002, accel_noise=0.02, position_noise=0.0005)
PRIOR = np.array([0, 0, 0, 0, 1.0, 0, 0, 0, 0, 0, 0, 0])


def thinned(steps, seed: int, keep: float):
    """The same steps with each sample and pose kept with probability ``keep``."""
    rng = np.random.default_rng(seed)
    return [(stamp, ([s for s in imu if rng.uniform() < keep],
                     [p for p in poses if rng.uniform() < keep]))
            for stamp, (imu, poses) in steps]


def flown_side_by_side(streams, params=PARAMS, as_batches=False):
    """Each vehicle's stream through its own InertialEkf and all through one batch; the
    largest difference of states and of std (relative), and the warnings' mismatches."""
    alone = [InertialEkf(VEHICLE, params, control_rate=RATE, initial_state=PRIOR)
             for _ in streams]
    batch = InertialEkf(VEHICLE, params, control_rate=RATE,
                        initial_state=np.stack([PRIOR] * len(streams), axis=1))
    assert isinstance(batch, InertialEkfBatch)
    state_diff = std_diff = 0.0
    mismatches = 0
    for steps in zip(*streams):
        stamp = steps[0][0]
        assert all(step[0] == stamp for step in steps)        # a batch shares its steps
        imu, mocap = [step[1][0] for step in steps], [step[1][1] for step in steps]
        each = [ekf.update(stamp, samples, poses)
                for ekf, samples, poses in zip(alone, imu, mocap)]
        if as_batches:
            imu, mocap = SampleBatch.of(imu, ImuSample), SampleBatch.of(mocap, MocapSample)
        together = batch.update(stamp, imu, mocap)
        states = np.stack([e.state for e in each], axis=1)
        std = np.stack([e.std for e in each], axis=1)
        assert np.isfinite(together.state).all() and np.isfinite(together.std).all()
        state_diff = max(state_diff, np.max(np.abs(together.state - states)))
        std_diff = max(std_diff, np.max(np.abs(together.std - std) / std))
        mismatches += sum(tuple(e.warnings) != tuple(w)
                          for e, w in zip(each, together.warnings))
    return state_diff, std_diff, mismatches, batch


class Counted(InertialEkfBatch):
    """Counts the rare paths taken: a pose fused between two states, a carried covariance
    that failed its check."""

    joined = failed = 0

    def _insert(self, b, i, node):
        Counted.joined += 1
        super()._insert(b, i, node)

    @staticmethod
    def _holds(cov):
        held = InertialEkfBatch._holds(cov)
        Counted.failed += int((~held).sum())
        return held


@pytest.mark.parametrize('seed', range(4))
def test_a_batch_on_a_stalling_wall_clock_equals_each_filter_alone(seed, monkeypatch):
    monkeypatch.setattr(ekf_batch, 'InertialEkfBatch', Counted)
    monkeypatch.setattr('quad_ftc_ros.core.state_estimators.ekf.InertialEkfBatch', Counted)
    Counted.joined = Counted.failed = 0
    steps = bunched_steps(seed)
    streams = [steps, thinned(steps, seed, 0.8), thinned(steps, seed + 10, 0.5)]
    state_diff, std_diff, mismatches, _ = flown_side_by_side(streams)
    assert state_diff < 1e-9 and std_diff < 1e-9 and mismatches == 0
    assert Counted.joined > 50          # the rare paths were taken, many times
    if seed == 0:
        assert Counted.failed > 0


def faulty(steps):
    """The same steps with a frozen IMU over ten steps from a quarter of the way (its last
    sample repeated, stamped anew), a pose 1 m off half way and, three quarters of the way,
    the first pose again (older than the history)."""
    out, last, n = [], None, len(steps)
    for k, (stamp, (imu, poses)) in enumerate(steps):
        if n // 4 <= k < n // 4 + 10 and last is not None:
            imu = [last._replace(stamp_ns=sample.stamp_ns) for sample in imu]
        elif imu:
            last = imu[-1]
        if k == n // 2 and poses:
            pose = poses[0]
            poses = [pose._replace(position=(pose.position[0] + 1.0, *pose.position[1:]))]
        if k == 3 * n // 4:
            poses = poses + [next(step[1][1][0] for step in steps if step[1][1])]
        out.append((stamp, (imu, poses)))
    return out


def test_the_batch_raises_each_sensor_warning_as_the_filter_alone():
    steps = bunched_steps(3)
    streams = [steps, faulty(steps)]
    state_diff, std_diff, mismatches, batch = flown_side_by_side(streams)
    assert state_diff < 1e-9 and std_diff < 1e-9 and mismatches == 0
    said = set()
    alone = InertialEkf(VEHICLE, PARAMS, control_rate=RATE, initial_state=PRIOR)
    for stamp, (imu, poses) in streams[1]:
        said |= set(alone.update(stamp, imu, poses).warnings)
    assert said == {'imu_frozen', 'imu_lost', 'mocap_late', 'mocap_lost', 'mocap_rejected'}


def test_the_batch_takes_sample_batches_as_it_takes_lists():
    steps = bunched_steps(1, seconds=0.4)
    streams = [steps, thinned(steps, 1, 0.7)]
    listed = flown_side_by_side(streams)[3]
    batched = flown_side_by_side(streams, as_batches=True)[3]
    for name in ('stamp', 'cov', 'p', 'r'):
        np.testing.assert_array_equal(listed.ring[name], batched.ring[name])


def test_the_ring_grows_when_the_history_holds_more_states_than_it_has_room_for():
    # a history of 1 s at 200 Hz and poses between the states: well past the first capacity
    params = dataclasses.replace(PARAMS, history=1.0)
    steps = bunched_steps(2, seconds=1.5)
    streams = [steps, thinned(steps, 2, 0.9)]
    first = InertialEkfBatch(VEHICLE, params, control_rate=RATE,
                             initial_state=np.stack([PRIOR] * 2, 1), repeat_weight=0.1).capacity
    state_diff, std_diff, mismatches, batch = flown_side_by_side(streams, params)
    assert batch.capacity > first          # it filled its first ring, and made room
    assert state_diff < 1e-9 and std_diff < 1e-9 and mismatches == 0


def test_sample_batches_hold_each_vehicles_samples_in_order():
    a = [ImuSample(10, (0.1, 0.2, 0.3), (0.0, 0.0, 9.8)),
         ImuSample(20, (0.4, 0.5, 0.6), (0.1, 0.0, 9.7))]
    b = [ImuSample(15, (1.0, 2.0, 3.0), (4.0, 5.0, 6.0))]
    batch = SampleBatch.of([a, [], b], ImuSample)
    assert batch.lists() == [a, [], b]
    assert batch.stamps.shape == (3, 2) and batch.counts.tolist() == [2, 0, 1]
    later = SampleBatch.of([[], b, a[:1]], ImuSample)
    rows = batch_rows([batch, later], 3)
    for vehicle, samples in enumerate([a, b, b + a[:1]]):
        np.testing.assert_array_equal(rows[vehicle], imu_array(samples))


class Broken:
    """A batch state estimator; each test gives it the answer it returns."""

    batches = True
    Params = InertialEkfParams

    def __init__(self, *args, **kwargs) -> None:
        pass

    def reset(self) -> None:
        pass

    def update(self, stamp_ns, imu, mocap):
        raise NotImplementedError     # (each test sets the answer)


NOT_A_NUMBER = np.zeros((12, 3))
NOT_A_NUMBER[4, 1] = np.nan


@pytest.mark.parametrize('out, said', [
    (None, r'expected \(states, std, warnings\) of a batch'),
    ((np.zeros((12, 2)), np.ones((12, 2)), [()] * 2), r'shape \(12, 3\) and 3 warning'),
    ((NOT_A_NUMBER, np.ones((12, 3)), [()] * 3), r"'broken' at 0.005 s: non-finite"),
])
def test_a_batch_estimate_that_cannot_be_used_is_refused_in_one_line(out, said, monkeypatch):
    from quad_ftc_ros.core.state_estimators.registry import STATE_ESTIMATORS

    monkeypatch.setattr(Broken, 'update', lambda self, stamp, imu, mocap: out)
    monkeypatch.setitem(STATE_ESTIMATORS.builtin, 'broken', 'test.unit.test_ekf_batch:Broken')
    STATE_ESTIMATORS.cache_clear()
    try:
        batch = StateEstimatorBatch(StateEstimatorSpec('broken', InertialEkfParams()),
                                    VEHICLE, control_rate=RATE,
                                    initial_state=np.stack([PRIOR] * 3, 1))
        with pytest.raises(StateEstimatorError, match=said):
            batch.step(5_000_000, SampleBatch.of([[], [], []], ImuSample),
                       SampleBatch.of([[], [], []], MocapSample))
    finally:
        STATE_ESTIMATORS.cache_clear()


def test_no_step_waits_for_a_compilation():
    """The filters' kernels are compiled (or loaded from the cache) when a filter is built,
    with the argument types its steps pass: flown through every rare path (a stalling clock,
    poses between states, a carried covariance that fails its check), one by one and as a
    batch, no kernel has been compiled for any other types (a second signature would be a
    compilation in the middle of a run)."""
    steps = bunched_steps(0)
    flown_side_by_side([steps, thinned(steps, 0, 0.8), thinned(steps, 10, 0.5)])
    flown_side_by_side([steps, thinned(steps, 1, 0.7)], as_batches=True)
    compiled = {name: len(kernel.signatures) for name, kernel in vars(kernels).items()
                if isinstance(kernel, numba.core.registry.CPUDispatcher)}
    # (a kernel only other kernels call shows none when its callers came from the cache)
    assert {name: compiled[name] for name in ENTRIES} == dict.fromkeys(ENTRIES, 1)
    assert max(compiled.values()) == 1


def test_building_the_filters_compiles_every_kernel():
    """In a fresh interpreter, building one filter and one batch (no step yet) leaves every
    kernel compiled, once."""
    code = '''
import numba, numpy as np
from quad_ftc_ros.core.state_estimators import kernels
from quad_ftc_ros.core.state_estimators.ekf import InertialEkf, InertialEkfParams
from quad_ftc_ros.core.vehicle import load_model_config
vehicle = load_model_config().vehicle
InertialEkf(vehicle, InertialEkfParams(), control_rate=200.0, initial_state=np.zeros(12))
InertialEkf(vehicle, InertialEkfParams(), control_rate=200.0, initial_state=np.zeros((12, 3)))
print({name: len(k.signatures) for name, k in vars(kernels).items()
       if isinstance(k, numba.core.registry.CPUDispatcher)})
'''
    done = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stderr
    counts = ast.literal_eval(done.stdout.strip())
    assert {name: counts[name] for name in ENTRIES} == dict.fromkeys(ENTRIES, 1)


# the kernels the two filters call (the others are called by these)
ENTRIES = ('interval', 'intervals', 'fuse', 'fuse_each', 'moved', 'carry', 'error', 'errors',
           'holds', 'holds_each', 'imu_taken', 'estimate', 'estimates')
