"""The rig's sensors in simulation (docs/STATE_ESTIMATION.md): an IMU sampled on the integration
sub-steps and a motion-capture pose delivered after its latency, with noise, bias, dropout and
sensor faults, all drawn from the suite's own counter-based stream.

Timing, in integer nanoseconds on the control grid t_k = k T:

- IMU: n samples per period (rate = n x control rate, n dividing the sub-steps). Step k
  delivers those of the integration [t_(k-1), t_k], measured at t_(k-1) + j T / n, j = 1..n
  (the last at t_k), under the thrust held over that period; step 0 delivers none.
- Mocap: measured at every m-th step (rate = control rate / m) from the state of t_k, and
  delivered at the first step t_k' >= t_k + latency; a dropped sample is never delivered.

What one step delivers is a ``SensorStep``: the announcement of the graph (how many samples of
each kind the plant published in that step) is its length, so that an estimator knows when a
step's input is complete although dropped samples never come.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Mapping, NamedTuple

import numpy as np

from quad_ftc_ros.core.errors import ConfigError
from quad_ftc_ros.core.frames import (
    euler_rates_to_body_rates,
    euler_to_quaternion,
    rotation_matrix,
)
from quad_ftc_ros.core.params import as_float
from quad_ftc_ros.core.randomness import BatchDraws, normals, StepDraws, SUITE_STREAM
from quad_ftc_ros.core.timebase import NS_PER_S, period_ns, seconds_to_ns, windows_overlap

SENSORS = ('imu', 'mocap')
IMU_CHANNELS = ('gyro_x', 'gyro_y', 'gyro_z', 'accel_x', 'accel_y', 'accel_z')
# Which sensor each sensor-fault kind applies to.
FAULT_SENSORS = {'bias_step': ('imu',), 'freeze': SENSORS, 'outage': SENSORS}
SUITE_KEYS = ('imu', 'mocap', 'faults')
IMU_KEYS = ('rate', 'gyro_noise', 'gyro_bias', 'accel_noise', 'accel_bias')
MOCAP_KEYS = ('rate', 'latency', 'position_noise', 'attitude_noise', 'dropout')
RATE_RANGE = (0.1, 1e6)   # [Hz] of a simulated sensor (the rate rules narrow it further)
# Sensor-fault kinds that decide what a sensor delivers: two of them at once on one sensor
# contradict each other (a frozen pose that is not published).
EXCLUSIVE_KINDS = ('freeze', 'outage')


@dataclasses.dataclass(frozen=True)
class ImuModel:
    """An IMU in ``base_link`` (FLU): gyro [rad/s] and specific force [m/s^2], white noise
    std per sample and a constant bias per axis."""

    rate: float = 1000.0
    gyro_noise: float = 0.005
    gyro_bias: tuple[float, float, float] = (0.0, 0.0, 0.0)
    accel_noise: float = 0.05
    accel_bias: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def record(self) -> dict[str, Any]:
        return {'rate': self.rate, 'gyro_noise': self.gyro_noise,
                'gyro_bias': list(self.gyro_bias), 'accel_noise': self.accel_noise,
                'accel_bias': list(self.accel_bias)}


@dataclasses.dataclass(frozen=True)
class MocapModel:
    """A motion-capture pose in ``world`` (ENU): position noise [m] and attitude noise [rad]
    (std per axis of a small rotation in the body frame), latency [s], dropout probability."""

    rate: float = 100.0
    latency: float = 0.012
    position_noise: float = 0.001
    attitude_noise: float = 0.002
    dropout: float = 0.0

    def record(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


@dataclasses.dataclass(frozen=True)
class SensorFault:
    """A sensor fault over [start, end) of measurement time: a ``bias_step`` of ``value`` on
    one IMU ``channel``, a ``freeze`` (the last value repeated, new stamps) or an ``outage``
    (nothing published)."""

    sensor: str
    kind: str
    start: float
    end: float | None = None
    channel: str | None = None
    value: float = 0.0

    def active(self, stamp_ns: int) -> bool:
        return (seconds_to_ns(self.start) <= stamp_ns
                and (self.end is None or stamp_ns < seconds_to_ns(self.end)))

    def record(self) -> dict[str, Any]:
        out: dict[str, Any] = {'sensor': self.sensor, 'kind': self.kind, 'start': self.start}
        if self.end is not None:
            out['end'] = self.end
        if self.kind == 'bias_step':
            out.update(channel=self.channel, value=self.value)
        return out


@dataclasses.dataclass(frozen=True)
class SuiteModel:
    """The sensor suite of a scenario; both sensors None: no suite."""

    imu: ImuModel | None = None
    mocap: MocapModel | None = None
    faults: tuple[SensorFault, ...] = ()

    @property
    def enabled(self) -> bool:
        return self.imu is not None or self.mocap is not None

    def with_faults(self, value: Any, source: str) -> 'SuiteModel':
        """The same sensors with the sensor faults ``value`` (scenario syntax) instead."""
        return dataclasses.replace(self, faults=_faults(value, source, {'imu': self.imu,
                                                                        'mocap': self.mocap}))

    def record(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        if self.imu is not None:
            out['imu'] = self.imu.record()
        if self.mocap is not None:
            out['mocap'] = self.mocap.record()
        if self.faults:
            out['faults'] = [f.record() for f in self.faults]
        return out


def _check_keys(data: Mapping, allowed: tuple[str, ...], source: str, key: str) -> None:
    for item in data:
        if item not in allowed:
            raise ConfigError(source, f'{key}.{item}', f'unknown key (expected '
                              f'{", ".join(allowed)})')


def _number(data: Mapping, name: str, default: float, source: str, key: str, *,
            low: float = 0.0) -> float:
    value = as_float(data.get(name, default), source, f'{key}.{name}')
    if not value >= low:
        raise ConfigError(source, f'{key}.{name}', f'must be >= {low:g}, got {value!r}')
    return value


def _vector(data: Mapping, name: str, source: str, key: str) -> tuple[float, float, float]:
    value = data.get(name, [0.0, 0.0, 0.0])
    if not isinstance(value, list) or len(value) != 3:
        raise ConfigError(source, f'{key}.{name}', f'expected [x, y, z] in base_link, '
                          f'got {value!r}')
    return tuple(as_float(v, source, f'{key}.{name}[{i}]') for i, v in enumerate(value))


def _sensor(data: Mapping, name: str, keys: tuple[str, ...], default_rate: float,
            source: str) -> tuple[Mapping, str, float]:
    """(the mapping, its dotted key, its rate > 0 [Hz]) of one sensor of the suite."""
    key, value = f'sensors.{name}', data[name]
    if not isinstance(value, Mapping):
        raise ConfigError(source, key, f'expected a mapping, got {type(value).__name__}')
    _check_keys(value, keys, source, key)
    rate = as_float(value.get('rate', default_rate), source, f'{key}.rate')
    if not RATE_RANGE[0] <= rate <= RATE_RANGE[1]:
        raise ConfigError(source, f'{key}.rate', f'must be within [{RATE_RANGE[0]:g}, '
                          f'{RATE_RANGE[1]:g}] Hz, got {rate!r}')
    return value, key, rate


def parse_suite(data: Mapping[str, Any], source: str, *, control_rate: float,
                substeps: int) -> SuiteModel:
    """The suite keys of ``sensors`` (imu, mocap, faults) with their rate rules: the IMU
    rate n x the control rate with n dividing the integration sub-steps per period, the
    mocap rate dividing the control rate."""
    imu = mocap = None
    if data.get('imu') is not None:
        value, key, rate = _sensor(data, 'imu', IMU_KEYS, ImuModel.rate, source)
        n = rate / control_rate
        if abs(n - round(n)) > 1e-9 or round(n) < 1 or substeps % round(n):
            allowed = ', '.join(f'{control_rate * d:g}' for d in range(1, substeps + 1)
                                if substeps % d == 0)
            raise ConfigError(source, f'{key}.rate', f'{rate:g} Hz is not n x the control '
                              f'rate {control_rate:g} Hz with n dividing the {substeps} '
                              f'integration sub-steps (allowed: {allowed} Hz)')
        if period_ns(control_rate) % round(n):
            raise ConfigError(source, f'{key}.rate', f'{rate:g} Hz does not give a whole '
                              'number of nanoseconds between samples')
        imu = ImuModel(rate=rate,
                       gyro_noise=_number(value, 'gyro_noise', 0.0, source, key),
                       gyro_bias=_vector(value, 'gyro_bias', source, key),
                       accel_noise=_number(value, 'accel_noise', 0.0, source, key),
                       accel_bias=_vector(value, 'accel_bias', source, key))
    if data.get('mocap') is not None:
        value, key, rate = _sensor(data, 'mocap', MOCAP_KEYS, MocapModel.rate, source)
        m = control_rate / rate
        if abs(m - round(m)) > 1e-9 or round(m) < 1:
            raise ConfigError(source, f'{key}.rate', f'{rate:g} Hz does not divide the '
                              f'control rate {control_rate:g} Hz')
        dropout = _number(value, 'dropout', 0.0, source, key)
        if not dropout < 1.0:
            raise ConfigError(source, f'{key}.dropout', f'a probability must be within '
                              f'[0, 1), got {dropout!r}')
        mocap = MocapModel(rate=rate,
                           latency=_number(value, 'latency', MocapModel.latency, source, key),
                           position_noise=_number(value, 'position_noise', 0.0, source, key),
                           attitude_noise=_number(value, 'attitude_noise', 0.0, source, key),
                           dropout=dropout)
    faults = _faults(data.get('faults'), source, {'imu': imu, 'mocap': mocap})
    return SuiteModel(imu, mocap, faults)


def _faults(value: Any, source: str, sensors: dict) -> tuple[SensorFault, ...]:
    if value is None:
        return ()
    if not isinstance(value, list):
        raise ConfigError(source, 'sensors.faults', f'expected a list, got '
                          f'{type(value).__name__}')
    faults = []
    for index, item in enumerate(value):
        key = f'sensors.faults[{index}]'
        if not isinstance(item, Mapping):
            raise ConfigError(source, key, f'expected a mapping, got {type(item).__name__}')
        kind = item.get('kind')
        if kind not in FAULT_SENSORS:
            raise ConfigError(source, f'{key}.kind', f'unknown sensor fault kind {kind!r} '
                              f'(expected {", ".join(FAULT_SENSORS)})')
        allowed = ('sensor', 'kind', 'start', 'end') + (
            ('channel', 'value') if kind == 'bias_step' else ())
        _check_keys(item, allowed, source, key)
        sensor = item.get('sensor')
        if sensor not in FAULT_SENSORS[kind]:
            raise ConfigError(source, f'{key}.sensor', f'{kind} applies to '
                              f'{" or ".join(FAULT_SENSORS[kind])}, got {sensor!r}')
        if sensors[sensor] is None:
            raise ConfigError(source, f'{key}.sensor', f'the scenario has no sensors.{sensor}')
        start = _number(item, 'start', 0.0, source, key)
        end = item.get('end')
        if end is not None:
            end = as_float(end, source, f'{key}.end')
            if not end > start:
                raise ConfigError(source, f'{key}.end', f'must be after start ({start!r} s), '
                                  f'got {end!r}')
        channel, fault_value = None, 0.0
        if kind == 'bias_step':
            channel = item.get('channel')
            if channel not in IMU_CHANNELS:
                raise ConfigError(source, f'{key}.channel', f'expected one of '
                                  f'{", ".join(IMU_CHANNELS)}, got {channel!r}')
            if 'value' not in item:
                raise ConfigError(source, f'{key}.value', 'missing required key (a bias '
                                  'step needs its size, rad/s or m/s^2)')
            fault_value = as_float(item['value'], source, f'{key}.value')
        fault = SensorFault(sensor, kind, start, end, channel, fault_value)
        for other_index, other in enumerate(faults):
            if _contradict(fault, other):
                raise ConfigError(source, key, f'overlaps sensors.faults[{other_index}] '
                                  f'({other.kind} of {other.sensor}'
                                  + (f' {other.channel}' if other.channel else '')
                                  + '): one fault of this kind per sensor at a time')
        faults.append(fault)
    return tuple(faults)


def _contradict(a: SensorFault, b: SensorFault) -> bool:
    """Two faults of one sensor that overlap in time and say different things of the same
    samples: a freeze and an outage (or two of either), two bias steps of one channel."""
    if a.sensor != b.sensor or not windows_overlap(a.start, a.end, b.start, b.end):
        return False
    if a.kind in EXCLUSIVE_KINDS and b.kind in EXCLUSIVE_KINDS:
        return True
    return a.kind == b.kind == 'bias_step' and a.channel == b.channel


NO_STEPS = (0.0,) * 6       # what no bias step adds to the IMU's six channels


class ImuSample(NamedTuple):
    """One IMU sample: stamp [ns], body rates p q r [rad/s], specific force [m/s^2]."""

    stamp_ns: int
    gyro: tuple[float, float, float]
    accel: tuple[float, float, float]


class MocapSample(NamedTuple):
    """One mocap pose: stamp [ns] (the time it describes), position [m], quaternion xyzw."""

    stamp_ns: int
    position: tuple[float, float, float]
    quaternion: tuple[float, float, float, float]


class SensorStep(NamedTuple):
    """What the suite delivers in one control step, each list in stamp order."""

    imu: list[ImuSample]
    mocap: list[MocapSample]


def _rotate_small(quat: tuple[float, ...], angles) -> tuple[float, float, float, float]:
    """q (x) Exp(angles): the attitude perturbed by a small rotation in the body frame."""
    ax, ay, az = angles
    angle = math.sqrt(ax * ax + ay * ay + az * az)
    if angle < 1e-12:
        return tuple(quat)
    s = math.sin(angle / 2) / angle
    bx, by, bz, bw = ax * s, ay * s, az * s, math.cos(angle / 2)
    x, y, z, w = quat
    out = (w * bx + x * bw + y * bz - z * by,
           w * by - x * bz + y * bw + z * bx,
           w * bz + x * by - y * bx + z * bw,
           w * bw - x * bx - y * by - z * bz)
    return out if out[3] >= 0.0 else tuple(-c for c in out)


class SensorSuite:
    """The suite stepped over a run (one vehicle).

    Each control step k: ``imu_samples_per_step`` (n, or 0 without an IMU) tells the plant how
    many states to keep from its integration; ``deliver(k, state of t_k, sampled)`` (sampled:
    the plant's (state, world acceleration) at the n sub-step times of [t_(k-1), t_k], empty at
    k = 0) returns what step k publishes. The draws of step k's row: 6 normals per IMU sample
    of the integration that starts at t_k, then 6 for the mocap sample measured at t_k and 1
    uniform for its dropout.
    """

    def __init__(self, model: SuiteModel, *, seed: int, control_rate: float,
                 gravity: float) -> None:
        self.model = model
        self.period_ns = period_ns(control_rate)
        self.gravity = gravity
        imu, mocap = model.imu, model.mocap
        self.imu_samples_per_step = 0 if imu is None else round(imu.rate / control_rate)
        n = self.imu_samples_per_step
        self.mocap_every = 0 if mocap is None else round(control_rate / mocap.rate)
        self.latency_ns = 0 if mocap is None else seconds_to_ns(mocap.latency)
        self._imu_slots = 6 * n
        slots = self._imu_slots + 7
        self.draws = StepDraws(seed, slots=slots + (-slots) % 4, stream=SUITE_STREAM)
        self.pending: list[tuple[int, MocapSample]] = []      # (delivery stamp, sample)
        self.last_imu: ImuSample | None = None
        self.last_mocap: MocapSample | None = None
        self._faults = {sensor: [f for f in model.faults if f.sensor == sensor]
                        for sensor in SENSORS}
        self._bias_faults = [f for f in self._faults['imu'] if f.kind == 'bias_step']

    def _fault(self, sensor: str, kind: str, stamp_ns: int) -> bool:
        return any(f.kind == kind and f.active(stamp_ns) for f in self._faults[sensor])

    def _bias_steps(self, stamp_ns: int) -> tuple[float, ...]:
        """What the active bias steps add to the six IMU channels at ``stamp_ns``."""
        steps = [0.0] * 6
        for fault in self._bias_faults:
            if fault.active(stamp_ns):
                steps[IMU_CHANNELS.index(fault.channel)] += fault.value
        return tuple(steps)

    def deliver(self, k: int, state: np.ndarray, sampled) -> SensorStep:
        """What step k publishes (see the class)."""
        return SensorStep(self.deliver_imu(k, sampled), self.deliver_mocap(k, state))

    def deliver_imu(self, k: int, sampled) -> list[ImuSample]:
        """The IMU samples step k publishes: those of [t_(k-1), t_k]."""
        if self.model.imu is None or k == 0:
            return []
        return self._imu(k - 1, sampled)

    def deliver_mocap(self, k: int, state: np.ndarray) -> list[MocapSample]:
        """The poses step k publishes: those whose latency has passed."""
        stamp = k * self.period_ns
        mocap: list[MocapSample] = []
        if self.model.mocap is not None:
            if k % self.mocap_every == 0:
                sample = self._mocap(k, state)
                if sample is not None:
                    self.pending.append((stamp + self.latency_ns, sample))
            while self.pending and self.pending[0][0] <= stamp:
                mocap.append(self.pending.pop(0)[1])
        return mocap

    def imu_stamp(self, k: int, j: int) -> int:
        """The stamp of the j-th IMU sample of the integration that starts at t_k."""
        n = self.imu_samples_per_step
        return k * self.period_ns + (j + 1) * self.period_ns // n

    def imu_fault(self, stamp: int) -> tuple[bool, ImuSample | None]:
        """(whether an IMU fault decides the sample of ``stamp``, what it gives: None when
        the sample is lost, the last one again, stamped anew, when the IMU is frozen)."""
        if self._fault('imu', 'outage', stamp):
            return True, None
        if self._fault('imu', 'freeze', stamp) and self.last_imu is not None:
            self.last_imu = self.last_imu._replace(stamp_ns=stamp)
            return True, self.last_imu
        return False, None

    def _imu(self, k: int, sampled) -> list[ImuSample]:
        # on floats: numpy's per-call cost on 3-vectors was most of a run's sensor time
        model, n = self.model.imu, self.imu_samples_per_step
        noise = normals(self.draws(k)[:self._imu_slots]).reshape(n, 6).tolist()
        out, faults = [], bool(self._faults['imu'])
        for j, (state, world_accel) in enumerate(sampled):
            stamp = self.imu_stamp(k, j)
            if faults:
                decided, sample = self.imu_fault(stamp)
                if decided:
                    out += [] if sample is None else [sample]
                    continue
            # (the plant's floats as they are; an array from its motor model)
            attitude = state[6:] if isinstance(state, list) else state.tolist()[6:]
            ax, ay, az = map(float, world_accel)
            gyro, accel = imu_reading(attitude, (ax, ay, az), self.gravity, model,
                                      noise[j], self._bias_steps(stamp) if faults else NO_STEPS)
            sample = ImuSample(stamp, gyro, accel)
            out.append(sample)
            self.last_imu = sample
        return out

    def _mocap(self, k: int, state: np.ndarray) -> MocapSample | None:
        model = self.model.mocap
        stamp = k * self.period_ns
        row = self.draws(k)[self._imu_slots:self._imu_slots + 7]
        if self._fault('mocap', 'outage', stamp):
            return None
        if self._fault('mocap', 'freeze', stamp) and self.last_mocap is not None:
            self.last_mocap = self.last_mocap._replace(stamp_ns=stamp)
            return self.last_mocap
        if k > 0 and row[6] < model.dropout:
            return None
        noise = normals(row[:6])
        x, _, y, _, z, _, roll, _, pitch, _, yaw, _ = (float(v) for v in state)
        position = (x + model.position_noise * noise[0], y + model.position_noise * noise[1],
                    z + model.position_noise * noise[2])
        quat = _rotate_small(euler_to_quaternion(roll, pitch, yaw),
                             model.attitude_noise * noise[3:6])
        self.last_mocap = MocapSample(stamp, tuple(map(float, position)),
                                      tuple(map(float, quat)))
        return self.last_mocap


class SampleBatch(NamedTuple):
    """One step's samples of one sensor for a batch of vehicles, as arrays: vehicle b's are the
    first ``counts[b]`` of its row, in stamp order. ``stamps`` (B, N) [ns]; ``data`` (B, N, W):
    an IMU's gyro xyz [rad/s] and specific force xyz [m/s^2] (W = 6), a pose's position xyz
    [m] and quaternion xyzw (W = 7); ``counts`` (B,). ``kind`` is ImuSample or MocapSample."""

    stamps: np.ndarray
    data: np.ndarray
    counts: np.ndarray
    kind: type

    def lists(self) -> list[list]:
        """Each vehicle's samples as a list of ``kind``."""
        stamps, data = self.stamps.tolist(), self.data.tolist()
        return [[self.kind(stamp, tuple(row[:3]), tuple(row[3:]))
                 for stamp, row in zip(stamps[b][:count], data[b][:count])]
                for b, count in enumerate(self.counts.tolist())]

    @classmethod
    def of(cls, lists: list[list], kind: type) -> 'SampleBatch':
        """The batch of each vehicle's list of ``kind`` samples."""
        counts = np.array([len(samples) for samples in lists], dtype=np.int64)
        width = {ImuSample: 6, MocapSample: 7}[kind]
        stamps = np.zeros((len(lists), max(int(counts.max(initial=0)), 1)), dtype=np.int64)
        data = np.zeros(stamps.shape + (width,))
        for b, samples in enumerate(lists):
            for j, (stamp, first, second) in enumerate(samples):
                stamps[b, j], data[b, j] = stamp, (*first, *second)
        return cls(stamps, data, counts, kind)


