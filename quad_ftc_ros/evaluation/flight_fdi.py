"""A fault estimator run in process over a bag's odometry and commands (``quad-ftc fdi``), and
its decisions scored against a flight log's fault label.

The estimators are discrete-time at a fixed control rate. A flight log's samples are not: PX4's
rate loop logs every ~3.95 ms with ±0.5 ms of jitter and drops about one sample in ten (a gap of
up to 41 ms in the RflyMAD logs). So the estimator is stepped on a uniform grid at ``rate``
(default: the odometry's median period, to the microsecond), from the first odometry sample:
the state linearly interpolated between the two samples around each grid stamp (yaw
unwrapped), and as the command of the period before each stamp the newest /quad/thrust_cmd at
or before the stamp before it (the command a controller had given then). The estimator reads
only these two topics: a bag's label and record are read for the score, never for the
estimates.

The score (``score``) follows a flight log's label (/quad/fault_state: the effectiveness of
each motor per label sample). Times are from the label's first faulty sample; the fault
itself began after its last healthy one (the label is sampled every ~100 ms):
- false alarms: declarations begun in the hover, from takeoff (the record's) + HOVER_AFTER to the
  last healthy sample; their count and the first's time;
- detection: the first declaration of a labelled motor after the last healthy sample;
- held: every labelled motor declared at DECLARED_BY and at every step from then to HELD_TO;
- isolated: held, and no other motor declared from the last healthy sample to HELD_TO;
- kind: the labelled motor's decision at DECLARED_BY (a loss, or stuck: at zero thrust both
  describe a total loss);
- k_hat: the labelled motor's mean k_hat over K_WINDOW, against the label's k.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np

from quad_ftc_ros.bags.flight_log import RECORD_KEY, TOPICS
from quad_ftc_ros.bags.reader import BagData, BagError
from quad_ftc_ros.core.estimators.base import FaultEstimate, KIND_NAMES
from quad_ftc_ros.core.estimators.host import EstimatorBatch, EstimatorError
from quad_ftc_ros.core.estimators.registry import EstimatorSpec
from quad_ftc_ros.core.model import YAW
from quad_ftc_ros.core.timebase import NS_PER_S, period_ns
from quad_ftc_ros.core.vehicle import VehicleParams

# the default topic map's topics, as a flight log's bag names them
ODOMETRY, COMMANDS, LABEL = (TOPICS[role] for role in ('state_in', 'thrust_cmd', 'fault_state'))
HOVER_AFTER = 2.0           # [s] after takeoff the hover's false alarms are counted from
DECLARED_BY = 0.130         # [s] after the label's first faulty sample: the motor is declared
HELD_TO = 0.150             # [s] ... and held to this
K_WINDOW = (0.100, 0.150)   # [s] the labelled motor's k_hat is averaged over
K_MAX = 0.4                 # the mean k_hat a target asks at most (a total loss in the logs)


@dataclasses.dataclass(frozen=True)
class GridInputs:
    """What the estimator is given, one row per grid step."""

    stamps: np.ndarray          # (N,) int64 [ns] on the bag's clock
    state: np.ndarray           # (N, 12) paper order
    commands: np.ndarray        # (N, 4) [N] the command of the period ending at each stamp
    rate: float                 # [Hz] of the grid
    source_rate: float          # [Hz] the odometry's median rate


@dataclasses.dataclass(frozen=True)
class Estimates:
    """The estimator's output per grid step."""

    stamps: np.ndarray          # (N,) int64 [ns]
    k_hat: np.ndarray           # (N, 4)
    std: np.ndarray             # (N, 4)
    decision: np.ndarray        # (N, 4) int codes
    stuck_thrust: np.ndarray    # (N, 4) [N], nan where not declared stuck
    failure: str | None = None  # the estimator's failure, its last good estimate held since

    def at(self, i: int) -> FaultEstimate:
        """The estimate of step ``i``."""
        return FaultEstimate(self.k_hat[i], self.std[i], self.decision[i], self.stuck_thrust[i])


@dataclasses.dataclass(frozen=True)
class Label:
    """A flight log's fault label, as the score reads it."""

    last_healthy_ns: int
    first_faulty_ns: int
    motors: tuple[int, ...]     # 0-based, the motors the first faulty sample labels
    k: tuple[float, ...]        # their effectiveness then
    takeoff_ns: int | None      # from the bag's record


