"""The section "On PX4 flight logs (RflyMAD)": the fault estimators on logs of a real autopilot
(data/rflymad), and what the logs' hover tells of the vehicle. Measured by
``measure_flight_logs`` (each shipped HIL log imported, ``mm`` and ``ekf`` run over it by
evaluation.flight_fdi, the vehicle identified from each hover by evaluation.identify), rendered
by ``render_flight_logs`` from those numbers alone."""

from __future__ import annotations

import dataclasses
from pathlib import Path
import tempfile
import time

import numpy as np

from quad_ftc_ros.bags.flight_log import import_log, read_log_of
from quad_ftc_ros.bags.reader import read_bag
from quad_ftc_ros.core.estimators.base import KIND_NAMES
from quad_ftc_ros.core.estimators.registry import parse_estimator
from quad_ftc_ros.core.scenario import load_scenario
from quad_ftc_ros.core.state_estimators.registry import parse_state_estimator
from quad_ftc_ros.core.vehicle import load_model_config
from quad_ftc_ros.evaluation import flight_fdi, flight_response
from quad_ftc_ros.evaluation.flight_state import PoseStream, run_on_log
from quad_ftc_ros.evaluation.identify import identify
from quad_ftc_ros.reports.tables import render_table
from quad_ftc_ros.reports.verdicts import share_claim

VEHICLE = 'rflymad_x450'
ESTIMATORS = ('mm', 'ekf')
LOGS = 'data/rflymad'
FAST_ENOUGH = 10.0      # [s] import + fdi of one 22 s log, asked
SIL_LOG = 'sil_hover_motor1_k0.4.ulg'       # the one with the simulator's ground truth
POSE_STREAM = PoseStream()                  # the motion capture made from it
STATE_RATE = 250.0                          # [Hz] the state estimator steps at


def logs_folder() -> Path:
    """The shipped logs (of a source checkout: measuring runs from one)."""
    return Path(__file__).resolve().parents[2] / LOGS


def measure_flight_logs() -> dict:
    """Every number the section states."""
    config = load_model_config(VEHICLE)
    vehicle = config.vehicle
    logs = sorted(logs_folder().glob('hil_*.ulg'))
    scores, seconds, identified, responses, floor_off = {}, {}, {}, {}, {}
    file_total = flight_response.simulated_response(config, 0.0).peak    # the same for every log
    with tempfile.TemporaryDirectory(prefix='quad-ftc-logs-') as tmp:
        for path in logs:
            began = time.perf_counter()
            bag_path = Path(tmp) / path.stem
            import_log(path, vehicle, bag_path)
            bag = read_bag(bag_path)
            inputs = flight_fdi.grid_inputs(bag)
            label = flight_fdi.bag_label(bag)
            scores[path.name] = {}
            for name in ESTIMATORS:
                run = flight_fdi.run_estimator(inputs, parse_estimator(name, 'report'), vehicle)
                scores[path.name][name] = dataclasses.asdict(flight_fdi.score(run, label))
                if name == 'mm':
                    seconds[path.name] = time.perf_counter() - began
            # mm again, the floor motors' commands given as what they gave (0 N)
            run = flight_fdi.run_estimator(dataclasses.replace(
                inputs, commands=flight_response.floor_given_as_none(inputs.commands, vehicle)),
                parse_estimator('mm', 'report'), vehicle)
            floor_off[path.name] = dataclasses.asdict(flight_fdi.score(run, label))
            ident = identify(path, vehicle)
            identified[path.name] = {
                'fits': [dataclasses.asdict(fit) for fit in ident.fits],
                'lag_residuals': {f'{lag * 1e3:g}': res
                                  for lag, res in ident.lag_residuals.items()},
                'lag_pinned': ident.lag_pinned, 'lag': ident.vehicle.motor_time_constant}
            responses[path.name] = measure_response(path, config, ident.vehicle, file_total)
        # mm on the vehicle the first log's hover gives
        first = identify(logs[0], vehicle).vehicle
        on_identified = {}
        for path in logs:
            bag = read_bag(Path(tmp) / path.stem)
            run = flight_fdi.run_estimator(flight_fdi.grid_inputs(bag),
                                           parse_estimator('mm', 'report'), first)
            on_identified[path.name] = dataclasses.asdict(
                flight_fdi.score(run, flight_fdi.bag_label(bag)))
    sil = logs_folder() / SIL_LOG
    own, ekf2 = run_on_log(sil, parse_state_estimator('ekf', 'report'), vehicle,
                           control_rate=STATE_RATE, stream=POSE_STREAM)
    state = {'log': SIL_LOG, 'stream': dataclasses.asdict(POSE_STREAM), 'rate': STATE_RATE,
             'ekf': dataclasses.asdict(own), 'ekf2': dataclasses.asdict(ekf2)}
    hover = load_scenario(flight_response.HOVER_SCENARIO)
    return {'scores': scores, 'seconds': seconds, 'identified': identified, 'state': state,
            'identified_from': logs[0].name, 'on_identified': on_identified,
            'responses': responses, 'floor_off': floor_off,
            'spins': [float(spin) for spin in vehicle.rotor_spin],
            'drag': {'file': vehicle.drag_coeff, 'identified': first.drag_coeff},
            'response_rules': {'onset_rate': flight_response.ONSET_RATE,
                               'slope_span': flight_response.SLOPE_SPAN,
                               'peak_span': flight_response.PEAK_SPAN,
                               'rate': flight_response.SIMULATED_RATE,
                               'scenario': flight_response.HOVER_SCENARIO,
                               'law': hover.controller.name,
                               'fails_at': flight_response.FAILS_AT,
                               'floor_window': list(flight_response.FLOOR_WINDOW)},
            'targets': {'declared_by': flight_fdi.DECLARED_BY, 'held_to': flight_fdi.HELD_TO,
                        'k_window': list(flight_fdi.K_WINDOW), 'k_max': flight_fdi.K_MAX,
                        'hover_after': flight_fdi.HOVER_AFTER}}


