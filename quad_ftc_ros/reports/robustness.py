"""The robustness section of docs/REPRODUCTION.md: the paper's robustness and DSF claims measured
under model errors, sensor noise and wind, the fault kinds, and the steady-wind remedy."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Sequence

import numpy as np

from quad_ftc_ros.core.closed_loop import Result, simulate
from quad_ftc_ros.core.controllers.registry import parse_controller
from quad_ftc_ros.core.disturbance import Disturbance
from quad_ftc_ros.core.faults import Fault
from quad_ftc_ros.core.model import STATE_NAMES, X
from quad_ftc_ros.core.reference import Reference
from quad_ftc_ros.core.scenario import load_scenario, Scenario
from quad_ftc_ros.core.sensors import SensorModel
from quad_ftc_ros.core.vehicle import ModelConfig
from quad_ftc_ros.evaluation.criteria import (
    ALTITUDE_LIMIT,
    tracking_failures,
    tracks,
    TRACKS_SIGNALS,
    transient_cost,
    YAW_LIMIT,
)
from quad_ftc_ros.evaluation.executor import evaluate_runs
from quad_ftc_ros.evaluation.metrics import result_metrics
from quad_ftc_ros.reports import figures, verdicts
from quad_ftc_ros.reports.tables import render_table

MASS_ERRORS = (-60, -50, -40, -30, -20, -10, 0, 10, 20, 30, 40, 50, 60)        # [%]
INERTIA_ERRORS = (-75, -50, -25, 0, 25, 50, 100, 150, 200, 300)               # [%]
# The noise of level 1 (std per state, SI): a motion-capture-grade position, an IMU attitude.
BASE_NOISE = {'x': 0.01, 'y': 0.01, 'z': 0.01, 'vx': 0.02, 'vy': 0.02, 'vz': 0.02,
              'roll': 0.002, 'pitch': 0.002, 'yaw': 0.002, 'roll_rate': 0.01,
              'pitch_rate': 0.01, 'yaw_rate': 0.01}
NOISE_LEVELS = (0.0, 0.5, 1.0, 2.0, 4.0, 8.0)
NOISE_SEEDS = tuple(range(5))
GUSTS = Disturbance(gust_std=(0.2, 0.2, 0.05), tau=1.0)
FAULT_KINDS = {
    'loe': Fault(rotor=1, k=0.75, start=2.0),
    'ramp': Fault(rotor=1, kind='ramp', k=0.7, ramp=4.0, start=2.0),
    'intermittent': Fault(rotor=1, kind='intermittent', k=0.5, period=1.0, duty=0.5, start=2.0,
                          end=12.0),
    'stuck': Fault(rotor=1, kind='stuck', thrust=1.2, start=2.0, end=3.0),
}
PERMANENT_STUCK = Fault(rotor=1, kind='stuck', thrust=1.5, start=2.0)
LAWS = ('ftsmc', 'aftsmc')
WIND = 0.3                       # [N] along x, the steady wind
WIND_KI = (0.0, 0.1, 0.2)        # [1/s^2] x/y integral gains compared
WIND_HOVER = 30.0                # [s] long enough for the slowest integral to settle
MODEL_ERRORS_PNG, NOISE_PNG = 'robustness_mass_inertia.png', 'dsf_under_noise.png'


def with_plant_errors(scenario: Scenario, nominal, mass: float, inertia: float) -> Scenario:
    """The scenario with the plant's mass and inertias off the nominal by these percents."""
    scale = 1.0 + inertia / 100.0
    plant = {'mass': nominal.mass * (1.0 + mass / 100.0),
             'inertia_x': nominal.inertia_x * scale, 'inertia_y': nominal.inertia_y * scale,
             'inertia_z': nominal.inertia_z * scale}
    return dataclasses.replace(scenario, name=f'{scenario.name} m{mass:+d}% I{inertia:+d}%',
                               plant=tuple(plant.items()))


