"""The host of a control law: the law, the mixer and thrust limits, and the fault reports.

The controller node and the in-process loop both drive a law through this class, so that what
the law is given (the last commanded thrusts, the fault state of an active law) and what is
done with its efforts (the mixer, eq. 13, with an active law's estimate) cannot drift apart.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from quad_ftc_ros.core.controllers.base import law_attribute, LawInputs, LawOutput
from quad_ftc_ros.core.controllers.fallback import FallbackParams
from quad_ftc_ros.core.controllers.registry import build_law, ControllerSpec
from quad_ftc_ros.core.errors import ConfigError, plain, PluginError
from quad_ftc_ros.core.mixer import mix, MixResult
from quad_ftc_ros.core.model import allocation
from quad_ftc_ros.core.plugins import hosted, updated
from quad_ftc_ros.core.reference import Reference
from quad_ftc_ros.core.timebase import NS_PER_S, period_ns, seconds_to_ns
from quad_ftc_ros.core.vehicle import VehicleParams
from quad_ftc_ros.core.xp import SCALAR


class LawError(PluginError):
    """A law raised, or gave a value that cannot be used, at run time."""

    kind = 'controller'
    then = 'the fallback thrust flew from then on'


class ControlStep(NamedTuple):
    """What one step of the host produced."""

    efforts: Any             # U1..U4 the law asked for
    mix: MixResult           # thrusts F1..F4 [N] and how the mixer honoured U
    telemetry: Any           # the law's own signals, by name

    @property
    def thrusts(self) -> Any:
        """Commanded rotor thrusts F1..F4 [N]."""
        return self.mix.thrusts


class ControllerHost:
    """Drives the law of ``spec``: ``step(stamp, state, reference[, fault]) -> ControlStep``."""

    def __init__(self, spec: ControllerSpec, vehicle: VehicleParams, *, control_rate: float,
                 xp=SCALAR, fallback: FallbackParams = FallbackParams()) -> None:
        self.spec, self.vehicle, self.xp = spec, vehicle, xp
        self.fallback_params = fallback
        self.fallback_thrusts = np.full(4, fallback.thrust * vehicle.hover_thrust)
        if fallback.thrust * vehicle.hover_thrust > vehicle.max_thrust:
            raise ConfigError('controller host', 'fallback.thrust',
                              f'{fallback.thrust!r} x hover thrust exceeds F_max')
        self.law = hosted(build_law(spec, vehicle, control_rate=control_rate, xp=xp),
                          'controller', spec.name)
        if xp is not SCALAR and not law_attribute(self.law, 'supports_batch'):
            raise ConfigError('controller', spec.name, 'does not run batches '
                              '(supports_batch is not set)')
        self.telemetry = dict(law_attribute(self.law, 'telemetry'))
        self.period_ns = period_ns(control_rate)
        self.detection_delay_ns = seconds_to_ns(law_attribute(self.law, 'detection_delay'))
        if 0 < self.detection_delay_ns < self.period_ns:
            raise ConfigError('controller', f'{spec.name}.detection_delay', 'must be at least '
                              f'one control period ({self.period_ns / NS_PER_S:g} s)')
        self.reset()

    @property
    def active(self) -> bool:
        """True when the law is given the fault state."""
        return self.detection_delay_ns > 0

    @property
    def fault_lag_steps(self) -> int:
        """In lockstep, the law at step k is given the fault state of step k - this."""
        return -(-self.detection_delay_ns // self.period_ns)

    def reset(self) -> None:
        """Start again: the law forgets, the last command is hover thrust."""
        self.law.reset()
        self.last_thrusts = np.full(4, self.vehicle.hover_thrust)

    def step(self, stamp_ns: int, state, reference: Reference, fault_k=None,
             stuck=None, decided=None) -> ControlStep:
        """One control step; ``fault_k``/``stuck``: the fault state reported for the stamp
        ``stamp_ns - detection_delay`` (active laws only; None: healthy), or with ``decided``
        (the rotors a fault estimator declared) the estimate of this stamp."""
        # math on a diverged state is not the law's fault
        out = updated(LawError, self.spec.name, stamp_ns, self.law.update, state, reference,
                      LawInputs(self.last_thrusts, fault_k, stuck, decided),
                      own=lambda: self.xp is not SCALAR or bool(np.all(np.isfinite(state))))
        if not isinstance(out, LawOutput):      # a law may return the efforts alone
            out = LawOutput(out)
        if self.xp is SCALAR:
            self._check(stamp_ns, state, out)
        else:
            self._check_columns(stamp_ns, state, out)
        mixed = mix(out.efforts, self.vehicle, self.xp, effectiveness=out.effectiveness,
                    stuck=out.stuck)
        self.last_thrusts = mixed.thrusts
        return ControlStep(out.efforts, mixed, out.telemetry)

    def fallback(self) -> ControlStep:
        """The fallback command (core.controllers.fallback): equal thrust on every rotor.

        It is what the controller commands when its input is stale or its law failed; the
        next command of the law starts from it (it is the last commanded thrust)."""
        self.last_thrusts = self.fallback_thrusts
        return ControlStep(allocation(self.fallback_thrusts, self.vehicle),
                           MixResult(self.fallback_thrusts, 1.0, 1.0, 0.0), {})

    def fallback_where(self, step: ControlStep, stale) -> ControlStep:
        """A batch's ``step`` with the fallback command in place of the law's for the
        vehicles ``stale`` (B,) marks: for each of those, what ``fallback`` gives one vehicle
        (its telemetry nan, as a step without the law's)."""
        if not np.any(stale):
            return step
        fallback = self.fallback_thrusts[:, None]
        thrusts = np.where(stale, fallback, step.thrusts)
        efforts = np.where(stale, np.asarray(allocation(fallback, self.vehicle)),
                           np.asarray(step.efforts))
        mix = step.mix
        self.last_thrusts = thrusts
        return ControlStep(efforts, MixResult(thrusts, np.where(stale, 1.0, mix.yaw_scale),
                                              np.where(stale, 1.0, mix.attitude_scale),
                                              np.where(stale, 0.0, mix.thrust_shift)),
                           {name: np.where(stale, np.nan, value)
                            for name, value in step.telemetry.items()})

    def _check(self, stamp_ns: int, state, out: LawOutput) -> None:
        """A law's efforts must be 4 numbers, finite while its input is (a diverged state
        gives non-finite efforts honestly; a plug-in that returns NaN for a finite state is
        wrong)."""
        try:
            u1, u2, u3, u4 = out.efforts
            finite = math.isfinite(u1 + u2 + u3 + u4)   # nan and inf reach the sum
        except (TypeError, ValueError):       # not 4 numbers
            finite = None
        if finite is None:
            raise LawError(self.spec.name, stamp_ns,
                           f'efforts must be 4 numbers (U1..U4), got {out.efforts!r}')
        if not finite and np.all(np.isfinite(state)):
            raise LawError(self.spec.name, stamp_ns, 'non-finite efforts '
                           f'{plain(out.efforts)} for a finite state')

    def _check_columns(self, stamp_ns: int, state, out: LawOutput) -> None:
        """The check of ``_check`` per vehicle of a batch: the first whose efforts are not
        finite while its state is fails the batch (which is then run one by one, so that the
        failure is that run's alone)."""
        efforts = np.asarray(out.efforts, dtype=float)
        if efforts.shape[:1] != (4,):
            raise LawError(self.spec.name, stamp_ns, f'efforts must be 4 rows (U1..U4), got '
                           f'shape {efforts.shape}')
        efforts = np.broadcast_to(efforts.reshape(4, -1), (4,) + np.shape(state)[1:])
        bad = ~np.all(np.isfinite(efforts), axis=0) & np.all(np.isfinite(state), axis=0)
        if np.any(bad):
            b = int(np.argmax(bad))
            raise LawError(self.spec.name, stamp_ns, f'non-finite efforts '
                           f'{plain(efforts[:, b])} for a finite state (vehicle {b} of the '
                           'batch)')


def preflight(spec: ControllerSpec, vehicle: VehicleParams, *, control_rate: float, state,
              reference: Reference) -> ControllerHost:
    """Build the law and run one step of it at ``state``, so that a law that cannot be built,
    raises or gives a non-finite value is refused before a run starts (ConfigError or
    LawError, naming the law)."""
    host = ControllerHost(spec, vehicle, control_rate=control_rate)
    host.step(0, state, reference, np.ones(4) if host.active else None)
    host.reset()
    return host
