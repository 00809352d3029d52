"""How well a fault estimator did in one run: detection and convergence times, isolation, false
alarms, the error of k_hat and its consistency, from the in-process result and from a bag alike.

For the run's first fault (rotor i from its ``start``, effectiveness k at the end of its ramp;
its onset is its start, a ramp's the moment its loss reaches RAMP_ONSET_LOSS):
- detection time: from the onset to the first step from which rotor i stays declared to the end
  of the fault (or of the run); inf when it never does (0 when declared before a ramp's onset);
- kind time: from the onset to the first step at which rotor i is declared with the fault's
  kind (the code fault_code gives; inf when it never is);
- convergence time: from the onset to the first step from which k_hat_i stays below
  1 - (1 - k) / 2; inf when it never does;
- isolation: rotor i is declared and no other rotor that is healthy then; all isolated: every
  faulty rotor of the run (two failing at once) declared during its fault, and no healthy one;
- misclassification: rotor i's decision at the end of its declaration within the fault is not
  the fault's kind (1 loss for loe, ramp and intermittent; 2 stuck for a stuck thrust, or 1
  when it is stuck at 0 N: a total loss); nan when rotor i is never declared during the fault;
- false alarm: a declaration that begins while its rotor is healthy (its Delta is 1), anywhere
  in the run (one begun while the rotor is faulty and held after the fault ended is not one);
  false alarm time: when the first began [s from the run's start], inf without one;
- late release: the longest a declaration begun during a fault was held after the rotor was
  healthy again [s] (0 when none was);
- parts, parts ok (an intermittent fault): its faulty and healthy parts (the healthy one after
  it included) at least PART_WINDOW long, and of them those in which rotor i was declared
  within PART_WINDOW of a faulty part's start, or released within PART_WINDOW of a healthy
  part's start (nan for the other kinds);
- k_hat error: RMS of k_hat - Delta over the last FINAL_WINDOW seconds, every rotor;
- NEES: mean of ((k_hat - Delta) / std)^2 over the steps and rotors whose estimate states an
  uncertainty (std > 0; an estimate of exactly 1 with no uncertainty, mm's healthy rotor, says
  nothing to weigh) and is an effectiveness (not declared stuck: a stuck rotor's k_hat is its
  thrust over its command); 1 when consistent, nan (printed "-") when no step has one.
A run without a fault has only the false alarms, the error and the NEES (the others are nan).

The decision threshold's trade-off (threshold_sweep): the test statistic is the loss 1 - k_hat
held over the estimator's dwell (the least loss of its last ``dwell`` seconds: the EKF's test
with ``confidence`` 0, its default). A threshold h raises a false alarm in a run if the held
loss of a rotor ever exceeds h while that rotor is healthy (the run's ``alarm_level`` is the
largest such loss), and declares the faulty rotor at the first step after the onset at which
its held loss exceeds h; so one run, recorded once, gives both at every threshold.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Sequence

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

from quad_ftc_ros.core.estimators.base import STUCK

FINAL_WINDOW = 2.0       # [s] of the k_hat error
RAMP_ONSET_LOSS = 0.1    # a ramp's onset: its loss 1 - Delta reaches this
PART_WINDOW = 0.3        # [s] an intermittent part's declaration or release is timely within
# The signals of a result that result_fdi_metrics and result_threshold_sweep read.
FDI_SIGNALS = ('fault_k', 'fault_estimate', 'fault_std', 'fault_decision')
# The thresholds on the held loss at which threshold_sweep gives a first declaration.
THRESHOLDS = tuple(round(0.02 * i, 2) for i in range(2, 16))        # 0.04 .. 0.30


@dataclasses.dataclass(frozen=True)
class FdiMetrics:
    """The figures of one run's fault estimation (module docstring); times in s."""

    detection_time: float
    convergence_time: float
    isolated: float          # 1.0 yes, 0.0 no, nan without a fault
    false_alarm: bool
    k_error: float
    nees: float
    late_release: float = 0.0        # [s]
    misclassified: float = math.nan  # 1.0 the wrong kind, 0.0 the right one, nan undecided
    kind_time: float = math.nan      # [s] inf: never declared with its kind
    isolated_all: float = math.nan   # 1.0 every faulty rotor and no healthy one declared
    false_alarm_time: float = math.inf   # [s] the first false alarm's start
    parts: float = math.nan          # an intermittent fault's parts judged ...
    parts_ok: float = math.nan       # ... and those declared or released in time

    def rows(self) -> list[tuple[str, str]]:
        """(label, value) pairs for a printed table."""
        def ms(value: float) -> str:
            return f'{value * 1e3:.0f} ms' if math.isfinite(value) else str(value)
        isolated = ('-' if math.isnan(self.isolated) else 'yes' if self.isolated else 'no')
        return [('detection time', ms(self.detection_time)),
                ('convergence time', ms(self.convergence_time)),
                ('isolation', isolated),
                ('kind', '-' if math.isnan(self.misclassified) else
                 'wrong' if self.misclassified else 'right'),
                ('kind time', ms(self.kind_time)),
                ('false alarm', f'yes, from {self.false_alarm_time:.3f} s'
                 if self.false_alarm else 'no'),
                *([] if math.isnan(self.parts) else [
                    ('intermittent parts in time', f'{self.parts_ok:.0f} of {self.parts:.0f}')]),
                ('late release', ms(self.late_release)),
                (f'k_hat error, last {FINAL_WINDOW:g} s (RMS)', f'{self.k_error:.4f}'),
                ('NEES of k_hat', '-' if math.isnan(self.nees) else f'{self.nees:.2f}')]