def measure_response(path: Path, config, identified, file_total: float) -> dict:
    """The log's turn after its fault against the simulated X450's, on the vehicle file (its
    total loss's peak: ``file_total``) and on the vehicle the log's hover gives, with motor 1
    at the label's k and at 0; and what its motors at the PWM floor gave."""
    log = read_log_of(path, config.vehicle)
    turn = flight_response.log_response(log, path.name)
    fault = flight_response.fault_of(log, path.name)
    k = float(fault['first_faulty_k'][0])

    def peaks(model, total: float) -> dict:
        label = total if k == 0.0 else flight_response.simulated_response(model, k).peak
        return {'label': label, 'total': total}

    fitted = dataclasses.replace(config, vehicle=identified)
    return {'label_k': k, 'onset': turn.after(fault['first_faulty_ns']), 'peak': turn.peak,
            'peak_after': turn.peak_after, 'file': peaks(config, file_total),
            'identified': peaks(fitted, flight_response.simulated_response(fitted, 0.0).peak),
            'floor': dataclasses.asdict(flight_response.floor_thrust(log, path.name,
                                                                     config.vehicle))}


def _ms(seconds: float) -> str:
    return '-' if seconds != seconds else f'{seconds * 1e3:.0f}'


def score_row(log: str, name: str, s: dict) -> list[str]:
    others = ', '.join(str(m) for m in s['others']) or 'none'
    return [f'`{log}`', f'`{name}`', str(s['false_alarms']), _ms(s['detection']),
            'yes' if s['held'] else 'no', others, KIND_NAMES[s['kind']],
            f'{s["k_hat"]:.2f} ({s["label_k"]:.1f})']


HEADER = ['log', 'estimator', 'false alarms in the hover', 'motor 1 declared [ms]',
          'held 130-150 ms', 'other motors declared', 'kind at 130 ms', 'k_hat 100-150 ms (label)']


