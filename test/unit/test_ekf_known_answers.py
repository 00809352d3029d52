"""Known answers for both EKFs: their Jacobians against finite differences, the effectiveness
EKF against the textbook Kalman filter where its model is linear, its NEES inside the 95 %
band where nothing is clipped, and the inertial EKF learning its biases on a manoeuvre."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from scipy.stats import chi2

from quad_ftc_ros.core.closed_loop import simulate
from quad_ftc_ros.core.estimators.ekf import EffectivenessEkf, EkfParams
from quad_ftc_ros.core.frames import euler_to_quaternion
from quad_ftc_ros.core.plugins import hosted
from quad_ftc_ros.core.scenario import parse_scenario
from quad_ftc_ros.core.sensor_suite import ImuSample, MocapSample
from quad_ftc_ros.core.state_estimators.ekf import (
    _Node,
    InertialEkf,
    InertialEkfParams,
)
from quad_ftc_ros.core.state_estimators.host import StateEstimatorError, StateEstimatorHost
from quad_ftc_ros.core.state_estimators.registry import StateEstimatorSpec
from quad_ftc_ros.core.vehicle import load_model_config

CONFIG = load_model_config()
VEHICLE = CONFIG.vehicle
RATE = 200.0
DT = 1.0 / RATE


def effectiveness_ekf(vehicle=VEHICLE, **params) -> EffectivenessEkf:
    return EffectivenessEkf(vehicle, dataclasses.replace(EkfParams(), **params),
                            control_rate=RATE, delays=np.zeros(12))


@pytest.mark.parametrize('output', [2, 3, 4, 5])
def test_the_effectiveness_jacobian_is_the_derivative_of_the_prediction(output):
    """Gyroscopic term included (the one nonlinearity, through Omega_bar)."""
    rng = np.random.default_rng(output)
    ekf = effectiveness_ekf()
    for _ in range(5):
        k = rng.uniform(0.3, 1.0, 4)
        thrusts = rng.uniform(1.0, 2.2, 4)
        attitude = tuple(rng.uniform(-0.3, 0.3, 3))
        rates = tuple(rng.uniform(-2.0, 2.0, 3))
        _, jacobian = ekf.predict(k, thrusts, attitude, rates, output)
        step = 1e-6
        numeric = np.array([(ekf.predict(k + step * e, thrusts, attitude, rates, output)[0]
                             - ekf.predict(k - step * e, thrusts, attitude, rates, output)[0])
                            / (2 * step) for e in np.eye(4)])
        np.testing.assert_allclose(jacobian, numeric, rtol=1e-6, atol=1e-8)


# Equal inertias and no rotor inertia: no cross-coupling, no gyroscopic term, so every channel
# is linear in k (level attitude): the EKF is a Kalman filter, and must be the textbook one.
LINEAR = dataclasses.replace(VEHICLE, inertia_x=0.01, inertia_y=0.01, inertia_z=0.01,
                             rotor_inertia=0.0)


def observation(thrusts, vehicle=LINEAR) -> tuple[np.ndarray, np.ndarray]:
    """(H, c): the mean accelerations of roll, pitch, yaw and z over a step, H k + c, for the
    thrusts commanded over it, from eq. 1-2 at level attitude."""
    f1, f2, f3, f4 = thrusts
    arm = vehicle.arm_length / vehicle.inertia_x
    yaw = vehicle.drag_coeff / vehicle.thrust_coeff / vehicle.inertia_z
    h = np.array([[0.0, -f2 * arm, 0.0, f4 * arm],
                  [-f1 * arm, 0.0, f3 * arm, 0.0],
                  [-f1 * yaw, f2 * yaw, -f3 * yaw, f4 * yaw],
                  np.asarray(thrusts) / vehicle.mass])
    return h, np.array([0.0, 0.0, 0.0, -vehicle.gravity])


# A prior away from the bounds of k, so that no update of the filter is clipped (its clip is
# the one thing that is not a Kalman filter).
PRIOR, PRIOR_STD = np.array([0.6, 0.75, 0.8, 0.7]), 0.05


def primed(ekf: EffectivenessEkf) -> EffectivenessEkf:
    """The filter started from PRIOR instead of a healthy vehicle."""
    ekf.k_hat, ekf.P = PRIOR.copy(), np.eye(4) * PRIOR_STD ** 2
    return ekf


def linear_run(rng, steps: int, params: dict, k0=PRIOR):
    """A vehicle whose k random-walks as the filter assumes, measured as it assumes: yields
    (the state fed back, the thrusts of the step before, the true k) per step."""
    p = dataclasses.replace(EkfParams(), **params)
    noise = np.sqrt(2.0 * (p.rate_noise / DT) ** 2 + p.model_error ** 2)
    k_true = np.array(k0, dtype=float)
    rates = np.zeros(4)                    # roll, pitch, yaw rates, vz
    thrusts = np.full(4, LINEAR.hover_thrust)
    for step in range(steps):
        if step > 0:
            k_true = k_true + rng.normal(0.0, p.process_noise * np.sqrt(DT), 4)
            h, c = observation(thrusts)
            rates = rates + DT * (h @ k_true + c + rng.normal(0.0, noise, 4))
        state = np.zeros(12)
        state[[7, 9, 11, 5]] = rates
        yield state, thrusts, k_true.copy()
        thrusts = LINEAR.hover_thrust + rng.uniform(-0.3, 0.3, 4)


def test_the_effectiveness_ekf_is_the_textbook_kalman_filter_where_its_model_is_linear():
    params = {'rate_noise': 1e-4, 'velocity_noise': 1e-4, 'model_error': 0.5,
              'process_noise': 0.05}
    ekf = primed(effectiveness_ekf(LINEAR, **params))
    p = dataclasses.replace(EkfParams(), **params)
    k, cov = PRIOR.copy(), np.eye(4) * PRIOR_STD ** 2
    r = np.diag([2.0 * (p.rate_noise / DT) ** 2 + p.model_error ** 2] * 3
                + [2.0 * (p.velocity_noise / DT) ** 2 + p.model_error ** 2])
    previous = None
    for step, (state, thrusts, _) in enumerate(linear_run(np.random.default_rng(3), 200,
                                                          params)):
        estimate = ekf.update(int(round(step * DT * 1e9)), state, thrusts)
        cov = cov + np.eye(4) * p.process_noise ** 2 * DT
        if previous is not None:
            z = (state[[7, 9, 11, 5]] - previous[[7, 9, 11, 5]]) / DT
            h, c = observation(thrusts)
            gain = cov @ h.T @ np.linalg.inv(h @ cov @ h.T + r)
            k = k + gain @ (z - h @ k - c)
            cov = (np.eye(4) - gain @ h) @ cov
        previous = state
        assert np.all((k > 0.1) & (k < 0.9))          # far from the clip: the linear case
        np.testing.assert_allclose(estimate.k_hat, k, rtol=0, atol=1e-9)
        np.testing.assert_allclose(np.diag(ekf.P), np.diag(cov), rtol=1e-9, atol=1e-15)
    assert np.all(np.sqrt(np.diag(cov)) < 0.02)      # it learnt k, not just stayed put


def test_the_effectiveness_nees_is_inside_its_95_percent_band():
    """Averaged over independent runs, k_hat - k against P is chi-square with 4 dof."""
    params = {'rate_noise': 1e-4, 'velocity_noise': 1e-4, 'model_error': 0.5,
              'process_noise': 0.05}
    runs, steps = 100, 200
    nees = []
    for seed in range(runs):
        ekf = primed(effectiveness_ekf(LINEAR, **params))
        rng = np.random.default_rng(100 + seed)
        start = PRIOR + rng.normal(0.0, PRIOR_STD, 4)          # the truth drawn from the prior
        for step, (state, thrusts, k_true) in enumerate(linear_run(rng, steps, params, start)):
            estimate = ekf.update(int(round(step * DT * 1e9)), state, thrusts)
            assert np.all((estimate.k_hat > 0.0) & (estimate.k_hat < 1.0))   # nothing clipped
        error = estimate.k_hat - k_true
        nees.append(float(error @ np.linalg.solve(ekf.P, error)))
    low, high = chi2.ppf([0.025, 0.975], 4 * runs) / runs
    assert low < np.mean(nees) < high, (np.mean(nees), low, high)


def _exp(w) -> np.ndarray:
    """The rotation matrix of the rotation vector w (scipy's, not the filter's)."""
    return Rotation.from_rotvec(w).as_matrix()


def _log(r: np.ndarray) -> np.ndarray:
    """The rotation vector of the rotation matrix r (scipy's, not the filter's)."""
    return Rotation.from_matrix(r).as_rotvec()


def node_from(error: np.ndarray, base: _Node) -> _Node:
    """The nominal node moved by a 15-entry error state (R_true = R Exp(dtheta))."""
    return _Node(base.stamp, base.p + error[0:3], base.v + error[3:6],
                 base.r @ _exp(error[6:9]), base.bg + error[9:12], base.ba + error[12:15],
                 base.cov, (), None, 0)


def transition(ekf: InertialEkf, node: _Node, samples: list[ImuSample]):
    """(p, v, R, Phi) of ``node`` propagated by ``samples`` (stamped from ``node``'s on)."""
    done = ekf._interval(node, samples, samples[-1].stamp_ns)
    return done.p, done.v, done.r, done.phi


def error_between(node: _Node, moved) -> np.ndarray:
    p, v, r = moved
    return np.concatenate([p - node[0], v - node[1], _log(node[2].T @ r), np.zeros(6)])


@pytest.mark.parametrize('count', [1, 5])
def test_the_inertial_jacobian_is_the_derivative_to_first_order_in_dt(count):
    """The transition over ``count`` samples (the covariance is propagated once per
    interval) against finite differences of the nominal propagation, sample by sample:
    what it leaves out is of order dt^2 (the error falls ~100x when dt falls 10x)."""
    ekf = InertialEkf(VEHICLE, InertialEkfParams(), control_rate=RATE, initial_state=np.zeros(12))
    rng = np.random.default_rng(5)
    base = _Node(0, rng.normal(size=3), rng.normal(size=3), _exp(rng.normal(0, 0.5, 3)),
                 rng.normal(0, 0.02, 3), rng.normal(0, 0.2, 3), np.eye(15), (), None, 0)
    readings = [(tuple(rng.normal(0, 1.0, 3)), tuple(rng.normal(0, 1.0, 3) + (0, 0, 9.9)))
                for _ in range(count)]
    worst = []
    for dt in (1e-2, 1e-3):
        samples = [ImuSample(round((j + 1) * dt * 1e9), gyro, accel)
                   for j, (gyro, accel) in enumerate(readings)]
        *nominal, phi = transition(ekf, base, samples)
        numeric = np.zeros((9, 15))
        step = 1e-7
        for i in range(15):
            e = np.zeros(15)
            e[i] = step
            plus = error_between(nominal, transition(ekf, node_from(e, base), samples)[:3])
            minus = error_between(nominal, transition(ekf, node_from(-e, base), samples)[:3])
            numeric[:, i] = (plus - minus)[:9] / (2 * step)
        worst.append(np.max(np.abs(numeric - phi[:9])))
        assert worst[-1] < 20.0 * (count * dt) ** 2, (dt, worst[-1])
    assert worst[0] / worst[1] > 30.0, worst


MANOEUVRE = {
    'name': 'manoeuvre', 'duration': 8.0, 'reference': {'x': 2.0, 'y': -1.5, 'z': 1.0,
                                                        'yaw': 0.5},
    'sensors': {'imu': {'rate': 1000.0, 'gyro_noise': 0.005, 'gyro_bias': [0.02, -0.015, 0.01],
                        'accel_noise': 0.05, 'accel_bias': [0.1, -0.05, 0.15]},
                'mocap': {'rate': 100.0, 'latency': 0.012, 'position_noise': 0.001,
                          'attitude_noise': 0.002}},
    'state_estimator': 'ekf',
}


@pytest.mark.parametrize('seed', [1, 2])
def test_the_inertial_ekf_learns_its_biases_on_a_manoeuvre(seed, monkeypatch):
    """A 2 m / 1.5 m / 1 m step with a yaw turn, both biases unknown to the prior: the
    estimate follows the truth and the filter's biases come to the sensor's."""
    learnt = {}
    update = InertialEkf.update

    def keep(self, stamp_ns, imu, mocap):
        out = update(self, stamp_ns, imu, mocap)
        learnt['bg'], learnt['ba'] = self.nodes[-1].bg, self.nodes[-1].ba
        return out

    monkeypatch.setattr(InertialEkf, 'update', keep)
    scenario = parse_scenario({**MANOEUVRE, 'seed': seed}, 'manoeuvre')
    result = simulate(scenario, CONFIG)
    truth, estimate, t = result.state, result.state_estimate, result.t
    moving = np.ptp(truth[:, [0, 2, 4]], axis=0)
    assert np.all(moving > 0.9), moving                      # a manoeuvre, not a hover
    late = t >= 1.0
    position = np.abs(estimate[late][:, [0, 2, 4]] - truth[late][:, [0, 2, 4]]).max()
    attitude = np.abs(estimate[late][:, [6, 8, 10]] - truth[late][:, [6, 8, 10]]).max()
    assert position < 0.01 and attitude < 0.01, (position, attitude)
    np.testing.assert_allclose(learnt['bg'], MANOEUVRE['sensors']['imu']['gyro_bias'],
                               atol=0.004)
    np.testing.assert_allclose(learnt['ba'], MANOEUVRE['sensors']['imu']['accel_bias'],
                               atol=0.04)
    assert not result.stale.any() and set(result.sensor_warnings) <= {'', 'mocap_rejected'}


class FullyRepropagated(InertialEkf):
    """The filter as it would be with every state after a pose propagated again from the
    fused one through its samples (what the carried correction stands for)."""

    def _corrected(self, base, fused, after, **_):
        return self._propagated(fused, after)


class NotCarried(InertialEkf):
    """A fusion that reaches no later state (the correction dropped)."""

    def _corrected(self, base, fused, after, **_):
        return after


class NotCaughtUp(InertialEkf):
    """Corrections carried to the newest state only, never to those between."""

    def _catch_up(self, i):
        pass


@pytest.fixture(scope='module')
def manoeuvre_inputs() -> list[tuple]:
    """Every update call of the inertial EKF on the manoeuvre: (stamp, imu, mocap)."""
    calls = []
    update = InertialEkf.update

    def record(self, stamp_ns, imu, mocap):
        calls.append((stamp_ns, list(imu), list(mocap)))
        return update(self, stamp_ns, imu, mocap)

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(InertialEkf, 'update', record)
        simulate(parse_scenario({**MANOEUVRE, 'duration': 4.0, 'seed': 3}, 'manoeuvre'),
                 CONFIG)
    return calls


def replayed(kind, calls, shift_ns: int = 0):
    """The estimates (N, 12) and stds of a filter of ``kind`` fed ``calls``, each pose's stamp
    moved ``shift_ns`` earlier (between two IMU samples), and the filter."""
    ekf = kind(VEHICLE, InertialEkfParams(), control_rate=RATE, initial_state=np.zeros(12))
    out = [ekf.update(stamp, imu, [pose._replace(stamp_ns=pose.stamp_ns - shift_ns)
                                   for pose in mocap])
           for stamp, imu, mocap in calls]
    return np.array([e.state for e in out]), np.array([e.std for e in out]), ekf


@pytest.mark.parametrize('shift_ns', [0, 400_000])
def test_a_late_pose_carried_forward_is_the_full_re_propagation_to_first_order(
        manoeuvre_inputs, shift_ns):
    """Poses 12 ms late (on an IMU sample's stamp, or 0.4 ms before one) on an 8 m/s^2
    manoeuvre: the correction carried through the stored transitions gives the estimate of
    propagating every later state again, to a few micrometres and microradians; dropping
    the carry, or the catch-up of the states between, misses by far more."""
    full, full_std, _ = replayed(FullyRepropagated, manoeuvre_inputs, shift_ns)
    carried, carried_std, _ = replayed(InertialEkf, manoeuvre_inputs, shift_ns)
    position, attitude = [0, 2, 4], [6, 8, 10]

    def misses(estimate):
        return (np.abs(estimate[:, position] - full[:, position]).max(),
                np.abs(estimate[:, attitude] - full[:, attitude]).max())
    assert max(misses(carried)) < 2e-5, misses(carried)
    # (a pose between two samples splits the full re-propagation's first step in two, which
    # adds a little less velocity noise: 0.2 % of a velocity std at most)
    np.testing.assert_allclose(carried_std, full_std, rtol=3e-3)
    assert np.isfinite(carried_std).all()
    for broken in (NotCarried, NotCaughtUp):
        with np.errstate(invalid='ignore'):     # (a broken filter's covariance may fail)
            estimate = replayed(broken, manoeuvre_inputs, shift_ns)[0]
        assert max(misses(estimate)) > 2e-4, broken


def test_a_late_pose_costs_no_propagation_of_the_states_after_it(manoeuvre_inputs):
    """Each step's samples are propagated once (one interval), and each pose adds at most
    two (to its stamp and on to the interval's end, when it falls within one), but for the
    first, which moves the prior and so propagates again the 3 intervals since it; the full
    re-propagation would add one per interval since each pose (3 at 12 ms of latency)."""
    intervals = sum(1 for _, imu, _ in manoeuvre_inputs if imu)
    poses = sum(len(mocap) for _, _, mocap in manoeuvre_inputs)
    counts = {}
    for kind in (InertialEkf, FullyRepropagated):
        interval = kind._interval
        calls = [0]

        def counted(self, *args, _interval=interval):
            calls[0] += 1
            return _interval(self, *args)

        with pytest.MonkeyPatch.context() as patch:
            patch.setattr(kind, '_interval', counted)
            replayed(kind, manoeuvre_inputs, 400_000)
        counts[kind] = calls[0]
    assert counts[InertialEkf] <= intervals + 2 * poses + 4, (counts, intervals, poses)
    assert counts[FullyRepropagated] > intervals + 4 * poses, (counts, intervals, poses)


class NotJoined(InertialEkf):
    """A pose fused between two states that does not join the history (the next pose in the
    same interval then starts from the state before it)."""

    def _joined(self, i, fused, after, first):
        nxt = after[0]
        return self.nodes[:i + 1], [_Node(nxt.stamp, nxt.p, nxt.v, nxt.r, nxt.bg, nxt.ba,
                                          nxt.cov, nxt.samples, first, nxt.seen)] + after[1:]


class NotGuarded(InertialEkf):
    """A carried covariance taken whatever it has become."""

    @staticmethod
    def _holds(cov):
        return True


def test_poses_in_a_burst_between_two_states_are_each_counted_once(manoeuvre_inputs):
    """Three poses 0.8, 0.6 and 0.4 ms before a sample (a tracker that caught up after a
    stall): each fusion starts from the one before, so the carried filter stays on the full
    re-propagation; were the fused state not kept, each later pose would start from the
    state before the first and its information would be counted again."""
    def burst(kind):
        ekf = kind(VEHICLE, InertialEkfParams(), control_rate=RATE, initial_state=np.zeros(12))
        out = [ekf.update(stamp, imu, [
            pose._replace(stamp_ns=pose.stamp_ns - shift,      # (distinct: not a frozen one)
                          position=tuple(c + shift * 1e-10 for c in pose.position))
            for pose in mocap for shift in (800_000, 600_000, 400_000)])
            for stamp, imu, mocap in manoeuvre_inputs]
        return np.array([e.state for e in out]), np.array([e.std for e in out])
    full, full_std = burst(FullyRepropagated)
    estimate, std = burst(InertialEkf)
    assert np.abs(estimate - full)[:, [0, 2, 4, 6, 8, 10]].max() < 2e-5
    np.testing.assert_allclose(std, full_std, rtol=5e-3)
    counted_twice = burst(NotJoined)[1]
    assert np.min(counted_twice[:, 0] / full_std[:, 0]) < 0.6       # overconfident


def bunched_steps(seed: int, seconds: float = 1.0) -> list:
    """The rig stand-in's trajectory (250 Hz IMU, 120 Hz poses 8 ms late) as a node on the
    wall clock is given it when both the driver and the node stall now and then: samples
    bunched, a long gap between two IMU samples, bursts of poses 0.2 ms apart between two
    states. The node's steps, (stamp, (IMU samples, poses)) each."""
    from test.integration.rig_standin import imu_sample, trajectory

    rng = np.random.default_rng(seed)
    start, events, pending = 10 ** 12, [], []
    now = next_imu = next_pose = 0.0
    while now < seconds:
        if now >= next_imu:
            gyro, force = imu_sample(now)
            events.append((now, 0, ImuSample(start + int(now * 1e9), tuple(gyro),
                                             tuple(force))))
            next_imu += (1 + 0.1 * rng.uniform(-1, 1)) / 250
        if now >= next_pose:
            s = trajectory(now)
            pending.append((now + 0.008, MocapSample(start + int(now * 1e9), (s[0], s[2], s[4]),
                                                      euler_to_quaternion(s[6], s[8], s[10]))))
            next_pose += 1 / 120
        while pending and pending[0][0] <= now:
            events.append((now, 1, pending.pop(0)[1]))
        now += 0.0002 if rng.uniform() > 0.003 else rng.uniform(0.01, 0.1)     # a stall
    steps, tick, held = [], 0.0, ([], [])
    for when, which, sample in events:
        while when > tick:            # the node's timer, stalled now and then too
            if held[0]:
                steps.append((max(s.stamp_ns for s in held[0]), held))
                held = ([], [])
            tick += 0.005 if rng.uniform() > 0.05 else rng.uniform(0.01, 0.15)
        held[which].append(sample)
    return steps


def bunched_run(kind, seed: int, seconds: float = 1.0) -> str | None:
    """``bunched_steps`` through the filter ``kind``: the first failure's line, or None."""
    host = StateEstimatorHost(StateEstimatorSpec('ekf', InertialEkfParams(
        gyro_noise=0.002, accel_noise=0.02, position_noise=0.0005)), VEHICLE,
        control_rate=RATE, initial_state=np.array([0, 0, 0, 0, 1.0, 0, 0, 0, 0, 0, 0, 0]))
    host.estimator = hosted(kind(VEHICLE, host.spec.params, control_rate=RATE,
                                 initial_state=host.initial_state), 'state estimator', 'ekf')
    for stamp, held in bunched_steps(seed, seconds):
        try:
            host.step(stamp, *held)
        except StateEstimatorError as exc:
            return exc.failure
    return None


def test_samples_bunched_by_stalls_keep_the_estimate_a_number():
    """The carry is first order in each sample's dt; after a 10-100 ms gap it can take from
    the covariance more than it holds (measured: a negative variance within 0.3 s on 10 of
    these 10 runs with neither the joined poses nor the guard, which then propagates the
    states again from the fusion; on 4 of 10 without the guard alone)."""
    with np.errstate(invalid='ignore'):
        assert [bunched_run(InertialEkf, seed) for seed in range(10)] == [None] * 10
        unguarded = [bunched_run(NotGuarded, seed) for seed in range(10)]
    assert any('non-finite estimate' in (line or '') for line in unguarded), unguarded


def test_corrections_are_kept_only_while_the_states_they_cover_are():
    """A correction is forgotten once its states leave the history (0.25 s): the filter
    holds about history x pose rate of them, not one per pose of the run."""
    calls = []
    update = InertialEkf.update

    def record(self, stamp_ns, imu, mocap):
        calls.append(len(self.corrections))
        return update(self, stamp_ns, imu, mocap)

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(InertialEkf, 'update', record)
        simulate(parse_scenario({**MANOEUVRE, 'duration': 3.0, 'seed': 3}, 'manoeuvre'),
                 CONFIG)
    history, pose_rate = InertialEkfParams().history, MANOEUVRE['sensors']['mocap']['rate']
    assert 0 < max(calls) <= history * pose_rate + 2, max(calls)