class SuiteBatch:
    """The suites of a batch of vehicles (each its own seed, noise, biases, latency and
    faults), stepped together: ``deliver(k, state (12, B), sampled)`` (sampled: the batch
    plant's (state (12, B), world acceleration (3 of (B,) or floats)) per sample) returns one
    SensorStep whose ``imu`` and ``mocap`` are SampleBatches, each vehicle's row what its
    suite delivers alone (to rounding: numpy's trigonometry). The samples are computed as
    arrays over the batch (where every vehicle has an IMU); a vehicle's sensor faults are
    decided by its own suite."""

    def __init__(self, suites: list[SensorSuite]) -> None:
        rates = {suite.imu_samples_per_step for suite in suites}
        if len(rates) > 1:
            raise ValueError(f'batch: IMU samples per step differ ({sorted(rates)}): the '
                             'plant of a batch keeps one number of samples a step')
        self.suites = suites
        self.imu_samples_per_step = rates.pop() if rates else 0
        imus = [suite.model.imu for suite in suites]
        self.arrays = bool(suites) and all(imu is not None for imu in imus)
        if not suites:
            return
        self.draws = BatchDraws([suite.draws.seed for suite in suites],
                                slots=suites[0].draws.slots, stream=SUITE_STREAM)
        self.gravity = np.array([suite.gravity for suite in suites])
        if self.arrays:
            # the IMU models' fields as (B,) arrays, for imu_reading
            self.imu = ImuModel(**{field.name: np.array([getattr(imu, field.name)
                                                         for imu in imus]).T
                                   for field in dataclasses.fields(ImuModel)})
            self.faulted = [b for b, suite in enumerate(suites) if suite._faults['imu']]
        mocaps = [suite.model.mocap for suite in suites]
        self.has_mocap = np.array([m is not None for m in mocaps])
        self.mocap_every = np.array([max(suite.mocap_every, 1) for suite in suites])
        self.mocap_steps = np.array([-(-suite.latency_ns // suite.period_ns)
                                     for suite in suites])   # steps from measured to delivered
        self.mocap_model = {name: np.array([0.0 if m is None else getattr(m, name)
                                            for m in mocaps])
                            for name in ('position_noise', 'attitude_noise', 'dropout')}
        self.mocap_faulted = [b for b, suite in enumerate(suites) if suite._faults['mocap']]
        depth = int(self.mocap_steps.max()) + 1
        vehicles = len(suites)
        # the poses measured over the last ``depth`` steps, by step modulo depth
        self.measured = (np.zeros((depth, vehicles), dtype=np.int64),
                         np.zeros((depth, vehicles, 7)), np.zeros((depth, vehicles), dtype=bool))
        self.last_mocap = (np.zeros(vehicles, dtype=np.int64), np.zeros((vehicles, 7)),
                           np.zeros(vehicles, dtype=bool))

    def deliver(self, k: int, state: np.ndarray, sampled) -> SensorStep:
        vehicles = len(self.suites)
        columns = [(samples, [np.broadcast_to(a, (vehicles,)) for a in accel])
                   for samples, accel in sampled]
        if self.arrays:
            imu = (self._imu(k - 1, columns) if k > 0 else
                   SampleBatch(np.zeros((vehicles, 1), dtype=np.int64),
                               np.zeros((vehicles, 1, 6)), np.zeros(vehicles, dtype=np.int64),
                               ImuSample))
        else:
            imu = SampleBatch.of([suite.deliver_imu(k, [(samples[:, b], [a[b] for a in accel])
                                                        for samples, accel in columns])
                                  for b, suite in enumerate(self.suites)], ImuSample)
        return SensorStep(imu, self._mocap(k, state))

    def _imu(self, k: int, columns) -> SampleBatch:
        """Each vehicle's IMU samples of the integration that starts at t_k (SensorSuite's
        ``_imu``, as arrays)."""
        suites, n = self.suites, self.imu_samples_per_step
        noise = normals(self.draws(k)[:suites[0]._imu_slots]).reshape(n, 6, len(suites))
        vehicles = len(suites)
        stamps = np.array([suites[0].imu_stamp(k, j) for j in range(n)], dtype=np.int64)
        steps = np.zeros((6, n, vehicles))
        for b in self.faulted:       # (a bias step depends on the stamp alone)
            for j, stamp in enumerate(stamps.tolist()):
                steps[:, j, b] = suites[b]._bias_steps(stamp)
        # every sample of the step at once: (n, B) arrays
        attitude = np.stack([state[6:] for state, _ in columns], axis=1)
        accel = np.stack([np.stack(a) for _, a in columns], axis=1)
        gyro, force = imu_reading(attitude, accel, self.gravity, self.imu,
                                  noise.transpose(1, 0, 2), steps, np)
        data = np.stack([*gyro, *force], axis=-1).transpose(1, 0, 2).copy()    # (B, n, 6)
        stamps = np.repeat(stamps[None], vehicles, 0)
        taken = np.ones((vehicles, n), dtype=bool)
        for b in self.faulted:       # in time order: a freeze repeats the sample before it
            suite = suites[b]
            for j, stamp in enumerate(stamps[b].tolist()):
                done, sample = suite.imu_fault(stamp)
                if not done:
                    suite.last_imu = ImuSample(stamp, tuple(data[b, j, :3].tolist()),
                                               tuple(data[b, j, 3:].tolist()))
                elif sample is None:
                    taken[b, j] = False
                else:
                    data[b, j] = (*sample.gyro, *sample.accel)
        counts = taken.sum(axis=1)
        for b in np.flatnonzero(counts < n):       # a lost sample: the others move up
            stamps[b, :counts[b]], data[b, :counts[b]] = stamps[b, taken[b]], data[b, taken[b]]
        return SampleBatch(stamps, data, counts, ImuSample)

    def _mocap(self, k: int, state: np.ndarray) -> SampleBatch:
        """The poses step k delivers (SensorSuite's ``deliver_mocap`` as arrays): measured
        at step k by the vehicles whose rate is due, delivered ``mocap_steps`` later."""
        stamp = k * self.suites[0].period_ns
        vehicles = len(self.suites)
        due = self.has_mocap & (k % self.mocap_every == 0)
        slot = k % len(self.measured[0])
        m_stamps, m_data, m_made = self.measured
        m_made[slot] = False
        if due.any():
            row = self.draws(k)[self.suites[0]._imu_slots:self.suites[0]._imu_slots + 7]
            made = due & ~((k > 0) & (row[6] < self.mocap_model['dropout']))
            noise = normals(row[:6])
            x, _, y, _, z, _, roll, _, pitch, _, yaw, _ = state
            model = self.mocap_model
            position = np.stack([x + model['position_noise'] * noise[0],
                                 y + model['position_noise'] * noise[1],
                                 z + model['position_noise'] * noise[2]], axis=-1)
            quat = _rotated(_quaternions(roll, pitch, yaw), model['attitude_noise'] * noise[3:6])
            data = np.concatenate([position, quat], axis=1)
            last_stamps, last_data, has_last = self.last_mocap
            for b in self.mocap_faulted:
                if not due[b]:
                    continue
                suite = self.suites[b]
                if suite._fault('mocap', 'outage', stamp):
                    made[b] = False
                elif suite._fault('mocap', 'freeze', stamp) and has_last[b]:
                    made[b], data[b] = True, last_data[b]
            last_data[made], last_stamps[made], has_last[made] = data[made], stamp, True
            m_stamps[slot], m_data[slot], m_made[slot] = stamp, data, made
        back = k - self.mocap_steps            # the step each vehicle's pose now due was made
        rows = np.arange(vehicles)
        slots = back % len(m_made)
        counts = ((back >= 0) & m_made[slots, rows]).astype(np.int64)
        return SampleBatch(m_stamps[slots, rows][:, None], m_data[slots, rows][:, None],
                           counts, MocapSample)


def batch_rows(steps: list[SampleBatch], vehicles: int) -> list[np.ndarray]:
    """Each vehicle's samples of a batch run, from its steps' SampleBatches: (M, 1 + W) rows
    of (stamp [s], data...), as ``imu_array`` and ``mocap_array`` give for one vehicle."""
    width = max([step.stamps.shape[1] for step in steps], default=1)
    size = 1 + (steps[0].data.shape[2] if steps else 6)
    rows = np.zeros((len(steps), vehicles, width, size))
    taken = np.zeros((len(steps), vehicles, width), dtype=bool)
    for k, step in enumerate(steps):
        n = step.stamps.shape[1]
        rows[k, :, :n, 0] = step.stamps / NS_PER_S
        rows[k, :, :n, 1:] = step.data
        taken[k, :, :n] = np.arange(n) < step.counts[:, None]
    return [rows[:, b][taken[:, b]] for b in range(vehicles)]


def _quaternions(roll, pitch, yaw) -> np.ndarray:
    """``frames.euler_to_quaternion`` of arrays: (B, 4) xyzw, w >= 0."""
    cr, sr = np.cos(roll / 2), np.sin(roll / 2)
    cp, sp = np.cos(pitch / 2), np.sin(pitch / 2)
    cy, sy = np.cos(yaw / 2), np.sin(yaw / 2)
    quat = np.stack([sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
                     cr * cp * sy - sr * sp * cy, cr * cp * cy + sr * sp * sy], axis=-1)
    return np.where(quat[:, 3:] >= 0.0, quat, -quat)


def _rotated(quat: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """``_rotate_small`` of arrays: quaternions (B, 4), small rotations (3, B)."""
    ax, ay, az = angles
    angle = np.sqrt(ax * ax + ay * ay + az * az)
    small = angle < 1e-12
    safe = np.where(small, 1.0, angle)
    s = np.sin(safe / 2) / safe
    bx, by, bz, bw = ax * s, ay * s, az * s, np.cos(safe / 2)
    x, y, z, w = quat.T
    out = np.stack([w * bx + x * bw + y * bz - z * by, w * by - x * bz + y * bw + z * bx,
                    w * bz + x * by - y * bx + z * bw, w * bw - x * bx - y * by - z * bz],
                   axis=-1)
    out = np.where(out[:, 3:] >= 0.0, out, -out)
    return np.where(small[:, None], quat, out)


def imu_reading(attitude, world_accel, gravity, model, w, steps, trig=math):
    """What the IMU reads, (gyro, specific force), of a vehicle whose attitude is ``attitude``
    (roll, its rate, pitch, its rate, yaw, its rate) under the world acceleration
    ``world_accel``: the body rates and R^T (a + g) plus the model's bias, the noise of the
    six standard normals ``w`` and the bias ``steps``. On floats (``trig=math``) or on (B,)
    arrays, a batch's (``trig=numpy``; the model's fields then (B,) arrays too)."""
    roll, droll, pitch, dpitch, yaw, dyaw = attitude
    p, q, r = euler_rates_to_body_rates(roll, pitch, (droll, dpitch, dyaw), trig)
    ax, ay, az = world_accel
    fx, fy, fz = _world_to_body(roll, pitch, yaw, (ax, ay, az + gravity), trig)
    (bgx, bgy, bgz), (bax, bay, baz) = model.gyro_bias, model.accel_bias
    gyro_noise, accel_noise = model.gyro_noise, model.accel_noise
    s1, s2, s3, s4, s5, s6 = steps
    return ((p + bgx + gyro_noise * w[0] + s1, q + bgy + gyro_noise * w[1] + s2,
             r + bgz + gyro_noise * w[2] + s3),
            (fx + bax + accel_noise * w[3] + s4, fy + bay + accel_noise * w[4] + s5,
             fz + baz + accel_noise * w[5] + s6))


def _world_to_body(roll: float, pitch: float, yaw: float,
                   vector: tuple[float, float, float], trig=math) -> tuple[float, float, float]:
    """R^T v: a world (ENU) vector in base_link (FLU)."""
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = rotation_matrix(roll, pitch, yaw, trig)
    x, y, z = vector
    return (r00 * x + r10 * y + r20 * z, r01 * x + r11 * y + r21 * z,
            r02 * x + r12 * y + r22 * z)


def imu_array(samples: list[ImuSample]) -> np.ndarray:
    """(M, 7): stamp [s], gyro xyz, specific force xyz."""
    return np.array([(s.stamp_ns / NS_PER_S, *s.gyro, *s.accel) for s in samples],
                    dtype=float).reshape(-1, 7)


def mocap_array(samples: list[MocapSample]) -> np.ndarray:
    """(K, 8): stamp [s], position xyz, quaternion xyzw."""
    return np.array([(s.stamp_ns / NS_PER_S, *s.position, *s.quaternion) for s in samples],
                    dtype=float).reshape(-1, 8)
