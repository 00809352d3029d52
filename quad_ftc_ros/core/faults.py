"""Rotor faults, time-scheduled per rotor: what each rotor produces for what it is commanded.

Kinds (docs/SCENARIOS.md): ``loe`` k x command (eq. 14-16); ``ramp`` effectiveness falling
linearly from 1 at start to k at start + ramp, then k; ``intermittent`` k while
(t - start) mod period < duty x period, else 1; ``stuck`` a fixed thrust whatever is commanded.
A fault acts for start <= t < end and is evaluated at each step's stamp, held over the step.

The fault state is (k, stuck): k the effectiveness of the command per rotor (0 for a stuck
rotor), stuck its thrust [N] (nan where not stuck). One function evaluates it, for one schedule
at one stamp, at many stamps (the in-process table) or for a batch of schedules, so the fault
injector node, the in-process loop and the batch core cannot differ.
"""

from __future__ import annotations

import dataclasses
from typing import Any, NamedTuple, Sequence

import numpy as np

from quad_ftc_ros.core.model import ROTORS
from quad_ftc_ros.core.timebase import seconds_to_ns

KINDS = ('loe', 'stuck', 'ramp', 'intermittent')
# The keys of each kind in scenario syntax, beyond rotor, kind, start and end.
KIND_KEYS = {'loe': ('k',), 'stuck': ('thrust',), 'ramp': ('k', 'ramp'),
             'intermittent': ('k', 'period', 'duty')}
_KIND_CODE = {kind: code for code, kind in enumerate(KINDS)}
_NEVER = np.iinfo(np.int64).max


@dataclasses.dataclass(frozen=True)
class Fault:
    """One window of one rotor (1..4): ``kind`` and its parameters (times in s, thrust in N)."""

    rotor: int
    k: float = 1.0
    start: float = 0.0
    end: float | None = None     # None: until the end of the run
    kind: str = 'loe'
    thrust: float | None = None  # stuck
    ramp: float | None = None    # ramp: seconds from 1 to k
    period: float | None = None  # intermittent
    duty: float | None = None    # intermittent: fraction of each period at k, in (0, 1]

    def record(self) -> dict[str, Any]:
        """In scenario syntax, with only the keys of its kind (an loe fault as before v2)."""
        out = {'rotor': self.rotor, **{key: getattr(self, key) for key in KIND_KEYS[self.kind]},
               'start': self.start, 'end': self.end}
        return out if self.kind == 'loe' else {**out, 'kind': self.kind}


class FaultState(NamedTuple):
    """What the rotors do at one stamp: k (4, ...) and stuck thrusts (4, ...) or None."""

    k: np.ndarray
    stuck: np.ndarray | None    # nan where not stuck; None when no rotor of any schedule is

    def apply(self, commanded):
        """Thrusts the rotors produce for the commanded ones [N]."""
        produced = self.k * commanded
        if self.stuck is None:
            return produced
        return np.where(np.isnan(self.stuck), produced, self.stuck)