@dataclasses.dataclass(frozen=True)
class FlightScore:
    """One estimator on one labelled log (module docstring); times [s] from the label's first
    faulty sample."""

    false_alarms: int
    first_false_alarm: float    # [s] from takeoff; nan without one
    detection: float            # nan when never declared after the last healthy sample
    held: bool                  # the labelled motors declared from DECLARED_BY to HELD_TO
    isolated: bool              # held, and no other motor declared
    others: tuple[int, ...]     # 1-based motors declared that the label does not name
    kind: int                   # the decision code of the labelled motor at DECLARED_BY
    k_hat: float                # its mean k_hat over K_WINDOW
    label_k: float
    motors: tuple[int, ...]     # 1-based, the labelled motors

    def rows(self) -> list[tuple[str, str]]:
        """The score as (what, value) rows."""
        ms = f'{DECLARED_BY * 1e3:.0f} ms'
        named = ', '.join(f'motor {m}' for m in self.motors)
        return [
            ('label', f'{named} at k {self.label_k:.2f}'),
            (f'false alarms (takeoff + {HOVER_AFTER:g} s to the last healthy sample)',
             f'{self.false_alarms}' + ('' if self.false_alarms == 0 else
                                      f' (the first {self.first_false_alarm:.2f} s after '
                                      'takeoff)')),
            ('detection [ms after the first faulty sample]',
             '-' if math.isnan(self.detection) else f'{self.detection * 1e3:.1f}'),
            (f'isolated (declared by {ms}, held to {HELD_TO * 1e3:.0f} ms, no other)',
             'yes' if self.isolated else 'no' + (
                 f' (also declared: {", ".join(f"motor {m}" for m in self.others)})'
                 if self.others else '')),
            (f'kind at {ms}', KIND_NAMES[self.kind]),
            (f'k_hat over {K_WINDOW[0] * 1e3:.0f}-{K_WINDOW[1] * 1e3:.0f} ms',
             f'{self.k_hat:.2f} (label {self.label_k:.2f})'),
            (f'targets met (no false alarm, isolated, k_hat <= {K_MAX:g}: a total loss)',
             'yes' if self.meets_targets else 'no'),
        ]

    @property
    def meets_targets(self) -> bool:
        """No false alarm, isolated, and k_hat at most K_MAX."""
        return self.false_alarms == 0 and self.isolated and self.k_hat <= K_MAX


