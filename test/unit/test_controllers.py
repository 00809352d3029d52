"""The controller seam: laws by name, plug-ins through entry points, and every way a law can
be wrong reported in one line naming the law."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from quad_ftc_ros.core.closed_loop import simulate
from quad_ftc_ros.core.controllers import registry
from quad_ftc_ros.core.controllers.fallback import FallbackParams, StaleInput
from quad_ftc_ros.core.controllers.host import ControllerHost, LawError, preflight
from quad_ftc_ros.core.controllers.registry import known_laws, parse_controller
from quad_ftc_ros.core.errors import ConfigError
from quad_ftc_ros.core.scenario import load_scenario
from quad_ftc_ros.core.vehicle import load_model_config

CONFIG = load_model_config()
LAWS = 'test.plugins.quad_ftc_test_laws.quad_ftc_test_laws'
# The test plug-in package's entry points (its pyproject.toml), and two more: a module that
# does not exist, and a plug-in that tries to take a built-in's name.
PLUGINS = {'hover': f'{LAWS}:Hover', 'late_nan': f'{LAWS}:LateNan', 'raising': f'{LAWS}:Raising',
           'late_raise': f'{LAWS}:LateRaise',
           'broken': f'{LAWS}:BrokenFactory', 'two_efforts': f'{LAWS}:TwoEfforts',
           'missing': 'no_such_module:Law', 'ftsmc': f'{LAWS}:Hover'}


@pytest.fixture
def plugins(monkeypatch):
    """The plug-ins above, as if installed through entry points."""
    monkeypatch.setattr(registry.LAWS, 'plugins', lambda: {k: v for k, v in PLUGINS.items()
                                                           if k not in registry.BUILTIN})
    registry.LAWS.cache_clear()
    yield
    registry.LAWS.cache_clear()


def scenario_with(law: str, duration: float = 0.1):
    base = dataclasses.replace(load_scenario('nominal'), duration=duration)
    return base.with_controller(parse_controller(law, 'test'))


def test_the_built_in_laws_are_known_by_name():
    assert known_laws()[:3] == ['ftsmc', 'lqr', 'aftsmc']
    assert load_scenario('nominal').controller.name == 'ftsmc'     # the default


def test_a_plugin_runs_by_name_and_a_built_in_name_cannot_be_taken(plugins):
    result = simulate(scenario_with('hover'), CONFIG)
    assert np.allclose(result.effort[:, 0], CONFIG.vehicle.mass * CONFIG.vehicle.gravity)
    assert 'hover' in known_laws() and known_laws().count('ftsmc') == 1
    assert registry.law_factory('ftsmc').__name__ == 'FtSmc'


def test_an_unknown_law_lists_the_known_ones(plugins):
    with pytest.raises(ConfigError, match=r"'pid': unknown controller \(known: ftsmc, lqr, "
                                          r'aftsmc, .*hover') as info:
        parse_controller('pid', 'file.yaml')
    assert info.value.key == 'controller'


@pytest.mark.parametrize('law, error, message', [
    ('missing', ConfigError, r"'missing': cannot load no_such_module:Law \(ModuleNotFound"),
    ('broken', ConfigError, r'broken: its factory raised RuntimeError: no licence file'),
    ('raising', LawError, r"controller 'raising' at 0.000 s: update raised KeyError"),
    ('two_efforts', LawError, r"'two_efforts' at 0.000 s: efforts must be 4 numbers"),
])
def test_a_broken_plugin_is_refused_before_a_run_naming_the_law(plugins, law, error, message):
    scenario = load_scenario('nominal')
    with pytest.raises(error, match=message):
        spec = parse_controller(law, 'test')
        preflight(spec, CONFIG.vehicle, control_rate=200.0, state=scenario.initial_state,
                  reference=scenario.reference)


@pytest.mark.parametrize('law, reason', [
    ('late_nan', 'non-finite efforts [nan, nan, nan, nan] for a finite state'),
    ('late_raise', 'update raised ZeroDivisionError: division by zero')])
def test_a_law_that_fails_mid_run_flies_the_fallback_from_then_on_and_says_so(
        plugins, law, reason):
    result = simulate(scenario_with(law, duration=1.0), CONFIG)
    assert result.law_failure == (f"controller '{law}' failed at 0.500 s: {reason}; the "
                                  'fallback thrust flew from then on')
    late = result.stamps_ns >= 500_000_000
    np.testing.assert_allclose(result.thrust_cmd[late], 0.9 * CONFIG.vehicle.hover_thrust)
    np.testing.assert_allclose(result.thrust_cmd[~late], CONFIG.vehicle.hover_thrust)
    assert np.all(np.isfinite(result.state))          # the run finished on the fallback


def test_a_diverged_state_is_judged_not_reported():
    host = ControllerHost(parse_controller('lqr', 'test'), CONFIG.vehicle, control_rate=200.0)
    state = np.full(12, np.nan)
    out = host.step(0, state, load_scenario('nominal').reference)     # no LawError
    assert not np.all(np.isfinite(out.efforts))


def test_a_law_without_batch_support_is_refused_for_a_batch(plugins):
    from quad_ftc_ros.core.closed_loop import simulate_batch
    with pytest.raises(ConfigError, match='hover: does not run batches'):
        simulate_batch([scenario_with('hover')], CONFIG)


def test_stale_input_starts_the_fallback_after_the_limit_and_ends_with_input():
    watch = StaleInput(FallbackParams(stale_after=0.1, thrust=0.9))
    assert not watch.check(5.0)                          # never before the stream begins:
    watch.arrived(6.0)
    assert not watch.check(9.0)                          # one input is not a stream yet
    watch.arrived(10.0)
    assert not watch.check(10.1)
    assert watch.check(10.11) and watch.started
    assert watch.check(10.2) and not watch.started       # started once
    assert watch.arrived(10.3) and not watch.check(10.31)
    with pytest.raises(ConfigError, match='fallback.thrust: 2.0 x hover thrust exceeds F_max'):
        ControllerHost(parse_controller('ftsmc', 't'), CONFIG.vehicle, control_rate=200.0,
                       fallback=FallbackParams(thrust=2.0))
