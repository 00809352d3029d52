"""aftsmc: active FT-SMC. The FT-SMC law, told of the fault after a detection delay, allocates
the thrust with the reported effectiveness instead of letting its integrals absorb the fault.

At stamp t it is given Delta(t - detection_delay), the effectiveness that acted then (in the
graph: /quad/fault_state of that stamp; in process: the same schedule). Its estimate k_hat is
that, floored at ``min_effectiveness`` (a lost rotor is not inverted), and the mixer allocates
the thrust each rotor will produce through A diag(k_hat) within [0, F_max] (core.mixer). The
switch is bumpless: when the estimate changes, the integrals of every channel are set back to
the values they had right after the step at which the new effectiveness began to act, so what
they absorbed of the fault since then is not compensated twice.

Flown on a fault estimator instead (``inputs.decided`` set), it is given k_hat for the rotors
declared faulty and 1 for the others, and the estimated thrust of a rotor declared stuck, every
step: the integrals are carried over at each change
of a decision and never reset while k_hat moves (an estimate has no onset to go back to).
"""

from __future__ import annotations

from collections import deque
import dataclasses
import functools

from quad_ftc_ros.core.controllers.base import LawInputs, LawOutput
from quad_ftc_ros.core.controllers.ftsmc import FtSmc, FtSmcParams
from quad_ftc_ros.core.params import param
from quad_ftc_ros.core.reference import Reference
from quad_ftc_ros.core.timebase import seconds_to_ns
from quad_ftc_ros.core.vehicle import VehicleParams
from quad_ftc_ros.core.xp import SCALAR


@dataclasses.dataclass(frozen=True)
class ActiveFtSmcParams(FtSmcParams):
    """The FT-SMC's gains plus what the active law adds. Defaults: ftsmc.yaml, then
    aftsmc.yaml."""

    detection_delay: float = param(0.005, 'the fault state is known this late, at least one '
                                   'control period [s]', low=0.0)
    min_effectiveness: float = param(0.1, 'floor of the effectiveness estimate k_hat [1]',
                                     low=0.0, high=1.0)

    def validate(self) -> tuple[str, str] | None:
        """Return (key, reason) of the first invalid field, or None."""
        if not self.detection_delay > 0.0:
            return 'detection_delay', f'must be > 0 s, got {self.detection_delay!r}'
        if not 0.0 < self.min_effectiveness <= 1.0:
            return 'min_effectiveness', f'must be within (0, 1], got {self.min_effectiveness!r}'
        return super().validate()


class ActiveFtSmc(FtSmc):
    """The FT-SMC with the reported fault handed to the mixer."""

    Params = ActiveFtSmcParams
    defaults_from = ('ftsmc',)

    def __init__(self, vehicle: VehicleParams, params: ActiveFtSmcParams, *,
                 control_rate: float, xp=SCALAR) -> None:
        super().__init__(vehicle, params, control_rate=control_rate, xp=xp)
        self.detection_delay = params.detection_delay
        self.reset()

    def retune(self, params: ActiveFtSmcParams) -> None:
        """New gains and floor; the detection delay is fixed while the law runs."""
        if params.detection_delay != self.params.detection_delay:
            raise ValueError('detection_delay is fixed while the law runs')
        super().retune(params)

    def reset(self) -> None:
        """Forget integrals, estimate and the integrals' history."""
        super().reset()
        self.estimate = None
        self.delay_ns = seconds_to_ns(self.params.detection_delay)
        self.history: deque = deque()     # (stamp, integrals after that stamp's update)

    def update(self, stamp_ns: int, state, reference: Reference,
               inputs: LawInputs) -> LawOutput:
        """The FT-SMC step, with the estimate of Delta(stamp - detection_delay)."""
        xp = self.xp
        floor = self.params.min_effectiveness
        reported = [1.0] * 4 if inputs.fault_k is None else xp.unstack(inputs.fault_k)
        estimate = [xp.maximum(k, floor) for k in reported]
        if self.estimate is not None and inputs.decided is None:
            changed = functools.reduce(lambda a, b: a | b, [
                e != p for e, p in zip(estimate, self.estimate)])
            self._restore(stamp_ns - self.delay_ns, changed)
        self.estimate = estimate
        out = super().update(stamp_ns, state, reference, inputs)
        self.history.append((stamp_ns, [c.integral for c in self.channels.values()]))
        # Later onsets are later than this step's: keep the newest entry at or before it.
        horizon = stamp_ns - self.delay_ns
        while len(self.history) > 1 and self.history[1][0] <= horizon:
            self.history.popleft()
        return out._replace(effectiveness=xp.stack(estimate), stuck=inputs.stuck)

    def _restore(self, onset_ns: int, changed) -> None:
        """Integrals back to their values after the last step at or before ``onset_ns`` (the
        step at which the reported effectiveness began to act), where ``changed``."""
        xp = self.xp
        if not xp.all(xp.where(changed, 0, 1)):   # any vehicle whose estimate changed
            earlier = [ints for stamp, ints in self.history if stamp <= onset_ns]
            # Before the first step nothing had been absorbed.
            snapshot = earlier[-1] if earlier else [0.0] * len(self.channels)
            for channel, value in zip(self.channels.values(), snapshot):
                channel.integral = xp.where(changed, value, channel.integral)
