"""The whole loop in one process: plant, delay line, control law and faults, step by step.

It runs exactly the lockstep protocol of the ROS graph, for one scenario (``simulate``) or many
stepped together with numpy (``simulate_batch``): at t_k the true state goes through the
sensor model (or, with a state estimator, the sensor suite's samples of the step through the
estimator) and the delay line, the scenario's control law answers through the mixer with
thrusts (an active law given the fault state of t_(k-d)), the faults act on them, and the
plant (the scenario's true vehicle) integrates [t_k, t_k+1] under that zero-order hold and the
disturbance force of the step.
"""

from __future__ import annotations

import dataclasses
import mmap
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from quad_ftc_ros.core.controllers.fallback import estimate_is_stale
from quad_ftc_ros.core.controllers.host import ControllerHost, LawError
from quad_ftc_ros.core.controllers.registry import ControllerSpec
from quad_ftc_ros.core.delays import LockstepDelays
from quad_ftc_ros.core.disturbance import Wind
from quad_ftc_ros.core.errors import ConfigError
from quad_ftc_ros.core.estimators.host import (
    EstimatorBatch,
    EstimatorError,
    EstimatorHost,
    reported_fault,
)
from quad_ftc_ros.core.estimators.registry import EstimatorSpec
from quad_ftc_ros.core.faults import FaultBatch, FaultState
from quad_ftc_ros.core.model import STATE_NAMES, STATE_SIZE
from quad_ftc_ros.core.plant import Plant
from quad_ftc_ros.core.randomness import BatchDraws, StepDraws
from quad_ftc_ros.core.reference import Reference
from quad_ftc_ros.core.scenario import Scenario
from quad_ftc_ros.core.sensor_suite import (
    batch_rows,
    imu_array,
    mocap_array,
    SensorSuite,
    SuiteBatch,
)
from quad_ftc_ros.core.sensors import Sensors
from quad_ftc_ros.core.state_estimators.host import (
    position_std,
    StateEstimatorBatch,
    StateEstimatorError,
    StateEstimatorHost,
)
from quad_ftc_ros.core.state_estimators.registry import StateEstimatorSpec
from quad_ftc_ros.core.timebase import NS_PER_S
from quad_ftc_ros.core.vehicle import ModelConfig, VehicleParams
from quad_ftc_ros.core.xp import BATCH, SCALAR

# Every recorded signal and its width per step; 'telemetry' stands for the law's own signals.
# 'fault_stuck' and 'disturbance' exist in runs with a stuck rotor or a disturbance.
SIGNALS = {'state': STATE_SIZE, 'state_delayed': STATE_SIZE, 'effort': 4, 'thrust_cmd': 4,
           'thrust_applied': 4, 'fault_k': 4, 'fault_stuck': 4, 'disturbance': 3,
           'fault_estimate': 4, 'fault_std': 4, 'fault_decision': 4, 'fault_stuck_thrust': 4}
# with an estimator, in the order of estimators.base.FaultEstimate's fields
ESTIMATE_SIGNALS = ('fault_estimate', 'fault_std', 'fault_decision', 'fault_stuck_thrust')
# the sensor suite's samples (runs with a suite): each run's own rows, kept only when asked
SAMPLE_SIGNALS = ('imu', 'mocap')
ALL_SIGNALS = (*SIGNALS, 'telemetry', *SAMPLE_SIGNALS)


@dataclasses.dataclass
class Conditions:
    """What the loop does not design but meets: the faults, the sensors, the wind and the true
    vehicle, for one vehicle or a batch."""

    faults_at: Callable[[int], FaultState]   # the fault state of step k
    plant_vehicle: VehicleParams             # fields floats, or (B,) arrays where they differ
    sensors: Sensors | None = None
    wind: Wind | None = None
    draws: Callable[[int], np.ndarray] | None = None   # the random draws of step k
    stuck: bool = False                      # some rotor is stuck at some step
    suite: SensorSuite | SuiteBatch | None = None    # the rig's sensors


