"""How well a state estimator did in one run, from the in-process result and from a bag alike:
the error of its estimate per state (RMS and peak, from SETTLE seconds on: the prior's
transient is not the estimator's accuracy), the steps it was stale on, and when each sensor
warning was raised and for how long.
"""

from __future__ import annotations

import dataclasses
from typing import Sequence

import numpy as np

from quad_ftc_ros.bags.messages import ns_from_time
from quad_ftc_ros.core.controllers.fallback import estimate_is_stale, FallbackParams
from quad_ftc_ros.core.model import STATE_NAMES

SETTLE = 0.5       # [s] from the start, left out of the errors
# State groups as the tables show them: label, paper-order indices, unit, scale to it.
GROUPS = (('position', (0, 2, 4), 'mm', 1e3), ('velocity', (1, 3, 5), 'mm/s', 1e3),
          ('attitude', (6, 8, 10), 'mrad', 1e3), ('angle rates', (7, 9, 11), 'mrad/s', 1e3))
# The topics bag_state_estimation_metrics reads as arrays; the warnings it is given are
# DIAGNOSTICS_TOPIC's messages (bags.reader.decoded_messages).
STATE_ESTIMATION_TOPICS = ('/quad/odom', '/quad/odom_est')
DIAGNOSTICS_TOPIC = '/diagnostics'
STATUS_NAME = 'state_estimator: sensors'


@dataclasses.dataclass(frozen=True)
class StateEstimationMetrics:
    """The errors (per state, paper order, SI units) and the warnings of one run."""

    rms: np.ndarray                 # (12,)
    peak: np.ndarray                # (12,)
    stale_time: float               # [s] the controller flew its fallback
    warnings: dict[str, tuple[float, float]]    # name -> (first onset [s], time raised [s])

    def rows(self) -> list[tuple[str, str]]:
        """(label, value) pairs for a printed table."""
        rows = []
        for label, index, unit, scale in GROUPS:
            rms = ' '.join(f'{self.rms[i] * scale:.2f}' for i in index)
            peak = ' '.join(f'{self.peak[i] * scale:.2f}' for i in index)
            rows.append((f'{label} error RMS / peak [{unit}]', f'{rms} / {peak}'))
        rows.append(('stale (fallback flown)', f'{self.stale_time:.3f} s'))
        for name, (onset, span) in self.warnings.items():
            rows.append((f'warning {name}', f'from {onset:.3f} s, {span:.3f} s in all'))
        if not self.warnings:
            rows.append(('sensor warnings', 'none'))
        return rows

    def largest(self, group: str) -> tuple[float, float]:
        """(RMS, peak) of a GROUPS group (position, velocity, attitude, angle rates) on its
        worst axis, in SI units: each the largest of the group's three."""
        index = next(index for label, index, _, _ in GROUPS if label == group)
        return float(self.rms[list(index)].max()), float(self.peak[list(index)].max())

    def of(self, name: str) -> tuple[float, float]:
        """(RMS, peak) of one state by name."""
        i = STATE_NAMES.index(name)
        return float(self.rms[i]), float(self.peak[i])


def angle_wrapped(error: np.ndarray) -> np.ndarray:
    """(N, 12) state differences with the angles' wrapped into [-pi, pi) (a copy)."""
    error = np.array(error, dtype=float)
    for i in (6, 8, 10):
        error[:, i] = (error[:, i] + np.pi) % (2 * np.pi) - np.pi
    return error


def estimation_errors(t: np.ndarray, estimate: np.ndarray, truth: np.ndarray
                      ) -> tuple[np.ndarray, np.ndarray]:
    """(RMS, peak) of estimate - truth per state from SETTLE on (angles wrapped)."""
    after = angle_wrapped(estimate - truth)[t >= SETTLE]
    return np.sqrt(np.mean(after ** 2, axis=0)), np.max(np.abs(after), axis=0)


def warning_spans(t: np.ndarray, warnings: Sequence[str], period: float
                  ) -> dict[str, tuple[float, float]]:
    """Each warning's first onset and the time it was raised, from per-step '|'-joined names
    (each step counts ``period``)."""
    spans: dict[str, list[float]] = {}
    for stamp, raised in zip(t, warnings):
        for name in filter(None, str(raised).split('|')):
            span = spans.setdefault(name, [float(stamp), 0.0])
            span[1] += period
    return {name: (onset, span) for name, (onset, span) in sorted(spans.items())}


def result_state_estimation_metrics(result) -> StateEstimationMetrics | None:
    """The metrics of an in-process result (None without a state estimator)."""
    if result.state_estimate is None:
        return None
    period = result.scenario.period_ns / 1e9
    rms, peak = estimation_errors(result.t, result.state_estimate, result.state)
    return StateEstimationMetrics(rms, peak, float(result.stale.sum()) * period,
                                  warning_spans(result.t, result.sensor_warnings, period))


def bag_state_estimation_metrics(bag, period: float, messages: Sequence
                                 ) -> StateEstimationMetrics | None:
    """The metrics of a recorded run: its /quad/odom_est against /quad/odom at equal stamps,
    the warnings from the estimator's /diagnostics (deserialized ``messages``, each status
    said on a change holding until the next); None without an estimate. Times are from the
    first estimate (on the wall clock, stamps are epoch times)."""
    if '/quad/odom_est' not in bag.topics or not len(bag['/quad/odom_est']):
        return None
    estimate, truth = bag['/quad/odom_est'], bag['/quad/odom']
    common, mine, theirs = np.intersect1d(estimate.stamp_ns, truth.stamp_ns,
                                          return_indices=True)
    t = (common - common[0]) / 1e9 if len(common) else common / 1e9  # from the first (wall clock)
    rms, peak = estimation_errors(t, estimate.values['state'][mine],
                                  truth.values['state'][theirs])
    # (stamp, the warnings raised from then on), each status holding until the next
    said = sorted((ns_from_time(msg.header.stamp), '|'.join(kv.key for kv in status.values))
                  for msg in messages for status in msg.status if status.name == STATUS_NAME)
    stamps = np.array([when for when, _ in said], dtype=np.int64)
    at = np.searchsorted(stamps, common, side='right') - 1
    steps = [said[i][1] if i >= 0 else '' for i in at]
    # the controller's rule at its default max_position_std (the bag keeps no fallback flag)
    sigma = estimate.values['std'][mine][:, [0, 2, 4]].max(axis=1)
    stale = sum(estimate_is_stale(FallbackParams(), float(s)) for s in sigma)
    return StateEstimationMetrics(rms, peak, stale * period, warning_spans(t, steps, period))