def _stays_from(flags: np.ndarray) -> int | None:
    """The first index from which ``flags`` is true to its end, None if its last is false."""
    if len(flags) == 0 or not flags[-1]:
        return None
    false = np.nonzero(~flags)[0]
    return 0 if len(false) == 0 else int(false[-1]) + 1


def _first_fault(t: np.ndarray, faults: Sequence):
    """(the run's first fault, the steps it acts over as a mask of ``t``); (None, None)
    without a fault."""
    first = min(faults, key=lambda f: f.start, default=None)
    if first is None:
        return None, None
    return first, _acting(t, first)


def _acting(t: np.ndarray, fault) -> np.ndarray:
    """The steps of ``t`` a fault acts over, as a mask."""
    return (t >= fault.start) & (t < (math.inf if fault.end is None else fault.end))


def declarations(declared: np.ndarray) -> list[tuple[int, int, int]]:
    """Each declaration of a run as (rotor, first step, end step exclusive), from the N x 4
    ``declared`` flags."""
    out = []
    for rotor in range(declared.shape[1]):
        flags = np.concatenate([[False], declared[:, rotor], [False]]).astype(np.int8)
        edges = np.diff(flags)
        out += [(rotor, int(a), int(b)) for a, b in
                zip(np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0])]
    return out


def fault_code(fault) -> int:
    """The decision a fault should get: 2 stuck, 1 a loss (a rotor stuck at 0 N is one)."""
    return 2 if fault.kind == 'stuck' and fault.thrust > 0.0 else 1