def noisy(scenario: Scenario, level: float, seed: int, gusts: bool) -> Scenario:
    """The scenario with BASE_NOISE x level on its sensors (and gusts), seeded."""
    noise = np.array([BASE_NOISE[name] * level for name in STATE_NAMES])
    return dataclasses.replace(scenario, seed=seed, sensors=SensorModel(noise=noise),
                               disturbance=GUSTS if gusts else Disturbance())


def noise_figures(result: Result) -> tuple[float, float, float]:
    """(J, settling of the slower of x and y [s], std of the fed-back x minus the true x the
    delay line released [m])."""
    metrics = result_metrics(result)
    scenario = result.scenario
    lag = round(scenario.delays[X] * scenario.control_rate)
    released = result.state[np.maximum(np.arange(scenario.steps) - lag, 0), X]
    feedback_error = float(np.std(result.state_delayed[:, X] - released))
    settle = max(metrics.axes['x'].settling_time, metrics.axes['y'].settling_time)
    return transient_cost(result), settle, feedback_error


def measure_robustness(figures_dir: Path, config: ModelConfig) -> dict:
    """Run the studies, draw their figures into ``figures_dir``; the numbers."""
    print('robustness: model errors, noise, fault kinds, wind (in process)', flush=True)
    return {'model_errors': _robustness(figures_dir, config), 'noise': _noise(figures_dir, config),
            'kinds': _fault_kinds(figures_dir, config), 'wind': _wind(config)}


def render_robustness(r: dict, drawn: set[str]) -> str:
    """The robustness section from its numbers (``measure_robustness``)."""
    def link(name: str, file: str) -> list[str]:
        return [f'![{name}](figures/{file})'] if file in drawn else []

    return '\n\n'.join([
        '## Robustness: model errors, sensor noise, wind and other fault kinds',
        'The paper\'s world is ideal. Here its claims meet the scenario keys of the v2 contract '
        '(docs/SCENARIOS.md): a `plant` that differs from the controller\'s '
        'model, `sensors` with noise, '
        'a `disturbance` with gusts, and the fault kinds `ramp`, `intermittent` and `stuck`. '
        'In process, batched (`simulate_batch`), every random draw from the scenario\'s seed; '
        'tracking as in the fault envelope above.',
        '### "SMC is robust to model uncertainties"',
        _robustness_text(r['model_errors']), *link('robustness', MODEL_ERRORS_PNG),
        '### "DSF improves the transient", under sensor noise and gusts',
        _noise_text(r['noise']), *link('noise', NOISE_PNG),
        '### Fault kinds',
        _fault_kinds_text(r['kinds']),
        *(line for kind in FAULT_KINDS for line in link(kind, f'fault_kind_{kind}.png')),
        '### A steady wind',
        _wind_text(r['wind']),
    ])


def _contiguous(errors: Sequence[int], tracks: Sequence[bool]) -> tuple[float, float]:
    """The range of errors around 0 that tracks without a gap (nan, nan if 0 does not)."""
    zero = list(errors).index(0)
    if not tracks[zero]:
        return math.nan, math.nan
    low = high = zero
    while low > 0 and tracks[low - 1]:
        low -= 1
    while high < len(errors) - 1 and tracks[high + 1]:
        high += 1
    return errors[low], errors[high]


def _robustness(figures_dir: Path, config: ModelConfig) -> dict:
    nominal = config.vehicle
    cases = {'healthy': load_scenario('nominal'),
             'Fig. 4 fault': load_scenario('paper_fig4_ftsmc')}
    maps, found = [], {}
    for label, base in cases.items():
        grid = [with_plant_errors(base, nominal, m, i) for m in MASS_ERRORS
                for i in INERTIA_ERRORS]
        tracked = np.array(evaluate_runs(tracks, grid, config, signals=TRACKS_SIGNALS,
                                         label=f'robustness ({label})')).reshape(
            len(MASS_ERRORS), len(INERTIA_ERRORS))
        maps.append((f'FT-SMC, {label}: tracks (green)', tracked))
        found[label] = {
            'mass': _contiguous(MASS_ERRORS, tracked[:, INERTIA_ERRORS.index(0)]),
            'inertia': _contiguous(INERTIA_ERRORS, tracked[MASS_ERRORS.index(0), :]),
            'tracking': float(tracked.mean()), 'cells': int(tracked.size)}
    figures.figure_tracking_maps(maps, MASS_ERRORS, INERTIA_ERRORS,
                                 figures_dir / MODEL_ERRORS_PNG,
                                 row_label='plant mass error [%]',
                                 column_label='plant inertia error (Ix, Iy, Iz) [%]')
    return {'cases': found, 'mass_grid': MASS_ERRORS, 'inertia_grid': INERTIA_ERRORS,
            'fault_k': cases['Fig. 4 fault'].faults[0].k,
            'hover_thrust': nominal.hover_thrust, 'max_thrust': nominal.max_thrust}


