"""Loss-of-effectiveness faults (eq. 14-16): applied thrust = diag(k1..k4) x commanded thrust."""

from __future__ import annotations

import dataclasses
from typing import Sequence

import numpy as np

from quad_ftc_ros.core.model import ROTORS
from quad_ftc_ros.core.timebase import seconds_to_ns


@dataclasses.dataclass(frozen=True)
class Fault:
    """Rotor ``rotor`` (1..4) produces ``k`` times its command for start <= t < end [s]."""

    rotor: int
    k: float
    start: float = 0.0
    end: float | None = None   # None: until the end of the run

    def active(self, stamp_ns: int) -> bool:
        """True when the fault is in force at the stamp (integer nanoseconds)."""
        if stamp_ns < seconds_to_ns(self.start):
            return False
        return self.end is None or stamp_ns < seconds_to_ns(self.end)


class FaultSchedule:
    """Delta(t) for a list of faults. Where windows on one rotor overlap, the later-listed wins."""

    def __init__(self, faults: Sequence[Fault] = ()) -> None:
        self.faults = tuple(faults)

    def effectiveness(self, stamp_ns: int) -> np.ndarray:
        """The diagonal of Delta at the stamp: k_i per rotor, 1.0 where healthy."""
        k = np.ones(ROTORS)
        for fault in self.faults:
            if fault.active(stamp_ns):
                k[fault.rotor - 1] = fault.k
        return k

    def effectiveness_table(self, stamps_ns: np.ndarray) -> np.ndarray:
        """Delta at every stamp at once: (N, 4), the rows of ``effectiveness``."""
        stamps_ns = np.asarray(stamps_ns, dtype=np.int64)
        k = np.ones((len(stamps_ns), ROTORS))
        for fault in self.faults:
            active = stamps_ns >= seconds_to_ns(fault.start)
            if fault.end is not None:
                active &= stamps_ns < seconds_to_ns(fault.end)
            k[active, fault.rotor - 1] = fault.k
        return k

    def apply(self, stamp_ns: int, commanded: np.ndarray) -> np.ndarray:
        """Thrusts the rotors produce for the commanded ones at the stamp."""
        return self.effectiveness(stamp_ns) * np.asarray(commanded, dtype=float)


class FaultBatch:
    """Delta(t) of B schedules at once, (4, B) per stamp, from their faults as arrays.

    Computed per stamp rather than tabulated: a table of a large batch would take as much
    memory as the recorded state.
    """

    def __init__(self, schedules: Sequence[FaultSchedule]) -> None:
        count = max((len(s.faults) for s in schedules), default=0)
        shape = (count, len(schedules))
        never = np.iinfo(np.int64).max
        self.rotor = np.zeros(shape, dtype=np.intp)
        self.k = np.ones(shape)
        self.start_ns = np.full(shape, never, dtype=np.int64)   # padding: never active
        self.end_ns = np.full(shape, never, dtype=np.int64)
        for b, schedule in enumerate(schedules):
            for i, fault in enumerate(schedule.faults):
                self.rotor[i, b], self.k[i, b] = fault.rotor - 1, fault.k
                self.start_ns[i, b] = seconds_to_ns(fault.start)
                if fault.end is not None:
                    self.end_ns[i, b] = seconds_to_ns(fault.end)
        self.columns = np.arange(len(schedules))

    def effectiveness(self, stamp_ns: int) -> np.ndarray:
        """(4, B): k of every rotor of every schedule at the stamp; later-listed faults win."""
        k = np.ones((ROTORS, len(self.columns)))
        for rotor, value, start, end in zip(self.rotor, self.k, self.start_ns, self.end_ns):
            active = (start <= stamp_ns) & (stamp_ns < end)
            k[rotor, self.columns] = np.where(active, value, k[rotor, self.columns])
        return k