def grid_inputs(bag: BagData, rate: float | None = None) -> GridInputs:
    """The estimator's inputs on a uniform grid at ``rate`` [Hz] (default: the odometry's
    median period to the microsecond); BagError when a topic is missing or too short."""
    odometry, commands = bag[ODOMETRY], bag[COMMANDS]
    if len(odometry) < 2 or len(commands) < 1:
        raise BagError(f'{bag.path}: {ODOMETRY} has {len(odometry)} messages and {COMMANDS} '
                       f'{len(commands)}: too few to estimate from')
    t = odometry.stamp_ns
    if np.any(np.diff(t) <= 0):
        raise BagError(f'{bag.path}: {ODOMETRY} stamps do not increase (at '
                       f'{t[int(np.argmax(np.diff(t) <= 0))] / NS_PER_S:.6f} s)')
    median = float(np.median(np.diff(t)))
    source_rate = NS_PER_S / median
    if rate is None:        # a whole number of microseconds per period
        rate = NS_PER_S / (1000.0 * max(round(median / 1000.0), 1))
    if not (math.isfinite(rate) and rate > 0.0):
        raise BagError(f'{bag.path}: grid rate {rate} Hz: expected a positive rate')
    period = period_ns(rate)        # whole nanoseconds: a node pairs stamps exactly
    stamps = t[0] + np.arange((t[-1] - t[0]) // period + 1, dtype=np.int64) * period
    state = np.array(odometry.values['state'], dtype=float)
    state[:, YAW] = np.unwrap(state[:, YAW])
    grid_state = np.column_stack([np.interp(stamps, t, state[:, c])
                                  for c in range(state.shape[1])])
    efforts = np.asarray(commands.values['effort'], dtype=float)
    # the command in force over (stamp_(i-1), stamp_i]: the newest at or before stamp_(i-1)
    before = np.searchsorted(commands.stamp_ns, np.concatenate([stamps[:1], stamps[:-1]]),
                             side='right') - 1
    held = np.where(before[:, None] >= 0, efforts[np.maximum(before, 0)], 0.0)
    return GridInputs(stamps, grid_state, held, rate, source_rate)


def run_estimator(inputs: GridInputs, spec: EstimatorSpec, vehicle: VehicleParams) -> Estimates:
    """Step the estimator of ``spec`` over the grid (no delay: a log's feedback is as the
    autopilot had it). An estimator that fails is not stepped again: its last good estimate
    is held to the end and ``failure`` says so, as in a run. A batch of one vehicle: an
    estimator that batches steps faster as arrays (mm: 3.5 s against 5.2 s over a 22 s log),
    to the same estimates."""
    batch = EstimatorBatch(spec, vehicle, control_rate=inputs.rate, delays=np.zeros((12, 1)))
    rows, failure = [], None
    for stamp, state, command in zip(inputs.stamps, inputs.state, inputs.commands):
        if failure is None:
            try:
                batch.step(int(stamp), state[:, None], command[:, None])
            except EstimatorError as exc:
                failure = exc.failure
        rows.append(batch.last)
    return Estimates(inputs.stamps, *(np.array([row[part][:, 0] for row in rows])
                                      for part in range(4)), failure=failure)


def bag_label(bag: BagData) -> Label | None:
    """The label of a flight log's bag from its /quad/fault_state; None when it has none or
    the fault never begins."""
    if LABEL not in bag.topics:
        return None
    topic = bag[LABEL]
    k = np.asarray(topic.values['position'], dtype=float)
    faulty = np.flatnonzero(np.any(k < 1.0, axis=1))
    if not len(faulty) or faulty[0] == 0:
        return None
    first = int(faulty[0])
    motors = tuple(int(m) for m in np.flatnonzero(k[first] < 1.0))
    record = json.loads(bag.custom_data.get(RECORD_KEY, '{}'))
    return Label(int(topic.stamp_ns[first - 1]), int(topic.stamp_ns[first]), motors,
                 tuple(float(k[first, m]) for m in motors), record.get('takeoff_ns'))


def score(estimates: Estimates, label: Label) -> FlightScore:
    """The score of ``estimates`` against ``label`` (module docstring)."""
    t = (estimates.stamps - label.first_faulty_ns) / NS_PER_S
    declared = np.asarray(estimates.decision) > 0
    begins = declared & ~np.vstack([np.zeros((1, 4), dtype=bool), declared[:-1]])
    start = (estimates.stamps[0] if label.takeoff_ns is None
             else label.takeoff_ns + HOVER_AFTER * NS_PER_S)
    hover = (estimates.stamps >= start) & (estimates.stamps <= label.last_healthy_ns)
    alarms = np.flatnonzero(np.any(begins & hover[:, None], axis=1))
    takeoff = estimates.stamps[0] if label.takeoff_ns is None else label.takeoff_ns
    first_alarm = (float(estimates.stamps[alarms[0]] - takeoff) / NS_PER_S if len(alarms)
                   else math.nan)
    motors = list(label.motors)
    after = estimates.stamps > label.last_healthy_ns
    found = np.flatnonzero(after & np.any(declared[:, motors], axis=1))
    detection = float(t[found[0]]) if len(found) else math.nan
    held = (t >= DECLARED_BY) & (t <= HELD_TO)
    window = after & (t <= HELD_TO)
    others = tuple(m + 1 for m in range(4) if m not in motors and declared[window, m].any())
    kept = bool(held.any() and declared[np.ix_(held, motors)].all())
    isolated = kept and not others
    at = int(np.searchsorted(t, DECLARED_BY))
    kind = int(estimates.decision[min(at, len(t) - 1), motors[0]])
    averaged = (t >= K_WINDOW[0]) & (t <= K_WINDOW[1])
    k_hat = float(np.mean(estimates.k_hat[averaged, motors[0]])) if averaged.any() else math.nan
    return FlightScore(len(alarms), first_alarm, detection, kept, isolated, others, kind, k_hat,
                       label.k[0], tuple(m + 1 for m in motors))