def _robustness_text(r: dict) -> str:
    mass_grid, inertia_grid, fault_k = r['mass_grid'], r['inertia_grid'], r['fault_k']
    rows = [[label, f'{c["mass"][0]:+g} % .. {c["mass"][1]:+g} %',
             f'{c["inertia"][0]:+g} % .. {c["inertia"][1]:+g} %',
             f'{c["tracking"] * 100:.0f} % of {c["cells"]}'] for label, c in r['cases'].items()]
    healthy, fault = r['cases']['healthy'], r['cases']['Fig. 4 fault']
    healthy_mass, healthy_inertia = healthy['mass'], healthy['inertia']
    fault_mass, fault_inertia = fault['mass'], fault['inertia']
    heavy_limit = (1.0 / r['hover_thrust'] * r['max_thrust'] - 1.0) * 100
    fault_limit = (fault_k / r['hover_thrust'] * r['max_thrust'] - 1.0) * 100
    verdict = verdicts.model_error_claim(healthy_mass, healthy_inertia, mass_grid,
                                         inertia_grid)
    text = (
        f'**{verdict} (healthy).** The plant\'s mass '
        'and its three '
        f'inertias (scaled together) off the nominal model the controller is built on, on '
        f'the 10 m step. Healthy, FT-SMC tracks for mass errors from {healthy_mass[0]:+g} % to '
        f'{healthy_mass[1]:+g} % and inertia errors from {healthy_inertia[0]:+g} % to '
        f'{healthy_inertia[1]:+g} % (the grid\'s edges: {mass_grid[0]:+d} .. '
        f'{mass_grid[-1]:+d} %, {inertia_grid[0]:+d} .. {inertia_grid[-1]:+d} %); with '
        f'the Fig. 4 fault (rotor 1 at k = {fault_k:g}) from {fault_mass[0]:+g} % to '
        f'{fault_mass[1]:+g} % in mass and {fault_inertia[0]:+g} % to {fault_inertia[1]:+g} % '
        f'in inertia. What bounds the heavy side is thrust, not the law: hovering needs '
        f'm g / 4 per rotor, F_max allows a mass {heavy_limit:+.0f} % healthy and '
        f'{fault_limit:+.0f} % with one rotor at k = {fault_k:g}, before any thrust is left to '
        'manoeuvre. The altitude integral absorbs the mass error; the sliding surfaces '
        'absorb the inertia error.')
    table = render_table(['case', 'mass error tracked (nominal inertia)',
                          'inertia error tracked (nominal mass)', 'grid cells that track'],
                         rows, markdown=True)
    return text + '\n\n' + table


