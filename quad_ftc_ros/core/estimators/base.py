"""The fault-estimator seam: what an estimator is given each step and what it returns.

An estimator maps each control step's stamp, the feedback the controller is given (each state
at its own delay, paper order) and the thrusts the controller commanded at the previous step to
k_hat_1..k_hat_4 in [0, 1] (thrust produced over thrust commanded), one standard deviation
each, and a per-rotor decision code: 0 healthy, 1 loss of effectiveness, 2 stuck (the thrust no
longer follows the command; where a loss explains the data as well, 1), with the thrust of a
rotor declared stuck. An estimator that tells no kinds returns 0 or 1 (or booleans). It is
given nothing a vehicle lacks: no fault state, no applied thrust, no true state.
It is built by a factory called as ``factory(vehicle, params, control_rate=..., delays=...)``
(``delays``: the 12 delays [s] of the feedback it is given, which it needs to know when each
component was measured); the factory carries ``Params``, a frozen dataclass with ``validate()``.
A factory whose ``batches`` is True steps a batch of vehicles as arrays: built once with delays
(12, B), updated with (12, B) feedback and (4, B) thrusts, it returns (4, B) parts (its
``batch_from``, an int, says from how many runs a batch is worth it: campaigns run smaller
groups one by one); any other is built once per vehicle of a batch.
"""

from __future__ import annotations

from typing import Any, NamedTuple, Protocol, runtime_checkable

import numpy as np

HEALTHY, LOSS, STUCK = 0, 1, 2         # the decision codes
DECISIONS = (HEALTHY, LOSS, STUCK)
KIND_NAMES = {HEALTHY: 'healthy', LOSS: 'loss of effectiveness', STUCK: 'stuck'}


class FaultEstimate(NamedTuple):
    """One step's estimate."""

    k_hat: Any          # (4,) effectiveness of each rotor, in [0, 1]
    std: Any            # (4,) one standard deviation of each
    decision: Any       # (4,) code: 0 healthy, 1 loss of effectiveness, 2 stuck
    stuck_thrust: Any = None     # (4,) [N] of the rotors declared stuck, nan elsewhere

    @property
    def faulty(self):
        """(4,) bool: the rotor is declared faulty, of either kind."""
        return np.asarray(self.decision) > HEALTHY


@runtime_checkable
class FaultEstimator(Protocol):
    """A fault estimator as the host drives it."""

    def update(self, stamp_ns: int, state: Any, last_thrusts: Any) -> FaultEstimate:
        """The estimate at ``stamp_ns`` [integer ns] from the feedback of that stamp and the
        thrusts commanded at the previous step (held since)."""

    def reset(self) -> None:
        """Forget everything (a healthy vehicle)."""
