"""Figures from bags: the paper's Fig. 4 and Fig. 5 layouts, rotor thrusts, delayed states."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np

from quad_ftc_ros.bags.messages import efforts_from_wrench_rows
from quad_ftc_ros.bags.reader import BagData, read_bag
from quad_ftc_ros.core.controllers.registry import DEFAULT_LAW
from quad_ftc_ros.core.model import PITCH, ROLL, STATE_NAMES, X, Y, Z
from quad_ftc_ros.evaluation.metrics import bag_record
from quad_ftc_ros.evaluation.state_estimation import GROUPS as STATE_GROUPS
from quad_ftc_ros.reports import canvas

STATE_UNITS = {'x': 'm', 'y': 'm', 'z': 'm', 'vx': 'm/s', 'vy': 'm/s', 'vz': 'm/s',
               'roll': 'rad', 'pitch': 'rad', 'yaw': 'rad', 'roll_rate': 'rad/s',
               'pitch_rate': 'rad/s', 'yaw_rate': 'rad/s'}


def bag_label(bag: BagData) -> str:
    """The scenario name stored in the bag (with its law, unless the default), else the
    folder name."""
    scenario = bag_record(bag, 'scenario')
    if not scenario:
        return bag.path.name
    law = (scenario.get('controller') or {}).get('name', DEFAULT_LAW)
    return scenario['name'] if law == DEFAULT_LAW else f'{scenario["name"]} ({law})'


def _time(topic) -> np.ndarray:
    return (topic.stamp_ns - topic.stamp_ns[0]) / 1e9 if len(topic) else np.zeros(0)


def _arm_length(bag: BagData) -> float:
    vehicle = bag_record(bag, 'vehicle')
    if vehicle:
        return float(vehicle['arm_length'])
    from quad_ftc_ros.core.vehicle import load_model_config
    return load_model_config().vehicle.arm_length


def figure_hold(series: Sequence[tuple[str, object]], onset: float, radius: float,
                altitude: float, path: Path, title: str) -> Path:
    """How each run (label, Result) keeps its reference after a fault: horizontal distance
    and altitude error against the hold ball's bounds, tilt and heading rate."""
    fig, axes = canvas.subplots(4, 1, figsize=(9, 9), sharex=True)
    fig.suptitle(title)
    for label, result in series:
        target = result.scenario.reference
        state = result.state
        axes[0].plot(result.t, np.hypot(state[:, X] - target.x, state[:, Y] - target.y),
                     label=label)
        axes[1].plot(result.t, state[:, Z] - target.z, label=label)
        axes[2].plot(result.t, np.degrees(np.arccos(np.clip(
            np.cos(state[:, ROLL]) * np.cos(state[:, PITCH]), -1.0, 1.0))), label=label)
        axes[3].plot(result.t, state[:, STATE_NAMES.index('yaw_rate')], label=label)
    axes[0].axhline(radius, color='grey', linestyle='--', label=f'hold: {radius:g} m')
    for bound in (altitude, -altitude):
        axes[1].axhline(bound, color='grey', linestyle='--')
    for ax in axes:
        ax.axvline(onset, color='k', linestyle=':', alpha=0.5)
    axes[0].set_ylim(0.0, 2.0 * radius)
    axes[1].set_ylim(-2.0 * altitude, 2.0 * altitude)
    axes[2].set_ylim(0.0, 90.0)
    axes[0].set_ylabel('horizontal distance [m]')
    axes[1].set_ylabel('altitude error [m]')
    axes[2].set_ylabel('tilt [deg]')
    axes[3].set_ylabel('yaw rate [rad/s]')
    axes[3].set_xlabel('time [s]')
    axes[0].legend(fontsize=8)
    return _save(fig, path)


def _grid(title: str):
    fig, axes = canvas.subplots(2, 2, figsize=(11, 7), sharex=True)
    fig.suptitle(title)
    return fig, axes.ravel()


def _save(fig, path: Path) -> Path:
    for ax in fig.axes:
        ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    canvas.close(fig)
    return path


FIG4_PANELS = [(ROLL, '(a) roll angle', 'roll [rad]'), (PITCH, '(b) pitch angle', 'pitch [rad]'),
               (X, '(c) x displacement', 'x [m]'), (Y, '(d) y displacement', 'y [m]')]
