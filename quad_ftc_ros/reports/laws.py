"""The control-law section of docs/REPRODUCTION.md: the paper's scenarios and a fault at hover
flown by every built-in law, their fault envelopes, and the measured verdict on active against
passive fault tolerance."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from quad_ftc_ros.campaigns import laws
from quad_ftc_ros.campaigns.laws import LawRun
from quad_ftc_ros.core.controllers.registry import parse_controller
from quad_ftc_ros.core.scenario import load_scenario, PAPER_SCENARIOS
from quad_ftc_ros.core.vehicle import ModelConfig
from quad_ftc_ros.evaluation.metrics import RECOVERY_BAND
from quad_ftc_ros.reports import figures, verdicts
from quad_ftc_ros.reports.tables import (
    COMPARISON_HEADER,
    comparison_rows,
    ENVELOPE_HEADER,
    envelope_rows,
    render_table,
)

SCENARIOS = (*PAPER_SCENARIOS, laws.HOVER_FAULT)
FIGURED = ('paper_fig4_dsf', 'paper_fig4_ftsmc', laws.HOVER_FAULT)   # drawn, law by law


def measure_laws(figures_dir: Path, config: ModelConfig, ftsmc_envelope: dict[int, float],
                 bound: float) -> dict:
    """Fly the comparison and the envelopes, draw its figures into ``figures_dir``; the
    numbers. ``ftsmc_envelope``: the passive law's, already swept on paper_fig4_ftsmc."""
    print('control laws compared (in process)', flush=True)
    runs = laws.fly_laws(laws.LAWS, SCENARIOS, config)
    by = {(run.law, run.scenario): run for run in runs}
    envelopes = {'ftsmc': ftsmc_envelope, **laws.envelopes_by_law(
        [law for law in laws.LAWS if law != 'ftsmc'], config=config)}
    for name in FIGURED:
        series = [(law, by[law, name].result.t, by[law, name].result.state)
                  for law in laws.LAWS]
        panels = figures.FAULT_PANELS if name == laws.HOVER_FAULT else figures.FIG4_PANELS
        figures.figure_states(series, figures_dir / f'laws_{name}.png',
                              f'{name}: the control laws', panels)
    fault = load_scenario(laws.HOVER_FAULT).faults[0]
    return {'runs': [dataclasses.replace(run, result=None) for run in runs],
            'envelopes': envelopes, 'bound': bound, 'recovery_band': RECOVERY_BAND,
            'told': parse_controller('aftsmc', 'report').params.detection_delay,
            'hover_fault': {'rotor': fault.rotor, 'k': fault.k, 'start': fault.start}}


def render_laws(r: dict, drawn: set[str]) -> str:
    """The control-law section from its numbers (``measure_laws``)."""
    runs, envelopes, bound, fault = r['runs'], r['envelopes'], r['bound'], r['hover_fault']
    by = {(run.law, run.scenario): run for run in runs}
    links = [f'![{name}](figures/laws_{name}.png)' for name in FIGURED
             if f'laws_{name}.png' in drawn]
    return '\n\n'.join([
        '## Control laws compared',
        'The same scenarios flown by the three built-in laws (docs/CONTROLLERS.md): `ftsmc`, '
        'the paper\'s passive FT-SMC; `lqr`, LQR on the hover model; `aftsmc`, the active '
        f'FT-SMC, told of the fault {r["told"] * 1e3:g} ms after it acts '
        '(`detection_delay`). In process, each '
        'law with its default parameters (`msg_configs/controllers/`); `hover_fault` is the '
        f'fault alone: hovering, rotor {fault["rotor"]} at k = {fault["k"]:g} from t = '
        f'{fault["start"]:g} s. Altitude dip: max |z - z_d|. '
        'Attitude peak: max |roll|, |pitch| after the fault starts (the Fig. 4 scenarios '
        'include the step\'s own tilt). Recovery: from the fault until x, y and z stay within '
        f'{r["recovery_band"] * 100:g} cm of the reference.',
        render_table(COMPARISON_HEADER, comparison_rows(runs), markdown=True),
        *links,
        'Fault envelope per law (smallest k per rotor that still tracks, as above, on '
        '`paper_fig4_ftsmc`):',
        render_table(['law', *ENVELOPE_HEADER],
                     envelope_rows(envelopes, bound), markdown=True),
        _verdict(by, envelopes, bound, r['recovery_band']),
    ])


