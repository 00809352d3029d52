"""The host of a fault estimator: builds it, checks what it returns, and tells an active law
what to allocate with.

The fault-estimator node and the in-process loop both drive an estimator through this class,
so that what it is given (the feedback of the step, the thrusts commanded at the previous one)
and what becomes of its estimate cannot drift apart.
"""

from __future__ import annotations

import numpy as np

from quad_ftc_ros.core.errors import ConfigError, plain, PluginError
from quad_ftc_ros.core.estimators.base import DECISIONS, FaultEstimate, STUCK
from quad_ftc_ros.core.estimators.registry import build_estimator, ESTIMATORS, EstimatorSpec
from quad_ftc_ros.core.plugins import hosted, updated
from quad_ftc_ros.core.vehicle import VehicleParams

NO_THRUST = np.full(4, np.nan)
HEALTHY = FaultEstimate(np.ones(4), np.zeros(4), np.zeros(4, dtype=np.int64), NO_THRUST)


class EstimatorError(PluginError):
    """An estimator raised, or gave a value that cannot be used, at run time."""

    kind = 'estimator'
    then = 'its last good estimate was held from then on'


class EstimatorHost:
    """Drives the estimator of ``spec``: ``step(stamp, state, last_thrusts) -> FaultEstimate``."""

    def __init__(self, spec: EstimatorSpec, vehicle: VehicleParams, *, control_rate: float,
                 delays) -> None:
        if not spec.runs:
            raise ConfigError('estimator', spec.name, 'the oracle is not an estimator to run')
        self.spec = spec
        delays = np.asarray(delays, dtype=float)
        self.vehicles = delays.shape[1] if delays.ndim == 2 else None   # None: one, (4,) out
        self.estimator = hosted(build_estimator(spec, vehicle, control_rate=control_rate,
                                                delays=delays), 'estimator', spec.name)
        self.reset()

    def reset(self) -> None:
        """Start again, healthy."""
        self.estimator.reset()
        self.last = HEALTHY

    def step(self, stamp_ns: int, state, last_thrusts) -> FaultEstimate:
        """The estimate of this step; EstimatorError when the estimator raised or gave
        something unusable (``last`` keeps the previous, good, estimate)."""
        out = updated(EstimatorError, self.spec.name, stamp_ns, self.estimator.update, state,
                      last_thrusts)
        self.last = checked_estimate(self.spec.name, stamp_ns, out, self.vehicles)
        return self.last


def checked_estimate(name: str, stamp_ns: int, out, vehicles: int | None = None) -> FaultEstimate:
    """A fault estimator's output as a FaultEstimate, or the EstimatorError that says what is
    wrong with it: k_hat in [0, 1], std finite and >= 0, a decision per rotor that is one of
    DECISIONS (a NaN is not a decision: cast to bool it would read as faulty), and for each
    rotor declared stuck its thrust, finite and >= 0 [N] (nan elsewhere in the result); each
    part (4,), or (4, ``vehicles``) from an estimator of a batch."""
    shape = (4,) if vehicles is None else (4, vehicles)
    try:
        parts = tuple(out)
        if len(parts) not in (3, 4):
            raise ValueError(f'{len(parts)} parts')
        k_hat, std, decision = (np.asarray(part, dtype=float) for part in parts[:3])
        stuck = (np.full(shape, np.nan) if len(parts) == 3 or parts[3] is None
                 else np.asarray(parts[3], dtype=float))
    except (TypeError, ValueError) as exc:
        raise EstimatorError(name, stamp_ns, 'expected (k_hat, std, decision[, stuck_thrust]) '
                             f'of numbers, got {type(out).__name__} ({exc})') from None
    if any(part.shape != shape for part in (k_hat, std, decision, stuck)):
        each = 'of 4 rotors each' + ('' if vehicles is None else f' of {vehicles} vehicles')
        raise EstimatorError(name, stamp_ns, 'expected k_hat, std, decision (and '
                             f'stuck_thrust) {each}')
    if not (np.all(np.isfinite(k_hat)) and np.all(np.isfinite(std))):
        raise EstimatorError(name, stamp_ns, f'non-finite estimate {plain(k_hat)} '
                             f'(std {plain(std)})')
    if np.any(k_hat < 0.0) or np.any(k_hat > 1.0) or np.any(std < 0.0):
        raise EstimatorError(name, stamp_ns, f'k_hat {plain(k_hat)} outside [0, 1] or std '
                             f'{plain(std)} negative')
    if not np.all(np.isin(decision, DECISIONS)):
        raise EstimatorError(name, stamp_ns, f'decisions {plain(decision)} are not each one '
                             f'of {", ".join(map(str, DECISIONS))} (0 healthy, 1 loss of '
                             'effectiveness, 2 stuck)')
    stuck_rotors = decision == STUCK
    thrust = stuck[stuck_rotors]
    if not (np.all(np.isfinite(thrust)) and np.all(thrust >= 0.0)):
        raise EstimatorError(name, stamp_ns, f'stuck thrust {plain(stuck)} of the rotors '
                             f'declared stuck ({plain(np.flatnonzero(stuck_rotors) + 1)}) is not '
                             'finite and >= 0 N')
    return FaultEstimate(k_hat, std, decision.astype(np.int64),
                         np.where(stuck_rotors, stuck, np.nan))