FAULT_PANELS = [(Z, '(a) altitude', 'z [m]'), (ROLL, '(b) roll angle', 'roll [rad]'),
                (PITCH, '(c) pitch angle', 'pitch [rad]'), (X, '(d) x displacement', 'x [m]')]


def figure_4(bags: Sequence[BagData], path: Path) -> Path:
    """Fig. 4 layout: (a) roll, (b) pitch, (c) x, (d) y over time, one line per bag."""
    series = [(bag_label(bag), _time(bag['/quad/odom']), bag['/quad/odom'].values['state'])
              for bag in bags]
    return figure_states(series, path, 'Fig. 4: FT-SMC with and without DSF')


def figure_states(series: Sequence[tuple[str, np.ndarray, np.ndarray]], path: Path,
                  title: str, panels=FIG4_PANELS) -> Path:
    """Four state panels over time, one line per (label, t, state) series."""
    fig, axes = _grid(title)
    for ax, (index, panel_title, ylabel) in zip(axes, panels):
        for label, t, state in series:
            ax.plot(t, state[:, index], label=label)
        ax.set_title(panel_title)
        ax.set_ylabel(ylabel)
    for ax in axes[2:]:
        ax.set_xlabel('time [s]')
    axes[0].legend()
    return _save(fig, path)


def figure_5(bags: Sequence[BagData], path: Path) -> Path:
    """Fig. 5 layout: control efforts U1..U4 over time, one line per bag."""
    fig, axes = _grid('Fig. 5: control efforts')
    units = ['U1 [N]', 'U2 [N]', 'U3 [N]', 'U4 [N m]']
    for bag in bags:
        topic = bag['/quad/control_effort']
        efforts = efforts_from_wrench_rows(topic.values['wrench'], _arm_length(bag))
        for i, ax in enumerate(axes):
            ax.plot(_time(topic), efforts[:, i], label=bag_label(bag))
    for i, ax in enumerate(axes):
        ax.set_title(f'({"abcd"[i]}) control effort U{i + 1}')
        ax.set_ylabel(units[i])
    for ax in axes[2:]:
        ax.set_xlabel('time [s]')
    axes[0].legend()
    return _save(fig, path)


def figure_thrusts(bag: BagData, path: Path) -> Path:
    """Commanded vs applied thrust of each rotor, fault onsets marked."""
    fig, axes = _grid(f'rotor thrusts: {bag_label(bag)}')
    commanded, applied = bag['/quad/thrust_cmd'], bag['/quad/thrust_applied']
    faults = bag.topics.get('/quad/fault_state')
    for i, ax in enumerate(axes):
        ax.plot(_time(commanded), commanded.values['effort'][:, i], label='commanded F')
        ax.plot(_time(applied), applied.values['effort'][:, i], '--', label='applied k F')
        if faults is not None and len(faults) and 'position' in faults.values:
            k = faults.values['position'][:, i]
            for onset in np.nonzero(np.diff(k) != 0)[0] + 1:
                ax.axvline(_time(faults)[onset], color='red', alpha=0.6,
                           label=f'k = {k[onset]:g}')
        ax.set_title(f'rotor {i + 1}')
        ax.set_ylabel('thrust [N]')
        ax.legend(fontsize=8)
    for ax in axes[2:]:
        ax.set_xlabel('time [s]')
    return _save(fig, path)