def targets_text(scores: dict, t: dict) -> str:
    """The issue's four targets for ``mm`` on the logs, each met on how many."""
    runs = [by['mm'] for by in scores.values()]
    total = len(runs)
    quiet = sum(s['false_alarms'] == 0 for s in runs)
    held = sum(s['held'] for s in runs)
    low = sum(s['k_hat'] <= t['k_max'] for s in runs)
    alone = sum(not s['others'] for s in runs)
    worst_k = max(s['k_hat'] for s in runs)
    named = sorted({m for s in runs for m in s['others']})
    return '\n'.join([
        f'- No motor declared from takeoff + {t["hover_after"]:g} s to the label\'s last '
        f'healthy sample: **{share_claim(quiet, total)}** ({quiet} of {total} logs).',
        f'- Motor 1 declared by {t["declared_by"] * 1e3:.0f} ms after the label\'s first '
        f'faulty sample and held to {t["held_to"] * 1e3:.0f} ms: **{share_claim(held, total)}** '
        f'({held} of {total}).',
        f'- Its mean k_hat over {t["k_window"][0] * 1e3:.0f}-{t["k_window"][1] * 1e3:.0f} ms '
        f'at most {t["k_max"]:g}: **{share_claim(low, total)}** ({low} of {total}; at most '
        f'{worst_k:.2f}).',
        f'- No other motor declared from the last healthy sample to {t["held_to"] * 1e3:.0f} '
        f'ms: **{share_claim(alone, total)}** ({alone} of {total}'
        + (f'; declared besides: motor {", ".join(map(str, named))}' if named else '') + ').'])


def met(runs: list[dict], k_max: float) -> tuple[int, int]:
    """Of ``runs``, how many meet the k_hat target and how many isolate motor 1 alone."""
    return (sum(s['k_hat'] <= k_max for s in runs), sum(s['isolated'] for s in runs))


def identified_text(file_runs: list[dict], identified_runs: list[dict], k_max: float) -> str:
    """Whether the identified vehicle helps ``mm``: the k_hat and isolation targets met on it
    against on the vehicle file."""
    (k_file, alone_file), (k_fit, alone_fit) = (met(file_runs, k_max),
                                                met(identified_runs, k_max))
    total = len(file_runs)
    if (k_fit, alone_fit) == (k_file, alone_file):
        verdict = 'no better and no worse'
    elif k_fit >= k_file and alone_fit >= alone_file:
        verdict = 'better'
    elif k_fit <= k_file and alone_fit <= alone_file:
        verdict = 'worse'
    else:
        verdict = 'better on one target and worse on the other'
    return (f'On it `mm` is **{verdict}**: k_hat at most {k_max:g} on {k_fit} of {total} logs '
            f'({k_file} on the vehicle file), motor 1 isolated alone on {alone_fit} '
            f'({alone_file}).')


def spin_words(runs: list[dict], spins: list[float]) -> str:
    """Which way the motors declared besides the labelled one spin, against it."""
    same = other = 0
    for run in runs:
        for motor in run['others']:
            labelled = spins[run['motors'][0] - 1]
            same, other = ((same + 1, other) if spins[motor - 1] == labelled
                           else (same, other + 1))
    if not same + other:
        return 'no motor besides the labelled one'
    if not other:
        return 'only motors that spin as the labelled one'
    if not same:
        return 'only motors that spin the other way'
    return (f'{motors(same)} that {"spins" if same == 1 else "spin"} as the labelled one and '
            f'{motors(other)} that {"spins" if other == 1 else "spin"} the other way')


def motors(count: int) -> str:
    return f'{count} motor' + ('' if count == 1 else 's')


def besides_text(r: dict) -> str:
    """Which way the motors ``mm`` declares besides motor 1 spin, on the vehicle file and on
    the identified vehicle, whose rotor drags differ."""
    on_file = spin_words([by['mm'] for by in r['scores'].values()], r['spins'])
    on_fit = spin_words(list(r['on_identified'].values()), r['spins'])
    drag = r['drag']
    return (f'Besides motor 1 it declares, on the vehicle file (rotor drag Cm '
            f'{drag["file"]:.3g}), {on_file}; on the identified vehicle (Cm '
            f'{drag["identified"]:.3g}), {on_fit}'
            + (': which ones it declares besides turns with the yaw its model expects of the '
               'lost motor\'s drag.' if on_file != on_fit else '.'))