def _verdict(by: dict[tuple[str, str], LawRun], envelopes, bound: float,
             recovery_band: float) -> str:
    """Active against passive, and the LQR baseline, in sentences from the numbers."""
    hover_a, hover_p = by['aftsmc', laws.HOVER_FAULT], by['ftsmc', laws.HOVER_FAULT]

    def dip(run: LawRun) -> float:
        return run.metrics.axes['z'].max_deviation

    faulty = [name for name in PAPER_SCENARIOS if name != 'nominal']
    lower_dip = [n for n in faulty if dip(by['aftsmc', n]) < dip(by['ftsmc', n])]
    lower_cost = [n for n in faulty if by['aftsmc', n].cost < by['ftsmc', n].cost]
    active, passive = envelopes['aftsmc'], envelopes['ftsmc']
    wider = any(active[r] < passive[r] - 1e-9 for r in passive)
    shift = max(abs(active[r] - passive[r]) for r in passive)
    dips = ', '.join(f'`{n}` {dip(by["aftsmc", n]):.3f} m against {dip(by["ftsmc", n]):.3f} m'
                     for n in faulty)
    won = verdicts.active_wins_transient((dip(hover_a), dip(hover_p)),
                                         (hover_a.recovery_time, hover_p.recovery_time),
                                         (hover_a.attitude_peak_deg, hover_p.attitude_peak_deg))
    winner = verdicts.transient_words(won)
    envelope_words = verdicts.envelope_change(active, passive)
    knowing_buys = verdicts.what_knowing_buys(won, wider)
    lqr = by['lqr', 'paper_fig4_ftsmc']
    lqr_healthy, ftsmc_healthy = by['lqr', 'nominal'], by['ftsmc', 'nominal']
    lqr_dsf, lqr_inferior = by['lqr', 'paper_fig4_dsf'], by['lqr', 'delayed_inferior']
    return '\n\n'.join([
        f'**Active against passive: {winner}; '
        f'the envelope moves by at most {shift:.2f} in k.** '
        f'At hover, rotor 1 at k = 0.7: altitude dip {dip(hover_a):.3f} m against '
        f'{dip(hover_p):.3f} m, attitude peak {hover_a.attitude_peak_deg:.2f} deg against '
        f'{hover_p.attitude_peak_deg:.2f} deg, recovery within '
        f'{recovery_band * 100:g} cm in {hover_a.recovery_time:.2f} s against '
        f'{hover_p.recovery_time:.2f} s. On the Fig. 4 fault the active law has the smaller '
        f'altitude dip in {len(lower_dip)} of {len(faulty)} faulty paper scenarios '
        f'({dips}) '
        f'and the lower J in {len(lower_cost)} of {len(faulty)}. Its envelope '
        f'({", ".join(f"{active[r]:.2f}" for r in (1, 2, 3, 4))}, rotors 1-4) against the '
        f'passive law\'s ({", ".join(f"{passive[r]:.2f}" for r in (1, 2, 3, 4))}) '
        f'{envelope_words}: the passive FT-SMC already reaches within '
        f'{max(passive.values()) - bound:.3f} of the physical bound {bound:.3f}, so knowing the '
        f'fault buys {knowing_buys}.',
        f'**LQR baseline:** on the healthy step it settles in '
        f'{lqr_healthy.metrics.axes["x"].settling_time:.2f} s (FT-SMC '
        f'{ftsmc_healthy.metrics.axes["x"].settling_time:.2f} s), but under the Fig. 4 '
        f'fault it keeps a steady offset of {lqr.metrics.axes["x"].final_error:.2f} m in x '
        f'(no integral action), so it tracks only down to k = '
        f'{max(envelopes["lqr"].values()):.2f}. With the Table I delays '
        f'{verdicts.still_tracks(lqr_dsf.tracks, lqr.tracks)} (J {lqr_dsf.cost:.2f}); at '
        f'twice Table I {verdicts.still_tracks(lqr_inferior.tracks, lqr.tracks)} (J '
        f'{lqr_inferior.cost:.2f}).',
    ])