@dataclasses.dataclass
class Result:
    """Every signal of a run, one row per control step k (stamp t_k)."""

    scenario: Scenario
    config: ModelConfig
    stamps_ns: np.ndarray       # (N,) int64
    state: np.ndarray           # (N, 12) true state at t_k, paper order
    state_delayed: np.ndarray   # (N, 12) what the controller saw at t_k
    effort: np.ndarray          # (N, 4) U1..U4 asked by the controller
    thrust_cmd: np.ndarray      # (N, 4) F1..F4 commanded (mixer output) [N]
    thrust_applied: np.ndarray  # (N, 4) k_i F_i reaching the rotors [N]
    fault_k: np.ndarray         # (N, 4) Delta(t_k)
    telemetry: dict             # the law's signals by name, (N, width) each (ftsmc: surfaces)
    final_state: np.ndarray     # (12,) state at t_N = duration
    fault_stuck: np.ndarray | None = None   # (N, 4) stuck thrusts [N], nan where not stuck
    disturbance: np.ndarray | None = None   # (N, 3) force in world over [t_k, t_k+1] [N]
    fault_estimate: np.ndarray | None = None   # (N, 4) k_hat of the fault estimator, if one ran
    fault_std: np.ndarray | None = None        # (N, 4) its 1-sigma
    fault_decision: np.ndarray | None = None   # (N, 4) 0 healthy, 1 loss, 2 stuck
    fault_stuck_thrust: np.ndarray | None = None   # (N, 4) [N] where declared stuck, else nan
    # The law's failure (LawError.failure's line) when it raised or gave a non-finite U for a
    # finite state: from that step on the host's fallback flew, as in the controller node.
    law_failure: str | None = None
    # The fault estimator's (EstimatorError.failure's line): its last good estimate was held.
    estimator_failure: str | None = None
    # With the sensor suite: the samples delivered, (M, 7) and (K, 8) (sensor_suite.imu_array)
    imu: np.ndarray | None = None
    mocap: np.ndarray | None = None
    # With a state estimator: its estimate and 1-sigma at t_k (N, 12), its warnings per step
    # ('|'-joined names, '' when none), the steps it was stale on (the fallback flew), and
    # its failure's line (its last good estimate was held)
    state_estimate: np.ndarray | None = None
    state_std: np.ndarray | None = None
    sensor_warnings: np.ndarray | None = None
    stale: np.ndarray | None = None
    state_estimator_failure: str | None = None

    @property
    def failures(self) -> list[str]:
        """Every plug-in failure of the run, one line each."""
        return [f for f in (self.law_failure, self.estimator_failure,
                            self.state_estimator_failure) if f is not None]

    @property
    def t(self) -> np.ndarray:
        """Time of each step [s]."""
        return self.stamps_ns / NS_PER_S

    def arrays(self) -> dict[str, np.ndarray]:
        """The arrays under the names ``--out`` saves them with; ``disturbance`` (N x 6: force
        x y z, then the zero torque, as on /quad/disturbance) and ``fault_stuck`` when set;
        ``recoverable`` the run's label as a code (2 yes, 1 without yaw, 0 no:
        core.recoverability)."""
        optional = {}
        if self.disturbance is not None:
            optional['disturbance'] = np.hstack([self.disturbance,
                                                 np.zeros_like(self.disturbance)])
        if self.fault_stuck is not None:
            optional['fault_stuck'] = self.fault_stuck
        if self.fault_estimate is not None:
            optional.update(fault_estimate=self.fault_estimate, fault_std=self.fault_std,
                            fault_decision=self.fault_decision,
                            fault_stuck_thrust=self.fault_stuck_thrust)
        for name in ('imu', 'mocap', 'state_estimate', 'state_std', 'sensor_warnings',
                     'stale'):
            if getattr(self, name) is not None:
                optional[name] = getattr(self, name)
        return {
            't': self.t, 'stamp_ns': self.stamps_ns, 'state': self.state,
            'state_delayed': self.state_delayed, 'effort': self.effort,
            'thrust_cmd': self.thrust_cmd, 'thrust_applied': self.thrust_applied,
            'fault_k': self.fault_k, **optional, **self.telemetry,
            'final_state': self.final_state, 'state_names': np.array(STATE_NAMES),
            'controller': np.array(self.scenario.controller.name),
            'reference': self.scenario.reference.as_array(),
            'recoverable': np.array(self.scenario.recoverability(self.config.vehicle).code),
            **({} if self.law_failure is None else {'law_failure': np.array(self.law_failure)}),
            **({} if self.estimator_failure is None else
               {'estimator_failure': np.array(self.estimator_failure)}),
            **({} if self.state_estimator_failure is None else
               {'state_estimator_failure': np.array(self.state_estimator_failure)}),
        }

    def save(self, path: Path) -> None:
        """Write every array to an ``.npz`` file."""
        np.savez_compressed(path, **self.arrays())