def fdi_metrics(t: np.ndarray, faults: Sequence, truth: np.ndarray, k_hat: np.ndarray,
                std: np.ndarray, decision: np.ndarray) -> FdiMetrics:
    """The figures from the arrays of a run: ``truth`` the Delta that acted (N x 4),
    ``k_hat``, ``std``, ``decision`` (N x 4: 0 healthy, 1 loss, 2 stuck) the estimator's;
    ``faults`` the scenario's."""
    decision = np.asarray(decision)
    declared = decision > 0.5
    healthy = np.asarray(truth) >= 1.0
    false_alarm, late_release, false_alarm_time = False, 0.0, math.inf
    period = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    for rotor, begin, end in declarations(declared):
        if healthy[begin, rotor]:
            false_alarm = True
            false_alarm_time = min(false_alarm_time, float(t[begin]))
        else:
            late_release = max(late_release, period * float(np.sum(healthy[begin:end, rotor])))
    window = t >= t[-1] - FINAL_WINDOW + 1e-9
    k_error = float(np.sqrt(np.mean((k_hat[window] - truth[window]) ** 2)))
    weighed = (np.asarray(std) > 0.0) & (decision != STUCK)
    nees = (float(np.mean(((k_hat - truth)[weighed] / np.asarray(std)[weighed]) ** 2))
            if weighed.any() else math.nan)
    first, during = _first_fault(t, faults)
    if first is None:
        return FdiMetrics(math.nan, math.nan, math.nan, false_alarm, k_error, nees,
                          late_release, false_alarm_time=false_alarm_time)
    rotor = first.rotor - 1
    onset = int(np.argmax(during)) if during.any() else len(t)
    stop = int(np.nonzero(during)[0][-1]) + 1 if during.any() else len(t)
    zero = onset_time(first)

    def stays(flags: np.ndarray) -> float:
        since = _stays_from(flags)
        return math.inf if since is None else max(float(t[onset + since]) - zero, 0.0)

    detection = stays(declared[onset:stop, rotor])
    right = np.flatnonzero(decision[onset:stop, rotor] == fault_code(first))
    kind_time = (math.inf if len(right) == 0 else
                 max(float(t[onset + right[0]]) - zero, 0.0))
    k = 0.0 if first.kind == 'stuck' else first.k
    converged = _stays_from(k_hat[onset:stop, rotor] < 1.0 - (1.0 - k) / 2.0)
    convergence = math.inf if converged is None else float(t[onset + converged] - first.start)
    others = [i for i in range(4) if i != rotor]
    isolated = float(bool(np.any(declared[onset:stop, rotor])) and not np.any(
        declared[onset:stop][:, others] & healthy[onset:stop][:, others]))
    codes = decision[onset:stop, rotor][declared[onset:stop, rotor]]
    misclassified = (math.nan if len(codes) == 0 else
                     float(int(round(float(codes[-1]))) != fault_code(first)))
    parts, parts_ok = (intermittent_parts(t, declared[:, rotor], healthy[:, rotor], onset)
                       if first.kind == 'intermittent' else (math.nan, math.nan))
    return FdiMetrics(detection, convergence, isolated, false_alarm, k_error, nees,
                      late_release, misclassified, kind_time,
                      _all_isolated(t, faults, declared, healthy), false_alarm_time,
                      parts, parts_ok)


def onset_time(fault) -> float:
    """When a fault is judged from [s]: its start; a ramp's, when its loss reaches
    RAMP_ONSET_LOSS (its start when it never does, a loss smaller than that)."""
    if fault.kind != 'ramp' or fault.k >= 1.0 - RAMP_ONSET_LOSS:
        return fault.start
    return fault.start + fault.ramp * RAMP_ONSET_LOSS / (1.0 - fault.k)


def _all_isolated(t: np.ndarray, faults: Sequence, declared: np.ndarray,
                  healthy: np.ndarray) -> float:
    """1.0 when every faulty rotor was declared during its fault and no rotor of no fault
    while any fault acted."""
    acting = np.zeros(len(t), dtype=bool)
    for fault in faults:
        during = _acting(t, fault)
        if not np.any(declared[during, fault.rotor - 1]):
            return 0.0
        acting |= during
    others = [i for i in range(4) if i not in {f.rotor - 1 for f in faults}]
    return float(not np.any(declared[acting][:, others] & healthy[acting][:, others]))


def intermittent_parts(t: np.ndarray, declared: np.ndarray, healthy: np.ndarray,
                       onset: int) -> tuple[float, float]:
    """(parts judged, parts in time) of an intermittent fault on one rotor from ``onset``
    (module docstring): the parts are the runs of its truth, healthy or not, from the onset
    to the run's end."""
    flags = healthy[onset:].astype(np.int8)
    edges = np.flatnonzero(np.diff(flags)) + 1
    starts, ends = np.r_[0, edges] + onset, np.r_[edges, len(flags)] + onset
    judged = ok = 0
    for begin, end in zip(starts, ends):
        if t[end - 1] - t[begin] < PART_WINDOW - 1e-9:
            continue                # too short to be judged (the run ended in it)
        judged += 1
        within = t[begin:end] <= t[begin] + PART_WINDOW + 1e-9
        seen = declared[begin:end][within]
        ok += bool(np.any(~seen) if healthy[begin] else np.any(seen))
    return float(judged), float(ok)