def _noise(figures_dir: Path, config: ModelConfig) -> dict:
    bases = {'FT-SMC': load_scenario('paper_fig4_ftsmc'), 'FT-SMC + DSF':
             load_scenario('paper_fig4_dsf')}
    cells = [(label, gusts, level, seed) for label in bases for gusts in (False, True)
             for level in NOISE_LEVELS for seed in NOISE_SEEDS]
    values = evaluate_runs(noise_figures, [noisy(bases[label], level, seed, gusts)
                                           for label, gusts, level, seed in cells], config,
                           signals=(*TRACKS_SIGNALS, 'state_delayed'), label='DSF under noise')
    by: dict[tuple, list] = {}
    for (label, gusts, level, _), value in zip(cells, values):
        by.setdefault((label, gusts, level), []).append(value)
    mean = {key: tuple(float(v) for v in np.mean(np.array(runs), axis=0))
            for key, runs in by.items()}
    curves = {f'{label}{", gusts" if gusts else ""}': [mean[label, gusts, level][0]
                                                       for level in NOISE_LEVELS]
              for gusts in (False, True) for label in bases}
    figures.figure_curves(NOISE_LEVELS, curves, figures_dir / NOISE_PNG,
                          title=f'J against sensor noise (mean of {len(NOISE_SEEDS)} seeds)',
                          xlabel='noise level (x BASE_NOISE)', ylabel='J')
    return {'mean': mean, 'levels': NOISE_LEVELS, 'seeds': len(NOISE_SEEDS),
            'base_noise': BASE_NOISE, 'gust_std': GUSTS.gust_std[0], 'gust_tau': GUSTS.tau}


def _noise_text(r: dict) -> str:
    """(J, settling, fed-back x error) means by (law, gusts, level), in sentences and a table."""
    mean, levels, base = r['mean'], r['levels'], r['base_noise']
    rows = []
    for gusts in (False, True):
        for level in levels:
            plain, dsf = mean['FT-SMC', gusts, level], mean['FT-SMC + DSF', gusts, level]
            rows.append([f'{level:g}', 'yes' if gusts else 'no', f'{plain[0]:.2f}',
                         f'{dsf[0]:.2f}', f'{plain[1]:.2f}', f'{dsf[1]:.2f}',
                         f'{plain[2] * 1000:.1f} / {dsf[2] * 1000:.1f}'])
    lower = [(level, gusts) for gusts in (False, True) for level in levels
             if mean['FT-SMC + DSF', gusts, level][0] < mean['FT-SMC', gusts, level][0]]
    faster = [(level, gusts) for gusts in (False, True) for level in levels
              if mean['FT-SMC + DSF', gusts, level][1] < mean['FT-SMC', gusts, level][1]]
    total = 2 * len(levels)
    unit = mean['FT-SMC', False, 1.0][2], mean['FT-SMC + DSF', False, 1.0][2]
    verdict = (
        f'**{verdicts.share_claim(len(lower), total)} under noise: DSF has the lower J in '
        f'{len(lower)} of {total} cells and settles faster in {len(faster)} of {total}.** '
        f'Noise level 1 is {base["x"] * 100:g} cm on position, '
        f'{base["vx"] * 100:g} cm/s on velocity, {base["roll"] * 1000:g} mrad on '
        f'the angles and {base["roll_rate"] * 1000:g} mrad/s on the rates (std); gusts '
        f'{r["gust_std"]:g} N std in x and y, tau {r["gust_tau"]:g} s; each cell is the mean '
        f'of {r["seeds"]} seeds. '
        f'Delaying a noisy signal filters nothing: at level 1 the fed-back x differs from the '
        f'true x it stands for by {unit[0] * 1000:.1f} mm (std) without DSF and '
        f'{unit[1] * 1000:.1f} mm with it, the noise itself. What DSF changes is the loop '
        '(less damping on the position surfaces, as in claim 3), and the numbers say whether '
        'that survives noise: it does where J stays lower.')
    header = ['noise level', 'gusts', 'J FT-SMC', 'J DSF', 'settling FT-SMC [s]',
              'settling DSF [s]', 'fed-back x error std [mm] FT-SMC / DSF']
    return verdict + '\n\n' + render_table(header, rows, markdown=True)