def fits_table(identified: dict) -> str:
    names = [fit['name'] for fit in next(iter(identified.values()))['fits']]
    rows = []
    for name in names:
        cells = []
        for entry in identified.values():
            fit = next(f for f in entry['fits'] if f['name'] == name)
            cells.append(f'{fit["value"]:.3g} ({fit["low"]:.3g}-{fit["high"]:.3g})')
        given = next(f for f in next(iter(identified.values()))['fits']
                     if f['name'] == name)['given']
        rows.append([name, f'{given:.3g}', *cells])
    lags = ['motor lag [ms] (least residual; pinned down?)', '-',
            *(f'{e["lag"] * 1e3:g} ({"yes" if e["lag_pinned"] else "no"})'
              for e in identified.values())]
    return render_table(['fit', 'vehicle file', *(f'`{log}`' for log in identified)],
                        [*rows, lags], markdown=True)


def times_better(own: float, reference: float) -> str:
    """How an error compares with the reference's: 'N.N x smaller', 'N.N x larger' or 'as
    large'."""
    if own == reference:
        return 'as large'
    return (f'{reference / own:.1f}x smaller' if own < reference
            else f'{own / reference:.1f}x larger')


def state_text(state: dict) -> str:
    """The inertial EKF on the SIL log against the ground truth, EKF2 beside it."""
    stream, own, ekf2 = state['stream'], state['ekf'], state['ekf2']
    rows = [[f'`{name}`', f'{e["position_rms"] * 1e3:.1f} / {e["position_peak"] * 1e3:.1f}',
             f'{e["velocity_rms"] * 1e3:.1f}',
             f'{e["attitude_rms"] * 1e3:.2f} / {e["attitude_peak"] * 1e3:.2f}',
             ', '.join(f'`{w}` {n}' for w, n in e['warned'].items()) or 'none']
            for name, e in (('ekf', own), ('EKF2 (PX4, reference)', ekf2))]
    table = render_table(['estimator', 'position RMS / peak [mm]', 'velocity RMS [mm/s]',
                          'attitude RMS / peak [mrad]', 'sensor warnings [steps]'], rows,
                         markdown=True)
    return '\n\n'.join([
        f'The inertial EKF (`ekf`, docs/STATE_ESTIMATION.md) on `{state["log"]}`\'s own IMU '
        f'(`sensor_combined`) and a pose stream made from the simulator\'s ground truth '
        f'({stream["rate"]:g} Hz, {stream["latency"] * 1e3:g} ms late, '
        f'{stream["position_noise"] * 1e3:g} mm and {stream["attitude_noise"] * 1e3:g} mrad of '
        'noise; the truth\'s position is logged at ~10 Hz and interpolated), stepped at '
        f'{state["rate"]:g} Hz, '
        'judged against the ground truth over the hover (largest axis); PX4\'s EKF2 beside it '
        'for reference (its own sensors, no motion capture).', table,
        f'Its position error is {times_better(own["position_rms"], ekf2["position_rms"])} '
        'than EKF2\'s, its attitude error '
        f'{times_better(own["attitude_rms"], ekf2["attitude_rms"])}.'])


RESPONSE_HEADER = ['log', 'label k', 'turn begins [ms]', 'peak: the log',
                   'file, label k', 'file, k = 0', 'identified, label k', 'identified, k = 0']
PARTIAL = 0.1           # a label's k from which it says a partial loss


def onset_words(responses: dict) -> str:
    """When the logs' turn begins against the label's first faulty sample."""
    onsets = [-1e3 * t['onset'] for t in responses.values()]
    if max(onsets) <= 0.0:
        return (f'the vehicle turns {-max(onsets):.0f}-{-min(onsets):.0f} ms after it')
    if min(onsets) > 0.0:
        return f'the vehicle turns {min(onsets):.0f}-{max(onsets):.0f} ms before it'
    return (f'the vehicle turns from {max(onsets):.0f} ms before it to {-min(onsets):.0f} ms '
            'after')