def simulate(scenario: Scenario, config: ModelConfig | None = None) -> Result:
    """Run ``scenario`` in process and return every signal.

    A law that raises, or gives a non-finite U for a finite state, fails the run at that
    step: from it on the host's fallback flies (as in the controller node), the run
    finishes, and ``Result.law_failure`` says who failed, when and how.
    """
    config = scenario.model_config() if config is None else config
    stamps = scenario.stamps_ns()
    schedule = scenario.fault_schedule()
    table = schedule.table(stamps)

    def faults_at(k: int) -> FaultState:
        return FaultState(table.k[k], None if table.stuck is None else table.stuck[k])
    period_s = scenario.period_ns / NS_PER_S
    conditions = Conditions(
        faults_at, scenario.plant_vehicle(config.vehicle),
        sensors=Sensors.of(scenario.sensors) if scenario.sensors.enabled else None,
        wind=Wind.of(scenario.disturbance, period_s) if scenario.disturbance.enabled else None,
        draws=StepDraws(scenario.run_seed) if scenario.random else None,
        stuck=schedule.has_stuck,
        suite=(SensorSuite(scenario.suite, seed=scenario.run_seed,
                           control_rate=scenario.control_rate,
                           gravity=scenario.plant_vehicle(config.vehicle).gravity)
               if scenario.suite.enabled else None))
    rows, final_state, failures = _run_loop(
        SCALAR, config, scenario.controller, scenario.control_rate, scenario.steps,
        scenario.initial_state, scenario.delays, scenario.reference, conditions,
        estimator=scenario.estimator, state_estimator=scenario.state_estimator)
    failure, estimator_failure, state_failure = (None if f is None else f.failure
                                                 for f in failures)
    return Result(scenario=scenario, config=config, stamps_ns=stamps, final_state=final_state,
                  law_failure=failure, estimator_failure=estimator_failure,
                  state_estimator_failure=state_failure, **rows)


def check_memory(scenario: Scenario, *, bytes_per_step: int | None = None,
                 what: str = 'arrays') -> None:
    """Refuse (ConfigError on the scenario's duration) a run whose per-step records would not
    fit in the memory free now: ``bytes_per_step`` (default: every signal of ``simulate`` and a
    law's telemetry, allowed 32 wide) times its steps."""
    per_step = bytes_per_step or 8 * (sum(SIGNALS.values()) + 32)
    needed = scenario.steps * per_step
    free = available_memory()
    if free is not None and needed > free:
        raise ConfigError(scenario.source, 'duration', f'{scenario.duration:g} s is '
                          f'{scenario.steps} steps, whose {what} take {needed / 1e9:.3g} GB; '
                          f'{free / 1e9:.3g} GB of memory are free')


def available_memory() -> int | None:
    """Bytes of memory free for a new allocation now (MemAvailable), None where unknown."""
    try:
        for line in Path('/proc/meminfo').read_text().splitlines():
            if line.startswith('MemAvailable:'):
                return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return None