def steps_batches(spec: EstimatorSpec | None) -> bool:
    """Whether the estimator of ``spec`` steps a batch of vehicles as arrays (``batches``
    on its factory: one estimator for all); None, the oracle, estimates nothing."""
    return spec is not None and getattr(ESTIMATORS.factory(spec.name), 'batches', False) is True


def array_batch_from(spec: EstimatorSpec | None, default: int) -> int | None:
    """The fewest runs from which a group on the estimator of ``spec`` is worth stepping as
    one batch of arrays: its factory's ``batch_from``, or ``default`` when it says none; None
    when it does not step batches as arrays."""
    if not steps_batches(spec):
        return None
    return int(getattr(ESTIMATORS.factory(spec.name), 'batch_from', default))


class EstimatorBatch:
    """The estimator of a batch of vehicles, stepped together: ``step(stamp, state (12, B),
    last_thrusts (4, B))``; ``last`` holds (4, B) arrays. An estimator whose factory
    ``batches`` is built once with delays (12, B) and steps them all as arrays; any other, one
    per vehicle. The first that fails raises its EstimatorError (a batch that raises is run
    again one by one, as for a law)."""

    def __init__(self, spec: EstimatorSpec, vehicle: VehicleParams, *, control_rate: float,
                 delays) -> None:
        delays = np.asarray(delays, dtype=float)         # (12, B)
        self.vehicles = delays.shape[1]
        self.together = steps_batches(spec)
        if self.together:
            self.hosts = [EstimatorHost(spec, vehicle, control_rate=control_rate,
                                        delays=delays)]
            self.last = FaultEstimate(*(np.repeat(np.asarray(part)[:, None], self.vehicles, 1)
                                        for part in HEALTHY))
            return
        self.hosts = [EstimatorHost(spec, vehicle, control_rate=control_rate,
                                    delays=delays[:, b]) for b in range(self.vehicles)]
        self.last = self._stacked()

    def _stacked(self) -> FaultEstimate:
        return FaultEstimate(*(np.stack(parts, axis=-1) for parts in
                               zip(*(host.last for host in self.hosts))))

    def step(self, stamp_ns: int, state, last_thrusts) -> FaultEstimate:
        # the law's first thrusts are one hover command (4,) for every vehicle
        last_thrusts = np.broadcast_to(np.reshape(last_thrusts, (4, -1)), (4, self.vehicles))
        if self.together:
            self.last = self.hosts[0].step(stamp_ns, state, last_thrusts)
            return self.last
        for b, host in enumerate(self.hosts):
            host.step(stamp_ns, state[:, b], last_thrusts[:, b])
        self.last = self._stacked()
        return self.last


def reported_fault(estimate: FaultEstimate) -> tuple:
    """What an active law is given from an estimate, (k, stuck, decided): k_hat for the rotors
    declared faulty and 1 for the others; the estimated thrust [N] of the rotors declared stuck
    and nan elsewhere (None when no rotor of any vehicle is: the law mixes as on losses alone);
    the rotors declared faulty."""
    faulty = estimate.faulty
    stuck = None
    if estimate.stuck_thrust is not None:
        declared = np.asarray(estimate.decision) == STUCK
        if declared.any():
            stuck = np.where(declared, estimate.stuck_thrust, np.nan)
    return np.where(faulty, estimate.k_hat, 1.0), stuck, faulty