def nearer_total(t: dict, vehicle: str) -> bool:
    """The log's peak is nearer (in ratio) the simulated total loss's than the label's k's."""
    return (abs(np.log(t['peak'] / t[vehicle]['total']))
            < abs(np.log(t['peak'] / t[vehicle]['label'])))


def turn_words(ratios: list[float]) -> str:
    """How hard a simulated turn is against the logs', from its peaks over theirs."""
    than = ('less hard than the logs' if max(ratios) < 1.0 else
            'harder than the logs' if min(ratios) > 1.0 else 'as hard as the logs, either way')
    return f'{than} ({min(ratios):.0%}-{max(ratios):.0%} of their peaks)'


def response_text(r: dict) -> str:
    """The subsection "The X450 simulated against the logs' fault"."""
    rules, responses = r['response_rules'], r['responses']
    rows = [[f'`{log}`', f'{t["label_k"]:.1f}', f'{1e3 * t["onset"]:.0f}', f'{t["peak"]:.1f}',
             f'{t["file"]["label"]:.1f}', f'{t["file"]["total"]:.1f}',
             f'{t["identified"]["label"]:.1f}', f'{t["identified"]["total"]:.1f}']
            for log, t in responses.items()]
    partial = {log: t for log, t in responses.items() if t['label_k'] >= PARTIAL}
    claims, turns = [], []
    for vehicle, words in (('file', 'the vehicle file'),
                           ('identified', "each log's identified vehicle")):
        wins = sum(nearer_total(t, vehicle) for t in partial.values())
        claims.append(f'on {words}: **{share_claim(wins, len(partial))}** ({wins} of '
                      f'{len(partial)})')
        turns.append(f'on {words} ' + turn_words([t[vehicle]['total'] / t['peak']
                                                  for t in responses.values()]))
    return '\n\n'.join([
        '### The X450 simulated against the logs\' fault',
        'How hard each log\'s vehicle turns when motor 1 fails, against the simulator\'s X450 '
        f'failing alike (`{rules["scenario"]}`, motor 1 at the label\'s k and at 0 from '
        f'{rules["fails_at"]:g} s, stepped at {rules["rate"]:g} Hz under `{rules["law"]}`), on '
        'the vehicle file and on the vehicle the '
        'log\'s own hover gives (`quad-ftc identify`, above). Measured alike on both '
        '(`evaluation/flight_response.py`): the turn begins where the roll-pitch rate leaves '
        f'the hover by {rules["onset_rate"]:g} rad/s (on a log: after the label\'s last healthy '
        'sample; [ms] from its first faulty one); its peak is the largest roll-pitch angular '
        f'acceleration [rad/s^2] (slopes over {rules["slope_span"] * 1e3:g} ms) within '
        f'{rules["peak_span"] * 1e3:g} ms of it, before the controller\'s counter-moment has '
        'built up through the motor lag.',
        render_table(RESPONSE_HEADER, rows, markdown=True),
        f'Where the label says a partial loss (k at least {PARTIAL:g}), the log turns nearer '
        'the simulated total loss than the simulated label\'s k (in ratio) '
        + ', and '.join(claims) + '. The simulated total loss turns ' + '; '.join(turns) + '.'])


FLOOR_HEADER = ['log', 'motors at the floor', 'commands', 'thrust made [N]',
                'the other healthy motors [N]', 'the floor motors gave [N]', 'their curve [N]']


