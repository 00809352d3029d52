"""Integer-nanosecond time, so that stamps, delays and fault windows compare exactly."""

from __future__ import annotations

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