class _FaultArrays:
    """The faults of B schedules as (F, B) arrays, padded with faults that never act."""

    def __init__(self, schedules: Sequence[Sequence[Fault]]) -> None:
        count = max((len(faults) for faults in schedules), default=0)
        shape = (count, len(schedules))
        self.rotor = np.zeros(shape, dtype=np.intp)
        self.kind = np.zeros(shape, dtype=np.intp)
        self.k = np.ones(shape)
        self.thrust = np.full(shape, np.nan)
        self.start = np.full(shape, _NEVER, dtype=np.int64)
        self.end = np.full(shape, _NEVER, dtype=np.int64)
        self.ramp = np.ones(shape)                              # [ns], as float
        self.period = np.ones(shape, dtype=np.int64)            # [ns]
        self.on = np.ones(shape, dtype=np.int64)                # [ns] of each period at k
        for b, faults in enumerate(schedules):
            for i, f in enumerate(faults):
                self.rotor[i, b], self.kind[i, b] = f.rotor - 1, _KIND_CODE[f.kind]
                self.k[i, b] = 0.0 if f.kind == 'stuck' else f.k
                self.start[i, b] = seconds_to_ns(f.start)
                if f.end is not None:
                    self.end[i, b] = seconds_to_ns(f.end)
                if f.kind == 'stuck':
                    self.thrust[i, b] = f.thrust
                elif f.kind == 'ramp':
                    self.ramp[i, b] = float(seconds_to_ns(f.ramp))
                elif f.kind == 'intermittent':
                    self.period[i, b] = seconds_to_ns(f.period)
                    self.on[i, b] = round(f.duty * self.period[i, b])
        self.any_stuck = bool(np.any(self.kind == _KIND_CODE['stuck']))
        self.kinds = {KINDS[code] for code in np.unique(self.kind[self.start != _NEVER])}

    def state(self, stamp_ns) -> FaultState:
        """The fault state at ``stamp_ns``: an int64 (-> (4, B)) or an array that broadcasts
        against (B,) (-> (4, *broadcast))."""
        shape = np.broadcast_shapes(np.shape(stamp_ns), self.k.shape[1:])
        k = np.ones((ROTORS,) + shape)
        stuck = np.full((ROTORS,) + shape, np.nan) if self.any_stuck else None
        for i in range(self.k.shape[0]):
            kind, value, start = self.kind[i], self.k[i], self.start[i]
            elapsed = stamp_ns - start
            active = (stamp_ns >= start) & (stamp_ns < self.end[i])
            if 'ramp' in self.kinds:
                fraction = np.minimum(np.maximum(elapsed, 0) / self.ramp[i], 1.0)
                value = np.where(kind == _KIND_CODE['ramp'], 1.0 + (value - 1.0) * fraction,
                                 value)
            if 'intermittent' in self.kinds:
                off = np.maximum(elapsed, 0) % self.period[i] >= self.on[i]
                value = np.where((kind == _KIND_CODE['intermittent']) & off, 1.0, value)
            for rotor in range(ROTORS):
                here = active & (self.rotor[i] == rotor)
                k[rotor] = np.where(here, value, k[rotor])
                if stuck is not None:
                    stuck[rotor] = np.where(here & (kind == _KIND_CODE['stuck']),
                                            self.thrust[i], stuck[rotor])
        return FaultState(k, stuck)


class FaultSchedule:
    """The fault state of one vehicle over time. Windows on one rotor may not overlap
    (the scenario refuses it); where they would, the later-listed wins."""

    def __init__(self, faults: Sequence[Fault] = ()) -> None:
        self.faults = tuple(faults)
        self._arrays = _FaultArrays([self.faults])

    @property
    def has_stuck(self) -> bool:
        """True when some rotor is stuck at some time."""
        return self._arrays.any_stuck

    def state(self, stamp_ns: int) -> FaultState:
        """The fault state at the stamp: k (4,), stuck (4,) or None."""
        k, stuck = self._arrays.state(np.int64(stamp_ns))
        return FaultState(k[:, 0], None if stuck is None else stuck[:, 0])

    def effectiveness(self, stamp_ns: int) -> np.ndarray:
        """k_i per rotor at the stamp, 1.0 where healthy."""
        return self.state(stamp_ns).k

    def table(self, stamps_ns: np.ndarray) -> FaultState:
        """The fault state at every stamp at once: k (N, 4), stuck (N, 4) or None."""
        k, stuck = self._arrays.state(np.asarray(stamps_ns, dtype=np.int64)[None, :])
        return FaultState(k[:, 0].T.copy(), None if stuck is None else stuck[:, 0].T.copy())

    def effectiveness_table(self, stamps_ns: np.ndarray) -> np.ndarray:
        """Delta at every stamp: (N, 4), the rows of ``effectiveness``."""
        return self.table(stamps_ns).k

    def apply(self, stamp_ns: int, commanded: np.ndarray) -> np.ndarray:
        """Thrusts the rotors produce for the commanded ones at the stamp."""
        return self.state(stamp_ns).apply(np.asarray(commanded, dtype=float))


class FaultBatch:
    """The fault states of B schedules at once, (4, B) per stamp.

    Computed per stamp rather than tabulated: a table of a large batch would take as much
    memory as the recorded state.
    """

    def __init__(self, schedules: Sequence[FaultSchedule]) -> None:
        self._arrays = _FaultArrays([s.faults for s in schedules])

    @property
    def has_stuck(self) -> bool:
        """True when some rotor of some schedule is stuck at some time."""
        return self._arrays.any_stuck

    def state(self, stamp_ns: int) -> FaultState:
        """k (4, B) and stuck (4, B) or None at the stamp."""
        return self._arrays.state(np.int64(stamp_ns))

    def effectiveness(self, stamp_ns: int) -> np.ndarray:
        """(4, B): k of every rotor of every schedule at the stamp."""
        return self.state(stamp_ns).k