def held_loss(k_hat: np.ndarray, dwell_steps: int) -> np.ndarray:
    """1 - k_hat held over ``dwell_steps`` steps: at each step the least loss of the steps up
    to it (fewer at the start), N x 4."""
    loss = 1.0 - np.asarray(k_hat, dtype=float)
    padded = np.concatenate([np.repeat(loss[:1], dwell_steps - 1, axis=0), loss])
    return sliding_window_view(padded, dwell_steps, axis=0).min(axis=-1)


@dataclasses.dataclass(frozen=True)
class ThresholdSweep:
    """One run at every threshold of THRESHOLDS (module docstring)."""

    alarm_level: float                   # a threshold below this raises a false alarm
    detection_at: tuple[float, ...]      # [s] from the onset to the first declaration at each
                                         # threshold (inf: never; nan: no fault)


def threshold_sweep(t: np.ndarray, faults: Sequence, truth: np.ndarray, k_hat: np.ndarray,
                    dwell_steps: int) -> ThresholdSweep:
    """The run's alarm level and first declarations (module docstring)."""
    held = held_loss(k_hat, dwell_steps)
    healthy = np.asarray(truth) >= 1.0
    alarm_level = float(held[healthy].max()) if healthy.any() else -math.inf
    first, during = _first_fault(t, faults)
    if first is None:
        return ThresholdSweep(alarm_level, tuple(math.nan for _ in THRESHOLDS))
    faulty = held[during, first.rotor - 1]
    times = t[during] - first.start
    detection = []
    for threshold in THRESHOLDS:
        over = np.nonzero(faulty > threshold)[0]
        detection.append(float(times[over[0]]) if len(over) else math.inf)
    return ThresholdSweep(alarm_level, tuple(detection))


def result_threshold_sweep(result) -> ThresholdSweep | None:
    """The sweep of an in-process ``Result`` whose run had a fault estimator, else None; the
    dwell is the estimator's ``dwell`` parameter if it has one (else one step)."""
    if result.fault_estimate is None:
        return None
    dwell = getattr(result.scenario.estimator.params, 'dwell', 0.0)
    steps = max(1, int(round(dwell * result.scenario.control_rate)))
    return threshold_sweep(result.t, result.scenario.faults, result.fault_k,
                           result.fault_estimate, steps)


def result_fdi_metrics(result) -> FdiMetrics | None:
    """The figures of an in-process ``Result`` whose run had a fault estimator, else None."""
    if result.fault_estimate is None:
        return None
    return fdi_metrics(result.t, result.scenario.faults, result.fault_k, result.fault_estimate,
                       result.fault_std, result.fault_decision)


ESTIMATE_TOPIC = '/quad/fault_estimate'
TRUTH_TOPIC = '/quad/fault_state'
FDI_TOPICS = (ESTIMATE_TOPIC, TRUTH_TOPIC)      # what bag_fdi_metrics reads


def bag_fdi_metrics(bag, faults: Sequence) -> FdiMetrics | None:
    """The figures of a recorded run whose graph had a fault estimator, else None: its
    estimates from /quad/fault_estimate, the truth from /quad/fault_state (the injector's,
    which the estimator never read); ``faults`` the run's scenario's. Each estimate is judged
    on the truth stamped at or, the nearest, before it (on the wall clock the controller's
    fallback adds commands between the steps, and the injector a fault state for each)."""
    if (ESTIMATE_TOPIC not in bag.topics or TRUTH_TOPIC not in bag.topics
            or not len(bag[ESTIMATE_TOPIC])):       # an oracle's graph estimates nothing
        return None
    estimate, truth = bag[ESTIMATE_TOPIC], bag[TRUTH_TOPIC]
    order = np.argsort(truth.stamp_ns, kind='stable')
    at = np.searchsorted(truth.stamp_ns[order], estimate.stamp_ns, side='right') - 1
    k_true = truth.values['position'][order][np.maximum(at, 0)]
    t = (estimate.stamp_ns - estimate.stamp_ns[0]) / 1e9
    return fdi_metrics(t, faults, k_true, estimate.values['position'],
                       estimate.values['effort'], estimate.values['velocity'])