def _fault_kinds(figures_dir: Path, config: ModelConfig) -> dict:
    base = load_scenario('paper_fig4_ftsmc')
    kinds = {**{kind: (kind, fault) for kind, fault in FAULT_KINDS.items()},
             'stuck_permanent': ('stuck for good', PERMANENT_STUCK)}
    flights = []
    for kind, (label, fault) in kinds.items():
        series = []
        for law in LAWS:
            scenario = dataclasses.replace(base, name=f'{kind} ({law})', faults=(fault,),
                                           controller=parse_controller(law, 'reproduce'))
            with np.errstate(all='ignore'):
                result = simulate(scenario, config)
            metrics = result_metrics(result)
            flights.append({'label': label, 'law': law,
                            'failures': list(tracking_failures(result, metrics)),
                            'kept': _heading_and_altitude(metrics), 'metrics': metrics,
                            'cost': transient_cost(result)})
            series.append((law, result))
        if kind in FAULT_KINDS:
            figures.figure_rotor_fault(
                series, fault.rotor, figures_dir / f'fault_kind_{kind}.png',
                f'{kind} fault on rotor {fault.rotor}: {_describe(fault)}')
    return {'kinds': {label: fault for label, fault in kinds.values()}, 'flights': flights,
            'stuck': kinds['stuck_permanent'][0]}


def _fault_kinds_text(r: dict) -> str:
    rows, outcome, kept = [], {}, {}
    for flight in r['flights']:
        label, law, metrics = flight['label'], flight['law'], flight['metrics']
        failures = flight['failures']
        outcome[label, law] = f'no ({", ".join(failures)})' if failures else 'tracks'
        kept[label, law] = flight['kept']
        settle = max(metrics.axes['x'].settling_time, metrics.axes['y'].settling_time)
        rows.append([label, law, outcome[label, law], f'{settle:.2f}',
                     f'{metrics.axes["z"].max_deviation:.3f}',
                     f'{metrics.axes["yaw"].max_deviation:.2f}',
                     f'{metrics.max_tilt_deg:.1f}', f'{flight["cost"]:.2f}'])
    kinds, stuck = r['kinds'], r['stuck']
    labels = list(kinds)
    lost = [label for label in labels if all(outcome[label, law] != 'tracks' for law in LAWS)]
    only_active = [label for label in labels if outcome[label, 'aftsmc'] == 'tracks'
                   and outcome[label, 'ftsmc'] != 'tracks']
    text = (
        'Each kind on rotor 1 of the Fig. 4 step, flown by the passive and the active FT-SMC: '
        + '; '.join(f'{label}: {_describe(fault)}' for label, fault in kinds.items()) + '. '
        + (f'Neither law tracks through: {", ".join(lost)} (why: the table\'s third '
           'column). ' if lost else 'Both laws track through every kind. ')
        + (f'Only the active law tracks through: {", ".join(only_active)}. ' if only_active
           else 'Knowing the fault never decides tracking here. ')
        + 'The mixer lets yaw give way first (its saturation policy), so a rotor stuck away '
        'from its command can spin the vehicle while the other three keep it upright and '
        f'aloft; stuck for good, {_kept_words(kept[stuck, "ftsmc"], "the passive law")} and '
        f'{_kept_words(kept[stuck, "aftsmc"], "the active law, told of the stuck thrust,")}.')
    header = ['fault', 'law', 'tracks', 'settling x/y [s]', 'altitude dip [m]',
              'yaw peak [rad]', 'max tilt [deg]', 'J']
    return text + '\n\n' + render_table(header, rows, markdown=True)


def _heading_and_altitude(metrics) -> tuple[bool, bool]:
    """(kept the heading, kept the altitude): within the tracking criterion's yaw and
    altitude limits."""
    return (metrics.axes['yaw'].max_deviation < YAW_LIMIT,
            metrics.axes['z'].max_deviation < ALTITUDE_LIMIT)


def _kept_words(kept: tuple[bool, bool], who: str) -> str:
    heading, altitude = kept
    both = {(True, True): 'keeps the heading and the altitude',
            (False, True): 'keeps the altitude but not the heading',
            (True, False): 'keeps the heading but not the altitude',
            (False, False): 'keeps neither the heading nor the altitude'}
    return f'{who} {both[heading, altitude]}'


