"""Divided state feedback (eq. 19, Table I): every state component reaches the controller late.

Component i released at time t is the latest sample whose stamp is <= t - tau_i; before any
such sample exists, the first sample. Stamps are integer nanoseconds, so lockstep delays that
are whole control periods are exact, and the same class serves wall-clock time.
"""

from __future__ import annotations

from collections import deque
from typing import Mapping

import numpy as np

from quad_ftc_ros.core.model import STATE_NAMES, STATE_SIZE
from quad_ftc_ros.core.timebase import seconds_to_ns

# Table I, "optimal delays" [s].
TABLE_I = {
    'x': 0.25, 'vx': 0.01, 'y': 0.35, 'vy': 0.01, 'z': 0.1, 'vz': 0.01,
    'roll': 0.045, 'roll_rate': 0.0, 'pitch': 0.045, 'pitch_rate': 0.0,
    'yaw': 0.005, 'yaw_rate': 0.0,
}
NO_DELAY = {name: 0.0 for name in STATE_NAMES}
NAMED_DELAYS = {'none': NO_DELAY, 'table1': TABLE_I}     # what a scenario's delays may name


def delay_vector(delays: Mapping[str, float]) -> np.ndarray:
    """Delays in the paper's state order [s]; names missing from ``delays`` get 0."""
    return np.array([float(delays.get(name, 0.0)) for name in STATE_NAMES])


class StateDelayLine:
    """Twelve independent delays on a stream of stamped state vectors."""

    def __init__(self, delays_s: np.ndarray) -> None:
        self.set_delays(delays_s)
        self._stamps: deque[int] = deque()
        self._states: deque[np.ndarray] = deque()
        self._first: np.ndarray | None = None

    def set_delays(self, delays_s: np.ndarray) -> None:
        """Change the delays [s]; a longer delay than before reaches back only as far as the
        samples still kept (the first sample when none is)."""
        delays_s = np.asarray(delays_s, dtype=float)
        if delays_s.shape != (STATE_SIZE,):
            raise ValueError(f'expected {STATE_SIZE} delays, got shape {delays_s.shape}')
        if np.any(delays_s < 0.0) or not np.all(np.isfinite(delays_s)):
            raise ValueError('delays must be finite and >= 0')
        self.delays_s = delays_s.copy()
        self.delays_ns = np.array([seconds_to_ns(d) for d in delays_s], dtype=np.int64)
        self._max_delay_ns = int(self.delays_ns.max())

    @property
    def newest_stamp(self) -> int | None:
        """Stamp of the last sample pushed [ns], None before the first."""
        return self._stamps[-1] if self._stamps else None

    def push(self, stamp_ns: int, state: np.ndarray) -> None:
        """Add a sample; stamps must not go backwards."""
        if self._stamps and stamp_ns < self._stamps[-1]:
            raise ValueError(f'stamp {stamp_ns} ns is older than the last sample '
                             f'{self._stamps[-1]} ns')
        state = np.array(state, dtype=float)
        if self._first is None:
            self._first = state
        self._stamps.append(int(stamp_ns))
        self._states.append(state)
        # Keep only what a later release can still need: the newest sample at or before
        # stamp - max_delay, and everything after it.
        horizon = stamp_ns - self._max_delay_ns
        while len(self._stamps) > 1 and self._stamps[1] <= horizon:
            self._stamps.popleft()
            self._states.popleft()

    def release(self, stamp_ns: int) -> np.ndarray:
        """The delayed state at ``stamp_ns``: component i from the sample at t - tau_i."""
        if self._first is None:
            raise ValueError('no sample pushed yet')
        stamps = np.fromiter(self._stamps, dtype=np.int64, count=len(self._stamps))
        wanted = stamp_ns - self.delays_ns
        index = np.searchsorted(stamps, wanted, side='right') - 1
        out = np.empty(STATE_SIZE)
        for component, row in enumerate(index):
            source = self._states[row] if row >= 0 else self._first
            out[component] = source[component]
        return out


class LockstepDelays:
    """The same delays on a lockstep stream: one sample per control period, stamps k x period.

    Then "the latest sample at or before t_k - tau_i" is sample max(0, k - ceil(tau_i / T)),
    so a window of the last max-lag samples and one gather per step replace the search. Works
    on one vehicle (delays and states (12,)) and on a batch (delays and states (12, B)).
    """

    def __init__(self, delays_s: np.ndarray, period_ns: int) -> None:
        delays_s = np.asarray(delays_s, dtype=float)
        delays_ns = np.vectorize(seconds_to_ns, otypes=[np.int64])(delays_s)
        self.lags = -(-delays_ns // int(period_ns))            # ceil, in whole steps
        self._keep = int(self.lags.max())
        # Samples in rows of a flat window; once full, its last `keep` rows move to the front.
        self._window = np.empty((self._keep + 256, delays_s.size))
        width = delays_s.size
        offsets = np.arange(width).reshape(delays_s.shape)
        self._lagged = offsets - self.lags * width               # flat index of row 0, lagged
        self._offsets = offsets
        self._row = 0                                            # row of the next sample

    def push_release(self, state: np.ndarray) -> np.ndarray:
        """Add the sample of the next step and return the delayed state of that step."""
        if self._row == len(self._window):
            self._window[:self._keep] = self._window[self._row - self._keep:self._row]
            self._row = self._keep
        self._window[self._row] = state.reshape(-1)
        width = self._window.shape[1]
        if self._row >= self._keep:
            index = self._lagged + self._row * width
        else:              # the first max-lag steps: what is older than the first sample is it
            index = np.maximum(self._row - self.lags, 0) * width + self._offsets
        self._row += 1
        return self._window.take(index)
