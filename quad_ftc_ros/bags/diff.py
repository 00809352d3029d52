"""Compare two recordings topic by topic: counts, stamps, values; name the first divergence."""

from __future__ import annotations

import dataclasses
from typing import Sequence, TYPE_CHECKING

import numpy as np

from quad_ftc_ros.core.model import STATE_NAMES

if TYPE_CHECKING:       # for the annotations only: rosbags takes 0.1 s to import
    from quad_ftc_ros.bags.reader import TopicData

# Absolute tolerance on every compared value (m, m/s, rad, rad/s, N, N m). The loop is
# deterministic and repeats bit for bit on one machine; 1e-6 leaves room for libm and numpy
# differences between machines while a 1 % change of a mass or a gain moves values by ~1e-3.
DEFAULT_TOLERANCE = 1e-6

FIELD_NAMES = {
    'state': [f'state.{name}' for name in STATE_NAMES],
    'effort': [f'effort[rotor_{i}]' for i in range(1, 5)],
    'position': [f'position[rotor_{i}]' for i in range(1, 5)],
    'velocity': [f'velocity[rotor_{i}]' for i in range(1, 5)],
    'wrench': ['force.x', 'force.y', 'force.z', 'torque.x', 'torque.y', 'torque.z'],
    'pose': ['position.x', 'position.y', 'position.z', 'orientation.x', 'orientation.y',
             'orientation.z', 'orientation.w'],
}


@dataclasses.dataclass(frozen=True)
class Divergence:
    """Where a recording first differs from the expected one."""

    topic: str
    field: str
    stamp_ns: int | None
    expected: str
    got: str

    def __str__(self) -> str:
        at = f' at stamp {self.stamp_ns / 1e9:.3f} s' if self.stamp_ns is not None else ''
        return f'{self.topic} {self.field}{at}: expected {self.expected}, got {self.got}'


@dataclasses.dataclass(frozen=True)
class TopicReport:
    """Comparison of one topic: the largest difference and the first divergence, if any."""

    topic: str
    max_abs_diff: float
    divergence: Divergence | None


def compare_topic(topic: str, expected: TopicData | None, got: TopicData | None,
                  tolerance: float = DEFAULT_TOLERANCE) -> TopicReport:
    """Compare one topic of two recordings."""
    if expected is None or got is None:
        missing = 'absent' if got is None else 'present'
        return TopicReport(topic, np.inf, Divergence(
            topic, 'topic', None, 'present' if expected is not None else 'absent', missing))
    if len(expected) != len(got):
        return TopicReport(topic, np.inf, Divergence(topic, 'message count', None,
                                                     str(len(expected)), str(len(got))))
    stamps_differ = np.nonzero(expected.stamp_ns != got.stamp_ns)[0]
    if len(stamps_differ):
        i = stamps_differ[0]
        return TopicReport(topic, np.inf, Divergence(
            topic, 'header.stamp', int(expected.stamp_ns[i]),
            f'{expected.stamp_ns[i]} ns', f'{got.stamp_ns[i]} ns'))
    worst = 0.0
    first: tuple[int, int, str, float, float] | None = None
    for key, values in expected.values.items():
        other = got.values.get(key)
        if other is None or other.shape != values.shape:
            return TopicReport(topic, np.inf, Divergence(
                topic, key, None, f'shape {values.shape}',
                'missing' if other is None else f'shape {other.shape}'))
        if values.size == 0:
            continue
        diff = _differences(values, other).reshape(len(values), -1)
        worst = max(worst, float(diff.max()))
        rows = np.nonzero(diff.max(axis=1) > tolerance)[0]
        if len(rows) and (first is None or rows[0] < first[0]):
            row = int(rows[0])
            column = int(np.argmax(diff[row] > tolerance))
            names = FIELD_NAMES.get(key, [f'{key}[{j}]' for j in range(diff.shape[1])])
            want = float(values.reshape(len(values), -1)[row, column])
            have = float(other.reshape(len(other), -1)[row, column])
            first = (row, column, names[column], want, have)
    if first is None:
        return TopicReport(topic, worst, None)
    row, _, field, want, have = first
    return TopicReport(topic, worst, Divergence(topic, field, int(expected.stamp_ns[row]),
                                                f'{want:.9g}', f'{have:.9g}'))


def _differences(expected: np.ndarray, got: np.ndarray) -> np.ndarray:
    """|expected - got|, 0 where both are nan (a stuck thrust's "not stuck"), inf where one is."""
    with np.errstate(invalid='ignore'):
        diff = np.abs(expected - got)
    one_nan = np.isnan(expected) != np.isnan(got)
    return np.where(one_nan, np.inf, np.where(np.isnan(diff), 0.0, diff))


def first_divergence(reports: Sequence[TopicReport]) -> Divergence | None:
    """The earliest divergence by stamp; between equal stamps, the first topic listed."""
    found = [r.divergence for r in reports if r.divergence is not None]
    if not found:
        return None
    order = {r.topic: i for i, r in enumerate(reports)}
    return min(found, key=lambda d: (-1 if d.stamp_ns is None else d.stamp_ns, order[d.topic]))


def diff_recordings(expected: dict[str, TopicData], got: dict[str, TopicData],
                       topics: Sequence[str],
                       tolerance: float = DEFAULT_TOLERANCE) -> list[TopicReport]:
    """Compare ``topics`` (in pipeline order) of two recordings."""
    return [compare_topic(t, expected.get(t), got.get(t), tolerance) for t in topics]
