"""Integer-nanosecond time, so that stamps, delays and fault windows compare exactly."""

from __future__ import annotations

import math

NS_PER_S = 1_000_000_000


def seconds_to_ns(seconds: float) -> int:
    """Nearest whole nanosecond of a time in seconds."""
    return int(round(seconds * NS_PER_S))


def ns_to_seconds(stamp_ns: int) -> float:
    """Seconds of an integer-nanosecond time."""
    return stamp_ns / NS_PER_S


def period_ns(rate_hz: float) -> int:
    """Control period of a rate [Hz] in nanoseconds."""
    return seconds_to_ns(1.0 / rate_hz)


def windows_overlap(a_start: float, a_end: float | None, b_start: float,
                    b_end: float | None) -> bool:
    """Whether two time windows [start, end) overlap; an end of None is open."""
    a_end = math.inf if a_end is None else a_end
    b_end = math.inf if b_end is None else b_end
    return a_start < b_end and b_start < a_end