def simulate_batch(scenarios: Sequence[Scenario], config: ModelConfig | None = None, *,
                   signals: Sequence[str] = ALL_SIGNALS) -> list[Result]:
    """Run many scenarios stepped together with numpy: the same results as ``simulate`` each.

    They may differ in initial state, reference, faults, delays, sensors, the sensor suite's
    noise, latency and faults, disturbance, seed and plant; they must share the duration, the
    control rate (one step advances every vehicle), the controller (one law instance steps
    them all, so the law must support batches), the fault and the state estimator, and
    whether a sensor suite runs. A law or an estimator that raises ends the batch with its
    error (run each alone to tell which run it was). Only ``signals`` are recorded
    (the others are None in the results): all of them take 368 bytes per vehicle and step, and
    recording is a third of the cost of a large batch; a suite's samples ('imu', 'mocap') are
    each run's own rows, kept when asked. Each result's arrays are views into the batch's.
    """
    if any(s.vehicle != scenarios[0].vehicle for s in scenarios):
        raise ValueError('a batch flies one vehicle: these scenarios name '
                         f'{sorted({s.vehicle for s in scenarios})}')
    config = scenarios[0].model_config() if config is None else config
    unknown = sorted(set(signals) - set(ALL_SIGNALS))
    if unknown:
        raise ValueError(f'batch: unknown signals {unknown}; known: {", ".join(ALL_SIGNALS)}')
    if not scenarios:
        return []
    first = scenarios[0]
    for scenario in scenarios[1:]:
        if batch_key(scenario) != batch_key(first):
            raise ValueError(
                f'batch: scenario {scenario.name!r} has {_batch_said(scenario)}, '
                f'{first.name!r} {_batch_said(first)} (a batch shares duration, control rate, '
                'controller, estimators and whether a sensor suite runs)')
    stamps = first.stamps_ns()
    reference = Reference(*(np.array(values) for values in
                            zip(*(s.reference.as_array() for s in scenarios))))
    schedules = [s.fault_schedule() for s in scenarios]
    faults = FaultBatch(schedules)
    period_s = first.period_ns / NS_PER_S
    random = any(s.random for s in scenarios)
    conditions = Conditions(
        lambda k: faults.state(int(stamps[k])),
        batch_vehicle([s.plant_vehicle(config.vehicle) for s in scenarios]),
        sensors=(Sensors.batch([s.sensors for s in scenarios])
                 if any(s.sensors.enabled for s in scenarios) else None),
        wind=(Wind.batch([s.disturbance for s in scenarios], period_s)
              if any(s.disturbance.enabled for s in scenarios) else None),
        draws=BatchDraws([s.run_seed if s.random else None for s in scenarios])
        if random else None, stuck=faults.has_stuck,
        suite=(SuiteBatch([SensorSuite(s.suite, seed=s.run_seed, control_rate=s.control_rate,
                                       gravity=s.plant_vehicle(config.vehicle).gravity)
                           for s in scenarios]) if first.suite.enabled else None))
    rows, final_state, _ = _run_loop(
        BATCH, config, first.controller, first.control_rate, first.steps,
        np.stack([s.initial_state for s in scenarios], axis=-1),
        np.stack([s.delays for s in scenarios], axis=-1), reference, conditions, signals,
        estimator=first.estimator, state_estimator=first.state_estimator)
    samples = {name: rows.pop(name, None) for name in ('imu', 'mocap')}   # a list per vehicle
    results = []
    for b, (scenario, schedule) in enumerate(zip(scenarios, schedules)):
        columns = {name: _column(values, b) for name, values in rows.items()}
        columns.update({name: None if per_vehicle is None else per_vehicle[b]
                        for name, per_vehicle in samples.items()})
        if not scenario.disturbance.enabled:
            columns['disturbance'] = None
        if not schedule.has_stuck:
            columns['fault_stuck'] = None
        results.append(Result(scenario=scenario, config=config, stamps_ns=stamps,
                              final_state=final_state[:, b].copy(), **columns))
    return results


def batch_vehicle(vehicles: Sequence[VehicleParams]) -> VehicleParams:
    """One VehicleParams for a batch: a field shared by all stays a float, one that differs
    becomes a (B,) array (the plant's arithmetic broadcasts over the batch)."""
    fields = {}
    for field in dataclasses.fields(VehicleParams):
        values = [getattr(v, field.name) for v in vehicles]
        fields[field.name] = values[0] if len(set(values)) == 1 else np.array(values)
    return VehicleParams(**fields)


def batch_key(scenario: Scenario) -> tuple:
    """Scenarios with equal keys can be stepped together in one batch."""
    return (scenario.steps, scenario.period_ns, scenario.controller, scenario.estimator,
            scenario.suite.enabled, scenario.state_estimator, scenario.vehicle)


def _batch_said(scenario: Scenario) -> str:
    """What of ``scenario`` a batch must share, in words."""
    estimators = ', '.join(f'{what} {spec.name}' for what, spec in (
        ('estimator', scenario.estimator), ('state estimator', scenario.state_estimator))
        if spec is not None)
    return (f'{scenario.steps} steps of {scenario.period_ns} ns under '
            f'{scenario.controller.name}' + (f', {estimators}' if estimators else '')
            + (', a sensor suite' if scenario.suite.enabled else ''))


def _column(values, b: int):
    """Vehicle b of a batch signal (a dict of them for the telemetry)."""
    if isinstance(values, dict):
        return {name: array[..., b] for name, array in values.items()}
    return None if values is None else values[..., b]


