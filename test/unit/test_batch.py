"""Many scenarios stepped together with numpy give what each gives alone."""

from __future__ import annotations

import dataclasses

import numpy as np
from numpy.testing import assert_allclose
import pytest

from quad_ftc_ros.core.closed_loop import SIGNALS, simulate, simulate_batch
from quad_ftc_ros.core.controllers.registry import parse_controller
from quad_ftc_ros.core.delays import delay_vector, LockstepDelays, StateDelayLine, TABLE_I
from quad_ftc_ros.core.disturbance import Disturbance
from quad_ftc_ros.core.estimators import registry
from quad_ftc_ros.core.estimators.registry import parse_estimator
from quad_ftc_ros.core.faults import Fault
from quad_ftc_ros.core.plant import Plant
from quad_ftc_ros.core.reference import Reference
from quad_ftc_ros.core.scenario import load_scenario
from quad_ftc_ros.core.sensors import SensorModel
from quad_ftc_ros.core.vehicle import load_model_config
from quad_ftc_ros.core.xp import BATCH

CONFIG = load_model_config()


def varied_scenarios(duration: float) -> list:
    """The bundled scenarios and variants differing in every per-vehicle input."""
    names = ('nominal', 'paper_fig4_ftsmc', 'paper_fig4_dsf', 'delayed_inferior')
    bundled = [dataclasses.replace(load_scenario(n), duration=duration) for n in names]
    base = bundled[2]
    tilted = base.initial_state.copy()
    tilted[[6, 8, 10]] = (0.1, -0.05, 0.3)
    return bundled + [
        dataclasses.replace(base, name='two faults', faults=(
            Fault(rotor=2, k=0.7, start=0.5, end=1.5), Fault(rotor=4, k=0.8, start=1.0))),
        dataclasses.replace(base, name='deep fault', faults=(Fault(rotor=3, k=0.64, start=0.2),)),
        dataclasses.replace(base, name='other reference',
                            reference=Reference(x=-3.0, y=2.0, z=1.0, yaw=0.5)),
        dataclasses.replace(base, name='tilted start', initial_state=tilted),
        dataclasses.replace(base, name='odd delays', delays=np.linspace(0.0, 0.0123, 12)),
        *world_scenarios(base),
    ]


def world_scenarios(base) -> list:
    """Variants in every v2 key: fault kinds, sensors, wind, seed and plant."""
    def replaced(name, **changes):
        return dataclasses.replace(base, name=name, **changes)
    noise = np.zeros(12)
    noise[[0, 2, 4, 6]] = (0.02, 0.02, 0.01, 0.003)
    return [
        replaced('stuck and ramp', faults=(
            Fault(rotor=2, kind='stuck', thrust=1.4, start=0.5, end=2.0),
            Fault(rotor=3, kind='ramp', k=0.6, ramp=1.0, start=0.3))),
        replaced('intermittent', faults=(
            Fault(rotor=1, kind='intermittent', k=0.3, period=0.4, duty=0.25, start=0.2),)),
        replaced('noisy', seed=3, sensors=SensorModel(noise=noise, bias=noise / 2,
                                                      dropout=0.05)),
        replaced('noisy, other seed', seed=4, sensors=SensorModel(noise=noise, dropout=0.05)),
        replaced('gusty', seed=5, disturbance=Disturbance(force=(0.3, -0.1, 0.0),
                                                          gust_std=(0.2, 0.2, 0.05), tau=0.5)),
        replaced('heavier plant', plant=(('mass', 0.72), ('inertia_z', 0.015))),
    ]


@pytest.mark.parametrize('law', ['ftsmc', 'lqr', 'aftsmc'])
def test_a_batch_equals_each_run_alone(law):
    controller = parse_controller(law, 'test')
    scenarios = [s.with_controller(controller) for s in varied_scenarios(duration=3.0)]
    batch = simulate_batch(scenarios, CONFIG)
    assert len(batch) == len(scenarios)
    for scenario, together in zip(scenarios, batch):
        alone = simulate(scenario, CONFIG)
        assert together.scenario is scenario
        np.testing.assert_array_equal(together.stamps_ns, alone.stamps_ns)
        for name in (*SIGNALS, 'final_state'):
            if getattr(alone, name) is None:     # a signal of a v2 key not in this run
                assert getattr(together, name) is None, f'{scenario.name}: {name}'
                continue
            assert_allclose(getattr(together, name), getattr(alone, name), rtol=0, atol=1e-9,
                            err_msg=f'{scenario.name}: {name}')
        assert together.telemetry.keys() == alone.telemetry.keys() != set()
        for name, values in alone.telemetry.items():
            assert_allclose(together.telemetry[name], values, rtol=0, atol=1e-9,
                            err_msg=f'{scenario.name}: telemetry {name}')
    # the variants really differ from one another
    finals = np.array([r.final_state for r in batch])
    assert len(np.unique(finals.round(6), axis=0)) == len(scenarios)