def figure_delays(bag: BagData, path: Path) -> Path | None:
    """True vs delayed value of every delayed state component (None when nothing is delayed)."""
    scenario = bag_record(bag, 'scenario') or {}
    delays = scenario.get('delays', {})
    delayed = [name for name in STATE_NAMES if delays.get(name, 0.0) > 0.0]
    if not delayed:
        return None
    columns = 3
    rows = -(-len(delayed) // columns)
    fig, axes = canvas.subplots(rows, columns, figsize=(13, 2.6 * rows), sharex=True,
                                squeeze=False)
    fig.suptitle(f'true vs delayed feedback: {bag_label(bag)}')
    true, seen = bag['/quad/odom'], bag['/quad/odom_delayed']
    for ax, name in zip(axes.ravel(), delayed):
        index = STATE_NAMES.index(name)
        ax.plot(_time(true), true.values['state'][:, index], label='true')
        ax.plot(_time(seen), seen.values['state'][:, index], '--', label='delayed')
        ax.set_title(f'{name}, tau = {delays[name] * 1000:g} ms')
        ax.set_ylabel(f'{name} [{STATE_UNITS[name]}]')
    for ax in axes.ravel()[len(delayed):]:
        ax.set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel('time [s]')
    axes[0][0].legend(fontsize=8)
    return _save(fig, path)


def plot_bags(paths: Sequence[Path], out_dir: Path) -> list[Path]:
    """Every figure for the bags: Fig. 4 and Fig. 5 across them, thrusts and delays per bag."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    bags = [read_bag(path) for path in paths]
    written = [figure_4(bags, out_dir / 'fig4_attitude_position.png'),
               figure_5(bags, out_dir / 'fig5_control_efforts.png')]
    for bag in bags:
        label = bag_label(bag)
        written.append(figure_thrusts(bag, out_dir / f'thrusts_{label}.png'))
        delays = figure_delays(bag, out_dir / f'delays_{label}.png')
        if delays is not None:
            written.append(delays)
    return written


def figure_delay_search(curves, path: Path) -> Path:
    """The cost J against each state's delay, Table I and the search optimum marked."""
    columns = 4
    rows = -(-len(curves) // columns)
    fig, axes = canvas.subplots(rows, columns, figsize=(14, 2.8 * rows), squeeze=False)
    fig.suptitle('Table I search: cost J against one state\'s delay, the others at Table I')
    for ax, curve in zip(axes.ravel(), curves):
        finite = np.isfinite(curve.costs)
        ax.plot(curve.delays[finite] * 1000, curve.costs[finite], '.-')
        ax.axvline(curve.base_delay * 1000, color='green', ls='--', label='Table I')
        ax.axvline(curve.optimum * 1000, color='red', ls=':', label='optimum')
        ax.set_title(curve.state)
        ax.set_xlabel('delay [ms]')
        ax.set_ylabel('J')
        low, high = np.nanmin(curve.costs), np.nanpercentile(curve.costs[finite], 90)
        ax.set_ylim(low - 0.05 * (high - low + 1e-9), high + 0.1 * (high - low + 1e-9))
    for ax in axes.ravel()[len(curves):]:
        ax.set_visible(False)
    axes[0][0].legend(fontsize=8)
    return _save(fig, path)


def figure_uniform_delay(curve, path: Path) -> Path:
    """The cost J when every state has the same delay (plain latency)."""
    fig, ax = canvas.subplots(figsize=(6, 4))
    finite = np.isfinite(curve.costs)
    ax.semilogy(curve.delays[finite] * 1000, curve.costs[finite], 'o-')
    ax.set_title('the same delay on every state (no DSF)')
    ax.set_xlabel('delay on every state [ms]')
    ax.set_ylabel('J (log scale)')
    return _save(fig, path)


def figure_tracking_maps(maps: Sequence[tuple[str, np.ndarray]], rows: Sequence[float],
                         columns: Sequence[float], path: Path, *, row_label: str,
                         column_label: str) -> Path:
    """Side-by-side maps of True (tracks) / False over a grid, one per (title, (R, C) bools)."""
    fig, axes = canvas.subplots(1, len(maps), figsize=(5.5 * len(maps), 4.5), squeeze=False)
    for ax, (title, tracks) in zip(axes[0], maps):
        ax.imshow(np.asarray(tracks, dtype=float), origin='lower', cmap='RdYlGn', vmin=0,
                  vmax=1, aspect='auto')
        ax.set_xticks(range(len(columns)), [f'{c:+g}' for c in columns])
        ax.set_yticks(range(len(rows)), [f'{r:+g}' for r in rows])
        ax.set_xlabel(column_label)
        ax.set_ylabel(row_label)
        ax.set_title(title)
        ax.grid(False)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    canvas.close(fig)
    return path


def figure_curves(x: Sequence[float], curves: dict[str, Sequence[float]], path: Path, *,
                  title: str, xlabel: str, ylabel: str) -> Path:
    """One line per named curve over ``x``."""
    fig, ax = canvas.subplots(figsize=(7, 4.5))
    for label, values in curves.items():
        ax.plot(x, values, marker='o', label=label)
    ax.set_title(title)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.legend()
    return _save(fig, path)


def figure_rotor_fault(series: Sequence[tuple[str, object]], rotor: int, path: Path,
                       title: str) -> Path:
    """A rotor fault in process results: the rotor's commanded and applied thrust, and the
    position, one pair of lines per (label, Result)."""
    fig, axes = canvas.subplots(2, 1, figsize=(10, 7), sharex=True)
    fig.suptitle(title)
    for number, (label, result) in enumerate(series):
        color = f'C{number}'         # the colour cycle's, one per series
        axes[0].plot(result.t, result.thrust_cmd[:, rotor - 1], alpha=0.6, color=color,
                     label=f'{label}: commanded')
        axes[0].plot(result.t, result.thrust_applied[:, rotor - 1], color=color,
                     linestyle='--', label=f'{label}: applied')
        for index, name, style in ((X, 'x', '-'), (Y, 'y', ':'), (Z, 'z', '-.')):
            axes[1].plot(result.t, result.state[:, index], color=color,
                         linestyle=style, label=f'{label}: {name}')
    axes[0].set_ylabel(f'rotor {rotor} thrust [N]')
    axes[1].set_ylabel('position [m]')
    axes[1].set_xlabel('time [s]')
    for ax in axes:
        ax.legend(fontsize=7, ncol=2)
    return _save(fig, path)


def figure_trade_off(thresholds: Sequence[float], detection: dict[str, Sequence[float]],
                     alarms: dict[str, Sequence[float]], chosen: float, path: Path) -> Path:
    """A decision threshold's trade-off: detection times [s] (upper) and the share of runs
    with a false alarm (lower) over the threshold, the threshold in use marked."""
    fig, axes = canvas.subplots(2, 1, figsize=(7, 6), sharex=True)
    for label, values in detection.items():
        axes[0].plot(thresholds, np.asarray(values) * 1e3, marker='o', label=label)
    for label, values in alarms.items():
        axes[1].plot(thresholds, np.asarray(values) * 100.0, marker='o', label=label)
    for ax in axes:
        ax.axvline(chosen, color='grey', linestyle='--', label=f'in use ({chosen:g})')
        ax.legend(fontsize=8)
    axes[0].set_ylabel('detection [ms]')
    axes[0].set_title('the decision threshold: detection against false alarms')
    axes[1].set_ylabel('runs with a false alarm [%]')
    axes[1].set_xlabel('threshold on the loss 1 - k_hat held over the dwell')
    return _save(fig, path)


def figure_fault_estimates(runs: Sequence, path: Path) -> Path:
    """One scenario's k_hat per rotor, one line per estimator (EstimatorRun), over the
    injector's effectiveness."""
    fig, axes = _grid(f'{runs[0].scenario}: fault estimates')
    for rotor, ax in enumerate(axes):
        ax.plot(runs[0].t, runs[0].k_true[:, rotor], color='black', linestyle='--',
                label='injected')
        for number, run in enumerate(runs):
            ax.plot(run.t, run.k_hat[:, rotor], color=f'C{number}', label=run.estimator)
        ax.set_ylabel(f'rotor {rotor + 1} effectiveness k')
        ax.legend(fontsize=7)
    for ax in axes[2:]:
        ax.set_xlabel('time [s]')
    return _save(fig, path)


def figure_state_errors(runs: Sequence, path: Path) -> Path:
    """One scenario's state-estimation error per group, on its worst axis at each step, one
    line per estimator (EstimatorRun)."""
    fig, axes = _grid(f'{runs[0].scenario}: state-estimation error, the worst axis')
    for ax, (label, index, unit, scale) in zip(axes, STATE_GROUPS):
        for number, run in enumerate(runs):
            ax.plot(run.t, np.abs(run.error[:, list(index)]).max(axis=1) * scale,
                    color=f'C{number}', label=run.estimator)
        ax.set_ylabel(f'{label} error [{unit}]')
        ax.legend(fontsize=7)
    for ax in axes[2:]:
        ax.set_xlabel('time [s]')
    return _save(fig, path)