def _signal_array(shape: tuple[int, ...]) -> np.ndarray:
    """An empty float array; a large one in memory mapped up front (MAP_POPULATE), since
    faulting in a batch's hundreds of MB page by page costs ~10 % of its run."""
    nbytes = int(np.prod(shape)) * 8
    populate = getattr(mmap, 'MAP_POPULATE', None)
    if populate is None or nbytes < 1 << 24:
        return np.empty(shape)
    memory = mmap.mmap(-1, nbytes, flags=mmap.MAP_PRIVATE | mmap.MAP_ANONYMOUS | populate)
    return np.frombuffer(memory, dtype=float).reshape(shape)


def _run_loop(xp, config: ModelConfig, controller: ControllerSpec, control_rate: float,
              steps: int, initial_state: np.ndarray, delays: np.ndarray, reference: Reference,
              conditions: Conditions, signals: Sequence[str] = ALL_SIGNALS, *,
              estimator: EstimatorSpec | None = None,
              state_estimator: StateEstimatorSpec | None = None) -> tuple[dict, np.ndarray, tuple]:
    """The lockstep loop, for one vehicle (SCALAR) or a batch (BATCH, last axis B); the
    controller is built on the nominal vehicle of ``config``, the plant is the conditions'.
    Returns the signals, the final state and the plug-ins' failures: for one vehicle, from the
    first step whose law fails the host's fallback flies to the end (a batch raises it), and
    from the first whose estimator fails its last good estimate is held.

    With a fault ``estimator`` (host.EstimatorBatch in a batch), the estimate of step k comes from
    that step's feedback and the thrusts commanded at step k - 1, and an active law is given
    it instead of the injector's fault state: k_hat where a rotor is declared faulty, 1
    elsewhere; a batch whose estimator fails raises it, as for a law.

    With the sensor suite step k delivers its samples (in a batch, each vehicle's own); with a
    ``state_estimator`` the feedback is its estimate of t_k from them instead of the true
    state, and the controller's fallback flies on every step whose estimate is stale (its
    position 1-sigma above ``fallback.max_position_std``), in a batch for those vehicles
    alone; a batch whose state estimator fails raises it."""
    host = ControllerHost(controller, config.vehicle, control_rate=control_rate, xp=xp)
    estimating = (None if estimator is None else
                  EstimatorHost(estimator, config.vehicle, control_rate=control_rate,
                                delays=delays) if xp is SCALAR else
                  EstimatorBatch(estimator, config.vehicle, control_rate=control_rate,
                                 delays=delays))
    period = host.period_ns
    dt = period / NS_PER_S
    batch = initial_state.shape[1:]            # () or (B,)
    plant = Plant(conditions.plant_vehicle, config.rotor, substeps=config.substeps,
                  initial_state=initial_state, xp=xp)
    delay = LockstepDelays(delays, period)
    sensors, wind, draws = conditions.sensors, conditions.wind, conditions.draws
    suite = conditions.suite
    states = (None if state_estimator is None else
              (StateEstimatorHost if xp is SCALAR else StateEstimatorBatch)(
                  state_estimator, config.vehicle, control_rate=control_rate,
                  initial_state=initial_state))
    # the samples delivered (in a batch, each step's SampleBatch), when kept
    imu_samples: list = []
    mocap_samples: list = []
    keep_imu, keep_mocap = 'imu' in signals, 'mocap' in signals
    records = 0 if states is None else steps        # the estimate's, with an estimator only
    estimated = {name: np.empty((records, STATE_SIZE) + batch) for name in ('state_estimate',
                                                                            'state_std')}
    warnings = np.empty((records,) + batch, dtype=object)
    stale = np.zeros((records,) + batch, dtype=bool)
    state_failure: StateEstimatorError | None = None
    widths = dict(SIGNALS, **{f'telemetry.{name}': width
                              for name, width in host.telemetry.items()})
    absent = {'fault_stuck'} - ({'fault_stuck'} if conditions.stuck else set())
    absent |= set() if wind is not None else {'disturbance'}
    absent |= set() if estimating is not None else set(ESTIMATE_SIGNALS)
    kept = set(signals) - absent | ({f'telemetry.{name}' for name in host.telemetry}
                                    if 'telemetry' in signals else set())
    # (N, width) or (N, width, B): a step writes one contiguous block; a signal not kept is
    # written to a scratch row (row k * 0).
    rows = {name: _signal_array((steps if name in kept else 1, width) + batch)
            for name, width in widths.items()}
    keep = {name: int(name in kept) for name in widths}
    telemetry_rows = {name: (rows[f'telemetry.{name}'], keep[f'telemetry.{name}'])
                      for name in host.telemetry}
    lag = host.fault_lag_steps if host.active else None
    healthy = FaultState(np.ones((4,) + batch), None)
    force = None
    failure: LawError | None = None
    estimator_failure: EstimatorError | None = None
    for k in range(steps):
        step_draws = None if draws is None else draws(k)
        sample = plant.state if sensors is None else sensors.measure(step_draws, plant.state)
        if suite is not None:
            delivered = suite.deliver(k, plant.state, plant.sampled)
            if xp is SCALAR:
                imu_samples += delivered.imu if keep_imu else ()
                mocap_samples += delivered.mocap if keep_mocap else ()
            else:
                imu_samples += (delivered.imu,) if keep_imu else ()
                mocap_samples += (delivered.mocap,) if keep_mocap else ()
            if states is not None:
                if state_failure is None:
                    try:
                        states.step(k * period, delivered.imu, delivered.mocap)
                    except StateEstimatorError as exc:
                        if xp is not SCALAR:
                            raise
                        state_failure = exc
                sample = states.last.state
                estimated['state_estimate'][k], estimated['state_std'][k] = states.last[:2]
                warnings[k] = ('|'.join(states.last.warnings) if xp is SCALAR else
                               ['|'.join(said) for said in states.last.warnings])
                stale[k] = estimate_is_stale(host.fallback_params, position_std(states.last))
        measured = delay.push_release(sample)
        reported = (None if lag is None else healthy if k < lag
                    else conditions.faults_at(k - lag))
        if estimating is not None:
            if estimator_failure is None:
                try:
                    estimating.step(k * period, measured, host.last_thrusts)
                except EstimatorError as exc:
                    if xp is not SCALAR:
                        raise
                    estimator_failure = exc
            estimate = estimating.last          # this step's, or the last good one
            if host.active:
                reported = reported_fault(estimate)
            for name, value in zip(ESTIMATE_SIGNALS, estimate):
                rows[name][k * keep[name]] = value
        if failure is None:
            try:
                output = host.step(k * period, measured, reference,
                                   *(() if reported is None else reported))
            except LawError as exc:
                if xp is not SCALAR:
                    raise
                failure = exc
        if failure is not None or (states is not None and xp is SCALAR and stale[k]):
            output = host.fallback()
        elif states is not None and xp is not SCALAR:
            output = host.fallback_where(output, stale[k])
        fault = conditions.faults_at(k)
        applied = fault.apply(output.thrusts)
        if wind is not None:
            force = wind.force(step_draws)
            rows['disturbance'][k * keep['disturbance']] = force
        if fault.stuck is not None:
            rows['fault_stuck'][k * keep['fault_stuck']] = fault.stuck
        for name, value in (('state', plant.state), ('state_delayed', measured),
                            ('effort', output.efforts), ('thrust_cmd', output.thrusts),
                            ('thrust_applied', applied), ('fault_k', fault.k)):
            rows[name][k * keep[name]] = value
        for name, (row, kept_row) in telemetry_rows.items():   # nan on a fallback step
            row[k * kept_row] = output.telemetry.get(name, np.nan)
        plant.step(applied, dt, force,
                   samples=0 if suite is None else suite.imu_samples_per_step)
    kept_rows = {name: values if keep[name] else None for name, values in rows.items()
                 if name in SIGNALS}
    kept_rows['telemetry'] = {name: row for name, (row, kept) in telemetry_rows.items() if kept}
    if suite is not None and xp is SCALAR:
        kept_rows.update(imu=imu_array(imu_samples) if keep_imu else None,
                         mocap=mocap_array(mocap_samples) if keep_mocap else None)
    elif suite is not None:
        kept_rows.update(imu=batch_rows(imu_samples, batch[0]) if keep_imu else None,
                         mocap=batch_rows(mocap_samples, batch[0]) if keep_mocap else None)
    if states is not None:
        kept_rows.update(estimated, sensor_warnings=warnings.astype(str), stale=stale)
    return kept_rows, plant.state.copy(), (failure, estimator_failure, state_failure)