def test_a_batch_keeps_only_the_signals_asked_for():
    scenarios = varied_scenarios(duration=0.5)[:3]
    results = simulate_batch(scenarios, CONFIG, signals=('state', 'effort'))
    full = simulate_batch(scenarios, CONFIG)
    for lean, complete in zip(results, full):
        assert lean.thrust_cmd is None and lean.telemetry == {}
        np.testing.assert_array_equal(lean.state, complete.state)
        np.testing.assert_array_equal(lean.effort, complete.effort)


def test_a_batch_refuses_mixed_durations_and_unknown_signals():
    nominal = load_scenario('nominal')
    short = dataclasses.replace(nominal, name='short', duration=1.0)
    with pytest.raises(ValueError, match="'short' has 200 steps"):
        simulate_batch([nominal, short], CONFIG)
    lqr = nominal.with_controller(parse_controller('lqr', 'test'))
    with pytest.raises(ValueError, match='under lqr.*duration, control rate, controller, '
                       'estimators'):
        simulate_batch([nominal, lqr], CONFIG)
    with pytest.raises(ValueError, match='unknown signals'):
        simulate_batch([nominal], CONFIG, signals=('state', 'altitude'))
    assert simulate_batch([], CONFIG) == []


def test_the_motor_model_runs_one_vehicle_at_a_time():
    motors = dataclasses.replace(CONFIG.rotor, enabled=True)
    with pytest.raises(ValueError, match='one vehicle at a time'):
        Plant(CONFIG.vehicle, motors, substeps=5, initial_state=np.zeros((12, 3)), xp=BATCH)


def test_lockstep_delays_equal_the_stamp_search():
    period = 5_000_000
    delays = delay_vector(TABLE_I)
    delays[3] = 0.0123                      # not a whole number of periods
    search, lockstep = StateDelayLine(delays), LockstepDelays(delays, period)
    rng = np.random.default_rng(7)
    for k in range(800):                    # past the window's first wrap-around (326 rows)
        state = rng.normal(size=12)
        search.push(k * period, state)
        np.testing.assert_array_equal(lockstep.push_release(state), search.release(k * period))


def test_the_executor_batches_from_min_batch_runs_or_from_the_estimators_batch_from(
        monkeypatch):
    """A group below MIN_BATCH goes one by one (the batch core costs more than it saves
    there), and below its factory's batch_from (ARRAY_BATCH when it says none) when its fault
    estimator steps batches as arrays; either way each value is the run's own."""
    from quad_ftc_ros.evaluation import executor

    batched: list[int] = []
    real = executor.simulate_batch

    def recording(group, *args, **kwargs):
        batched.append(len(group))
        return real(group, *args, **kwargs)

    monkeypatch.setattr(executor, 'simulate_batch', recording)
    base = dataclasses.replace(load_scenario('hover_fault'), duration=0.2, faults=())
    runs = [dataclasses.replace(base, seed=seed) for seed in range(executor.MIN_BATCH)]
    finals = executor.evaluate_in_process(lambda r: r.state[-1], runs[:-1], CONFIG,
                                          signals=('state',))
    assert batched == []                                   # one fewer: one by one
    for run, final in zip(runs, finals):
        assert_allclose(final, simulate(run, CONFIG).state[-1], rtol=0, atol=1e-9)
    executor.evaluate_in_process(lambda r: r.state[-1], runs, CONFIG, signals=('state',))
    assert batched == [executor.MIN_BATCH]

    def batched_from(name: str, fewest: int) -> None:
        on_array = [dataclasses.replace(run, estimator=parse_estimator(name, 'test'))
                    for run in runs[:fewest]]
        executor.evaluate_in_process(lambda r: r.state[-1], on_array[:-1], CONFIG,
                                     signals=('state',))
        assert batched == [executor.MIN_BATCH], name         # one fewer: one by one
        executor.evaluate_in_process(lambda r: r.state[-1], on_array, CONFIG, signals=('state',))
        assert batched == [executor.MIN_BATCH, fewest], name
        batched.pop()

    for name in ('mm', 'ekf'):
        batched_from(name, registry.ESTIMATORS.factory(name).batch_from)
    monkeypatch.delattr(registry.ESTIMATORS.factory('ekf'), 'batch_from')
    batched_from('ekf', executor.ARRAY_BATCH)              # a factory that says none