def _describe(fault: Fault) -> str:
    until = '' if fault.end is None else f' to {fault.end:g} s'
    what = {'loe': lambda: f'k = {fault.k:g}',
            'ramp': lambda: f'k falls to {fault.k:g} over {fault.ramp:g} s',
            'intermittent': lambda: f'k = {fault.k:g} for {fault.duty:.0%} of every '
                                    f'{fault.period:g} s',
            'stuck': lambda: f'{fault.thrust:g} N whatever is commanded'}[fault.kind]()
    return f'{what}, from {fault.start:g} s{until}'


def _wind(config: ModelConfig) -> dict:
    hover = dataclasses.replace(load_scenario('nominal'), name='steady wind, hover',
                                duration=WIND_HOVER, reference=Reference(),
                                disturbance=Disturbance(force=(WIND, 0.0, 0.0)))
    step = load_scenario('paper_fig4_ftsmc')
    flights = []
    for ki in WIND_KI:
        law = parse_controller({'name': 'ftsmc', 'params': {'x': {'ki': ki}, 'y': {'ki': ki}}},
                               'reproduce')
        held = simulate(hover.with_controller(law), config)
        paper = simulate(step.with_controller(law), config)
        windy = simulate(dataclasses.replace(step, disturbance=hover.disturbance)
                         .with_controller(law), config)
        flights.append({'ki': ki, 'offset': float(abs(held.state[-1, X])),
                        'windy_final_x': result_metrics(windy).axes['x'].final_error,
                        'metrics': result_metrics(paper), 'cost': transient_cost(paper)})
    gains = parse_controller('ftsmc', 'reproduce').params.x
    predicted = WIND / config.vehicle.mass / (gains.switch_gain * gains.lam / gains.boundary)
    return {'flights': flights, 'predicted': predicted, 'wind': WIND, 'hover_time': WIND_HOVER}


def _wind_text(r: dict) -> str:
    wind, flights = r['wind'], r['flights']
    rows = [[f'{f["ki"]:g}', f'{f["offset"]:.3f}', f'{f["windy_final_x"]:.3f}',
             f'{f["metrics"].axes["x"].settling_time:.2f} / '
             f'{f["metrics"].axes["y"].settling_time:.2f}',
             f'{f["metrics"].axes["x"].overshoot:.2f} / {f["metrics"].axes["y"].overshoot:.2f}',
             f'{f["cost"]:.2f}'] for f in flights]
    offsets = {f['ki']: f['offset'] for f in flights}
    best = min((ki for ki in offsets if ki > 0), key=lambda ki: offsets[ki])
    text = (
        f'Our FT-SMC gains have no integral action on x and y (ki = 0 in '
        f'`msg_configs/controllers/ftsmc.yaml`), so a constant {wind:g} N along x leaves the '
        f'hovering vehicle {offsets[0.0]:.3f} m downwind after {r["hover_time"]:g} s (inside '
        f'the boundary layer the surface balances F/m: e = (F/m) rho / (K lam) = '
        f'{r["predicted"]:.3f} m). The remedy is a controller option, the x/y integral with the '
        f'existing anti-windup (it runs only inside the boundary layer and is clamped): '
        f'`controller: {{name: ftsmc, params: {{x: {{ki: {best:g}}}, y: {{ki: {best:g}}}}}}}`, '
        f'as in `msg_configs/scenarios/steady_wind_integral.yaml` (the ki of least hover '
        f'offset among {", ".join(f"{ki:g}" for ki in offsets if ki > 0)}: chosen on the '
        f'windy hover it is judged on). It brings the hover offset to '
        f'{offsets[best]:.3f} m; its cost on the paper\'s step (no wind) is in the last three '
        'columns. The paper\'s scenarios keep their gains.')
    header = ['x/y ki [1/s^2]', f'hover offset, {wind:g} N [m]',
              f'Fig. 4 final x error, {wind:g} N [m]', 'Fig. 4 settling x / y [s]',
              'Fig. 4 overshoot x / y [%]', 'Fig. 4 J']
    return text + '\n\n' + render_table(header, rows, markdown=True)
