"""What a controller commands when its input goes stale or its law fails: the fallback policy.

On the wall clock a controller does not extrapolate old feedback. When the newest input is
older than ``stale_after`` seconds, when an estimated input says its position is less certain
than ``max_position_std`` (a state estimator dead-reckoning without its position fixes), or
the law raises or returns a non-finite value, it
commands equal thrust ``thrust`` x m g / 4 on every rotor (no torque, a slow descent; a
vehicle's own failsafe takes over from there) until usable input comes back.
"""

from __future__ import annotations

import dataclasses
import math

from quad_ftc_ros.core.params import param


@dataclasses.dataclass(frozen=True)
class FallbackParams:
    """When input counts as stale, and what to command then."""

    stale_after: float = param(0.0, 'wall clock: input older than this is stale and the '
                               'fallback is commanded; 0 = never (lockstep) [s]', low=0.0)
    thrust: float = param(0.9, 'fallback thrust per rotor, as a fraction of the hover thrust '
                          'm g / 4 [1]', low=0.0)
    max_position_std: float = param(0.2, 'an estimated state whose position 1-sigma exceeds '
                                    'this is stale and the fallback is commanded; 0 = never '
                                    '(feedback without a covariance is never stale) [m]',
                                    low=0.0)

    def validate(self) -> tuple[str, str] | None:
        """Return (key, reason) of the first invalid field, or None."""
        if not (self.stale_after >= 0.0 and math.isfinite(self.stale_after)):
            return 'stale_after', f'must be >= 0 s, got {self.stale_after!r}'
        if not self.thrust >= 0.0:
            return 'thrust', f'must be >= 0, got {self.thrust!r}'
        if not (self.max_position_std >= 0.0 and math.isfinite(self.max_position_std)):
            return 'max_position_std', f'must be >= 0 m, got {self.max_position_std!r}'
        return None


class StaleInput:
    """Tracks the newest input's arrival and says when the fallback starts and ends.

    Only a stream that has begun can stop: the watch starts at the second input. (A plant on
    the wall clock sends its first state, then waits for the loop to answer it, which may take
    seconds of discovery; that wait is not a lost stream.)
    """

    def __init__(self, params: FallbackParams) -> None:
        self.params = params
        self.last_arrival: float | None = None    # [s] monotonic
        self.arrivals = 0
        self.stale = False
        self.started = False                      # the last check began a stale period

    def arrived(self, now: float) -> bool:
        """An input arrived at ``now``; True when this ends a stale period."""
        self.last_arrival = now
        self.arrivals += 1
        ended, self.stale = self.stale, False
        return ended

    def check(self, now: float) -> bool:
        """True while the fallback should be commanded (never before the second input)."""
        was = self.stale
        self.stale = (self.params.stale_after > 0.0 and self.arrivals >= 2
                      and now - self.last_arrival > self.params.stale_after)
        self.started = self.stale and not was
        return self.stale


def estimate_is_stale(params: FallbackParams, position_std: float) -> bool:
    """Whether feedback whose position 1-sigma is ``position_std`` [m] is too uncertain to fly
    on (0: the feedback carries no covariance, never stale)."""
    return params.max_position_std > 0.0 and position_std > params.max_position_std