def floor_text(r: dict) -> str:
    """What the motors at the PWM floor gave after the fault, against the curve, and whether
    they are the ones ``mm`` declares besides the labelled motor."""
    floors = {log: t['floor'] for log, t in r['responses'].items()}
    window = r['response_rules']['floor_window']
    rows = [[f'`{log}`', ', '.join(map(str, f['motors'])), str(f['samples']), f'{f["made"]:.2f}',
             f'{f["others"]:.2f}', f'{f["floor"]:.2f}', f'{f["curve"]:.2f}']
            for log, f in floors.items()]
    short = sum(f['floor'] < 0.5 * f['curve'] for f in floors.values())
    given = [f['floor'] for f in floors.values()]
    curve = max(f['curve'] for f in floors.values())
    named = [log for log, f in floors.items()
             if set(f['motors']) <= set(r['scores'][log]['mm']['others'])]
    still = [log for log in named if set(floors[log]['motors'])
             & set(r['floor_off'][log]['others'])]
    return '\n\n'.join([
        'Where PX4 drives a healthy motor to its PWM floor after the fault (1000 us), what that '
        f'motor gave {window[0] * 1e3:g}-{window[1] * 1e3:g} ms after the label\'s first faulty '
        'sample: the thrust the vehicle made (the accelerometer\'s z times the mass) less the '
        'curve\'s thrusts of the other healthy motors, the labelled one taken as giving none '
        '(its turn is a total loss\'s, above); at each command with a motor at the floor.',
        render_table(FLOOR_HEADER, rows, markdown=True),
        f'The floor motors gave less than half their curve on **{short} of {len(floors)}** '
        f'logs ({min(given):.2f} to {max(given):.2f} N where the curve says {curve:.2f}): '
        + ('the vehicle file\'s curve is wrong at its floor. ' if short == len(floors) else
           'the vehicle file\'s curve holds at its floor on some logs. ')
        + f'They are the motors `mm` declares besides motor 1 on {len(named)} of '
        f'{len(floors)} logs' + ('.' if not named else
                                 f'; given their commands as what they gave (0 N at the floor), '
                                 f'it still declares them on {len(still)} of {len(named)}: '
                                 + ('the floor is not why it declares them.'
                                    if len(still) == len(named) else
                                    'the curve\'s floor is why it declared them.' if not still
                                    else 'the curve\'s floor is why on some logs only.'))])


def render_flight_logs(r: dict, drawn: set[str]) -> str:
    """The section from its numbers (``measure_flight_logs``)."""
    rows = [score_row(log, name, s) for log, by in r['scores'].items()
            for name, s in by.items()]
    slowest = max(r['seconds'].values())
    on_identified = [score_row(log, 'mm', s) for log, s in r['on_identified'].items()]
    return '\n\n'.join([
        '## On PX4 flight logs (RflyMAD)',
        'Four hover logs of RflyMAD (Le et al., IJRR 2024; PX4 on a real flight controller, the '
        f'X450 simulated; `{LOGS}`), motor 1 losing effectiveness about 3 s before each ends, '
        'imported by `quad-ftc import` and run through the fault estimators by `quad-ftc fdi` '
        f'on the vehicle file `{VEHICLE}` (its mass, inertia and curve assumed, the hover '
        'thrust set to the weight). The estimators are as certified on the simulator: '
        'nothing was tuned on a log. Times are from the label\'s first faulty sample (it is '
        f'sampled every ~100 ms; {onset_words(r["responses"])}: below).',
        render_table(HEADER, rows, markdown=True),
        '### The targets, `mm`', targets_text(r['scores'], r['targets']),
        f'Import and `fdi` with `mm` of one log: at most {slowest:.1f} s on a 2-core machine '
        f'({"met" if slowest <= FAST_ENOUGH else "not met"}: at most {FAST_ENOUGH:g} s asked).',
        '### What the hover tells of the vehicle (`quad-ftc identify`)',
        'Each fit with its 95 % interval (least squares on residuals taken as white: '
        'optimistic). The inertias and the drag come from the angular acceleration against the '
        'commanded moments; a closed-loop hover moves the PWMs by a few microseconds, and the '
        'motor lag trades against the inertias.',
        fits_table(r['identified']),
        f'`mm` on the vehicle the hover of `{r["identified_from"]}` gives:',
        render_table(HEADER, on_identified, markdown=True),
        identified_text([by['mm'] for by in r['scores'].values()],
                        list(r['on_identified'].values()), r['targets']['k_max'])
        + ' ' + besides_text(r),
        response_text(r), floor_text(r),
        '### The state estimator on a SIL log', state_text(r['state'])])
