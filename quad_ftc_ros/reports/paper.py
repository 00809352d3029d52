"""The paper section of docs/REPRODUCTION.md: the paper scenarios' metrics from their bags, the
paper's three claims, the Table I search, the same delay on every state and the fault
envelope; measured (``measure_paper``) and rendered from the numbers (``render_paper``)
apart (reports.reproduction)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from quad_ftc_ros.bags.reader import read_bag
from quad_ftc_ros.campaigns.sweeps import (
    delay_search,
    ENVELOPE_STEP,
    fault_envelope,
    k_grid,
    physical_bound,
    uniform_delay_curve,
)
from quad_ftc_ros.core.closed_loop import simulate
from quad_ftc_ros.core.scenario import load_scenario, PAPER_SCENARIOS
from quad_ftc_ros.evaluation.criteria import (
    ALTITUDE_LIMIT,
    FINAL_ERROR_LIMIT,
    TILT_LIMIT_DEG,
    transient_cost,
    YAW_LIMIT,
)
from quad_ftc_ros.evaluation.metrics import bag_metrics, RunMetrics
from quad_ftc_ros.reports import figures, verdicts
from quad_ftc_ros.reports.tables import (
    DELAY_SEARCH_HEADER,
    delay_search_rows,
    ENVELOPE_HEADER,
    envelope_rows,
    render_table,
)

UNIFORM_DELAYS = [0.0, 0.01, 0.02, 0.03, 0.04, 0.05, 0.06, 0.07, 0.08, 0.1]


def _metrics_rows(metrics: dict[str, RunMetrics], costs: dict[str, float]) -> list[list[str]]:
    rows = []
    for name, m in metrics.items():
        x, y, z = m.axes['x'], m.axes['y'], m.axes['z']
        rows.append([f'`{name}`', f'{x.settling_time:.2f} / {y.settling_time:.2f}',
                     f'{x.overshoot:.2f} / {y.overshoot:.2f}', f'{x.iae:.2f} / {y.iae:.2f}',
                     f'{x.final_error:.1e} / {y.final_error:.1e}', f'{z.max_deviation:.3f}',
                     f'{m.max_tilt_deg:.1f}', f'{m.effort_integral[0]:.0f}',
                     f'{m.saturation_time:.2f}', f'{costs[name]:.2f}'])
    return rows


METRICS_HEADER = ['scenario', 'settling 2 % x / y [s]', 'overshoot x / y [%]', 'IAE x / y [m s]',
                  'final error x / y [m]', 'max abs(z - z_d) [m]', 'max tilt [deg]',
                  'integral U1^2 dt [N^2 s]', 'time in saturation [s]', 'J']


def _first_degrading(curve, factor: float = 1.1) -> float | None:
    worse = [d for d, c in zip(curve.delays, curve.costs) if not c <= factor * curve.costs[0]]
    return float(worse[0]) if worse else None


def _last_harmless(curve, factor: float = 1.1) -> float:
    """The largest delay before the first whose cost exceeds ``factor`` times the cost at 0."""
    first_bad = _first_degrading(curve, factor)
    good = [d for d in curve.delays if first_bad is None or d < first_bad]
    return float(good[-1])


WEAK = 0.005    # a curve whose cost varies by less than 0.5 % does not define its optimum


def _search_summary(curves) -> str:
    """Where the search agrees with Table I and where it does not, from the curves."""
    def spread(curve):
        finite = curve.costs[np.isfinite(curve.costs)]
        near = finite[finite < 2 * finite.min()]
        return (near.max() - near.min()) / near.min()

    same = [c.state for c in curves if abs(c.optimum - c.base_delay) < 1e-9]
    weak = [c.state for c in curves if c.state not in same and spread(c) < WEAK]
    differ = [f'{c.state} ({c.optimum:g} s against {c.base_delay:g} s, J '
              f'{c.cost_at(c.base_delay):.2f} against {c.costs.min():.2f})'
              for c in curves if c.state not in same and c.state not in weak]
    shaped = [c.state for c in curves if c.shape == 'improves, then deteriorates']
    parts = [f'The search optimum equals Table I for: {", ".join(same) or "none"}.']
    if weak:
        parts.append(f'For {", ".join(weak)} the cost varies by less than {WEAK:.1%} over the '
                     'grid, so the optimum is weakly defined.')
    if differ:
        parts.append(f'It differs for {"; ".join(differ)}.')
    parts.append(f'The "improves, then deteriorates" shape appears for: '
                 f'{", ".join(shaped) or "none"}.')
    return ' '.join(parts)


def _envelope_summary(envelopes) -> str:
    """How DSF changes the fault envelope, rotor by rotor, from the numbers."""
    plain, dsf = envelopes['paper_fig4_ftsmc'], envelopes['paper_fig4_dsf']
    worse = [r for r in plain if dsf[r] > plain[r] + 1e-9]
    better = [r for r in plain if dsf[r] < plain[r] - 1e-9]
    if not worse and not better:
        return 'With the Table I delays the envelope is the same on every rotor.'
    words = []
    if worse:
        words.append(f'needs a stronger rotor (higher k) on rotor(s) {", ".join(map(str, worse))}')
    if better:
        words.append(f'tolerates a weaker one on rotor(s) {", ".join(map(str, better))}')
    return (f'With the Table I delays the controller {" and ".join(words)}: DSF buys its faster '
            'transient with a slightly smaller fault margin.' if worse and not better else
            f'With the Table I delays the controller {" and ".join(words)}.')


FIGURES = {'fig4': 'fig4_ftsmc_vs_dsf.png', 'fig4_all': 'fig4_all_scenarios.png',
           'fig5': 'fig5_ftsmc_vs_dsf.png', 'thrusts': 'thrusts_paper_fig4_dsf.png',
           'delayed': 'delays_paper_fig4_dsf.png', 'search': 'delay_search.png',
           'uniform': 'uniform_delay.png'}


def measure_paper(bag_dir: Path, figures_dir: Path, config) -> dict:
    """The paper section's numbers: the four paper scenarios' metrics from their bags in
    ``bag_dir`` (one folder per scenario of PAPER_SCENARIOS, recorded by the graph), the Table I
    search, the uniform delay and the fault envelopes (in process); its figures drawn into
    ``figures_dir``."""
    bags = {name: read_bag(bag_dir / name) for name in PAPER_SCENARIOS}
    metrics = {name: bag_metrics(bag, config) for name, bag in bags.items()}
    costs = {name: transient_cost(simulate(load_scenario(name), config)) for name in bags}
    figures.figure_4([bags['paper_fig4_ftsmc'], bags['paper_fig4_dsf']],
                     figures_dir / FIGURES['fig4'])
    figures.figure_4(list(bags.values()), figures_dir / FIGURES['fig4_all'])
    figures.figure_5([bags['paper_fig4_ftsmc'], bags['paper_fig4_dsf']],
                     figures_dir / FIGURES['fig5'])
    figures.figure_thrusts(bags['paper_fig4_dsf'], figures_dir / FIGURES['thrusts'])
    figures.figure_delays(bags['paper_fig4_dsf'], figures_dir / FIGURES['delayed'])

    print('Table I search (in process)', flush=True)
    dsf = load_scenario('paper_fig4_dsf')
    curves = delay_search(dsf, config=config)
    figures.figure_delay_search(curves, figures_dir / FIGURES['search'])
    paper = load_scenario('paper_fig4_ftsmc')
    uniform = uniform_delay_curve(paper, UNIFORM_DELAYS, config=config)
    figures.figure_uniform_delay(uniform, figures_dir / FIGURES['uniform'])

    print('fault envelopes (in process)', flush=True)
    ks = k_grid()
    envelopes = {name: fault_envelope(load_scenario(name), ks=ks, config=config)
                 for name in ('paper_fig4_ftsmc', 'paper_fig4_dsf')}
    fault = paper.faults[0]
    return {'metrics': metrics, 'costs': costs, 'curves': curves, 'uniform': uniform,
            'envelopes': envelopes, 'bound': physical_bound(config), 'bag_dir': str(bag_dir),
            'fault': {'rotor': fault.rotor, 'k': fault.k, 'start': fault.start},
            'target': [paper.reference.x, paper.reference.y],
            'control_rate': paper.control_rate,
            'integration_rate': paper.control_rate * config.substeps,
            'limits': {'final_error': FINAL_ERROR_LIMIT, 'altitude': ALTITUDE_LIMIT,
                       'yaw': YAW_LIMIT, 'tilt_deg': TILT_LIMIT_DEG},
            'envelope_step': ENVELOPE_STEP}


def render_paper(r: dict, drawn: set[str]) -> str:
    """The paper section from its numbers (``measure_paper``, plus the refresh's ``minutes``
    and ``cores``); ``drawn``: the figure files it has."""
    metrics, costs, curves, uniform = r['metrics'], r['costs'], r['curves'], r['uniform']
    envelopes, bound, bag_dir, minutes = r['envelopes'], r['bound'], r['bag_dir'], r['minutes']
    rel = {key: f'figures/{name}' for key, name in FIGURES.items() if name in drawn}
    FINAL_ERROR_LIMIT, ALTITUDE_LIMIT = r['limits']['final_error'], r['limits']['altitude']
    YAW_LIMIT, TILT_LIMIT_DEG = r['limits']['yaw'], r['limits']['tilt_deg']
    nominal, ftsmc = metrics['nominal'], metrics['paper_fig4_ftsmc']
    dsf, inferior = metrics['paper_fig4_dsf'], metrics['delayed_inferior']
    by_state = {c.state: c for c in curves}
    fault = r['fault']
    the_fault = f'rotor {fault["rotor"]} at k = {fault["k"]:g} from t = {fault["start"]:g} s'
    target = ', '.join(f'{v:g} m' for v in r['target'])
    min_k = {name: max(env.values()) for name, env in envelopes.items()}   # the worst rotor

    def settle(m):
        return max(m.axes['x'].settling_time, m.axes['y'].settling_time)

    def overshoot(m):
        return max(m.axes['x'].overshoot, m.axes['y'].overshoot)

    # Claim 1: tracking under the LOE fault.
    verdict1 = verdicts.tracking_claim(
        settle(ftsmc), [ftsmc.axes['x'].final_error, ftsmc.axes['y'].final_error],
        FINAL_ERROR_LIMIT)
    margin = min_k['paper_fig4_ftsmc'] - bound
    claim1 = (
        f'**{verdict1}.** With {the_fault}, x '
        f'and y settle within {settle(ftsmc):.2f} s (healthy: {settle(nominal):.2f} s), end '
        f'{max(ftsmc.axes["x"].final_error, ftsmc.axes["y"].final_error):.1e} m from the '
        f'target, and the altitude moves by at most {ftsmc.axes["z"].max_deviation:.3f} m '
        f'(healthy: {nominal.axes["z"].max_deviation:.3f} m). Swept rotor by rotor, the '
        f'passive FT-SMC tracks down to k = '
        f'{", ".join(f"{k:.2f}" for k in envelopes["paper_fig4_ftsmc"].values())} '
        f'(rotors 1-4) against the physical bound (m g / 4) / F_max = {bound:.3f}: within '
        f'{margin:.3f} of what the thrust limit allows.')

    # Claim 2: delays degrade the FT-SMC.
    degrading = _first_degrading(uniform)
    harmless = _last_harmless(uniform)
    unstable = [d for d, c in zip(uniform.delays, uniform.costs) if not c < 10 * uniform.costs[0]]
    verdict2 = verdicts.delay_claim(costs['paper_fig4_ftsmc'], costs['delayed_inferior'],
                                    harmless)
    claim2 = (
        f'**{verdict2}.** Twice the Table I '
        f'delays (`delayed_inferior`) raise J from '
        f'{costs["paper_fig4_ftsmc"]:.2f} to {costs["delayed_inferior"]:.2f}, the overshoot '
        f'from {overshoot(ftsmc):.2f} % to {overshoot(inferior):.2f} % and the peak tilt from '
        f'{ftsmc.max_tilt_deg:.1f} deg to {inferior.max_tilt_deg:.1f} deg. The same latency on '
        f'every state (plain sensor delay, no DSF) keeps J within 10 % of its undelayed value '
        f'up to {harmless * 1000:.0f} ms (J {uniform.costs[0]:.2f} at 0, '
        f'{uniform.cost_at(0.03):.2f} at 30 ms), costs more than 10 % extra from '
        f'{(degrading or math.nan) * 1000:.0f} ms'
        + (f' and makes the loop oscillate (J > 10 x) from {unstable[0] * 1000:.0f} ms'
           if unstable else '') + '.')

    # Claim 3: Table I delays improve the transient over the undelayed FT-SMC.
    verdict3 = verdicts.dsf_claim(costs['paper_fig4_dsf'], costs['paper_fig4_ftsmc'],
                                  settle(dsf), settle(ftsmc), overshoot(dsf), overshoot(ftsmc),
                                  dsf.max_tilt_deg, ftsmc.max_tilt_deg)
    claim3 = (
        f'**{verdict3}.** With '
        f'Table I delays x and y settle in '
        f'{dsf.axes["x"].settling_time:.2f} s / {dsf.axes["y"].settling_time:.2f} s instead of '
        f'{ftsmc.axes["x"].settling_time:.2f} s / {ftsmc.axes["y"].settling_time:.2f} s, and J '
        f'goes from {costs["paper_fig4_ftsmc"]:.2f} to {costs["paper_fig4_dsf"]:.2f}; the '
        f'overshoot from {overshoot(ftsmc):.2f} % to {overshoot(dsf):.2f} %, the peak tilt '
        f'from {ftsmc.max_tilt_deg:.1f} deg to {dsf.max_tilt_deg:.1f} deg. The search (below) '
        f'puts the x and y optima at {by_state["x"].optimum:g} s and {by_state["y"].optimum:g} '
        f's against Table I\'s {by_state["x"].base_delay:g} s and '
        f'{by_state["y"].base_delay:g} s, '
        + ('with the paper\'s "improves, then deteriorates" shape on both.'
           if all(by_state[s].shape == 'improves, then deteriorates' for s in ('x', 'y')) else
           f'shaped "{by_state["x"].shape}" (x) and "{by_state["y"].shape}" (y).')
        + ' Why a delay can help: a delayed position error is '
        'e(t - tau) = e(t) - tau de/dt + ..., so S = de + lam e(t - tau) ~ (1 - lam tau) de + '
        'lam e: the delay lowers the damping of the position surfaces of a controller tuned '
        'on the safe side, which speeds the response. The same could be had by retuning '
        'lam and K; the gains here are ours (`msg_configs/controllers/ftsmc.yaml`), since the '
        'paper '
        'gives none. They were set by hand on the paper\'s step, the runs they are judged on '
        'here: no run of this page is held out from their choice.')

    search_rows = delay_search_rows(curves)
    uniform_rows = [[f'{d * 1000:.0f}', f'{c:.2f}'] for d, c in zip(uniform.delays,
                                                                       uniform.costs)]
    sections = [
        '# Reproducing the paper',
        f'Measured by `quad-ftc reproduce` (one command; this run took {minutes:.1f} min on '
        f'{r["cores"]} cores): it '
        'records the four paper scenarios through the ROS 2 graph, repeats the Table I search, '
        'the fault envelope, the control-law comparison and the robustness studies with the '
        'in-process loop, runs the bundled campaigns on Dask, flies the paper\'s scenarios on '
        'the rig\'s simulated sensors, and saves every number this page states, with the '
        'data of every figure, in `docs/results/` (one JSON file per section). '
        '`quad-ftc report` renders this page and its figures from those files alone, in '
        'seconds; every verdict is computed there from the numbers it states, and a test '
        'requires this page to be that render, byte for byte. '
        f'Bags of this run: `{bag_dir}` (not kept in git).',
        'Vehicle OS4 (`msg_configs/vehicles/os4.yaml`), gains '
        '`msg_configs/controllers/ftsmc.yaml`, '
        f'control {r["control_rate"]:g} Hz, RK4 at '
        f'{r["integration_rate"] / 1000:g} kHz. The fault of the Fig. 4 '
        f'scenarios: {the_fault}. Cost of a transient: J = ITAE_x + ITAE_y + ITAE_z + 100 '
        'integral(roll^2 + pitch^2) dt (`quad_ftc_ros/evaluation/criteria.py`).',
        '## The paper\'s claims, as measured',
        '1. *SMC holds tracking under loss-of-effectiveness faults.* ' + claim1,
        '2. *Delayed feedback degrades it.* ' + claim2,
        '3. *The Table I delays improve the transient over the undelayed FT-SMC (Fig. 4, 5).* '
        + claim3,
        '## Metrics of the four paper scenarios (from their bags)',
        render_table(METRICS_HEADER, _metrics_rows(metrics, costs), markdown=True),
        '## Fig. 4: FT-SMC against FT-SMC + DSF',
        f'![Fig. 4]({rel["fig4"]})',
        f'All four scenarios: ![Fig. 4, all]({rel["fig4_all"]})',
        '## Fig. 5: control efforts',
        f'![Fig. 5]({rel["fig5"]})',
        '## Rotor thrusts and the delayed feedback (DSF scenario)',
        f'![thrusts]({rel["thrusts"]})',
        f'![delays]({rel["delayed"]})',
        '## The Table I search',
        'One state\'s delay varied over whole control periods, every other state at its Table I '
        'delay, on `paper_fig4_dsf` (the fault included).',
        render_table(DELAY_SEARCH_HEADER, search_rows, markdown=True),
        f'![delay search]({rel["search"]})',
        _search_summary(curves),
        '## The same delay on every state',
        render_table(['delay on every state [ms]', 'J'], uniform_rows, markdown=True),
        f'![uniform delay]({rel["uniform"]})',
        '## Fault envelope',
        f'The smallest k (step {r["envelope_step"]:g}) at which a single weak rotor still '
        'tracks the '
        f'{{{target}}} step, the fault starting at t = {fault["start"]:g} s. Tracks: the '
        'state '
        'stays finite, x '
        f'and y end within {FINAL_ERROR_LIMIT:g} m and settle, altitude within '
        f'{ALTITUDE_LIMIT:g} m, yaw within {YAW_LIMIT:g} rad, tilt below {TILT_LIMIT_DEG:g} '
        'deg. Physical bound: at hover each rotor must give m g / 4, so k >= (m g / 4) / '
        'F_max.',
        render_table(['scenario', *ENVELOPE_HEADER], envelope_rows(envelopes, bound),
                     markdown=True),
        _envelope_summary(envelopes),
    ]
    return '\n\n'.join(sections) + '\n'
