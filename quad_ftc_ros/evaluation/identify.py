"""What a healthy hover in a PX4 flight log can tell of its vehicle (``quad-ftc identify``).

The hover: from takeoff + HOVER_AFTER to HOVER_BEFORE before the label's last healthy sample
(or the log's end without a label). Each fit is given with its 95 % interval and its residual:
- the thrust coefficient Ct from the weight: over each BLOCK of the hover, m g equals the
  commanded thrusts through the vehicle's curve times cos(tilt) (the mean vertical acceleration
  of a hover is nil); Ct scales the curve so that it holds; its interval from the blocks' spread.
  The accelerometer's mean specific force against the thrusts over the mass is printed beside it
  as a check (the two differ by what the accelerometer's scale and g differ);
- the roll, pitch and yaw ratios of moment to inertia: the angular acceleration (the gyro's
  difference between consecutive samples) regressed on the moment the commands give (the
  vehicle's allocation of its rotors' thrusts, each lagged by the motor time constant), with an
  offset; the ratios become the inertias Ix = s / gain (s: the fitted Ct over the file's, by
  which the thrusts scale), Iy likewise, and the yaw one the rotor's drag Cm (Iz kept). The
  intervals are those of least squares on white residuals: the gyro's noise differenced is
  not white, so they are optimistic;
- the motor time constant: the ratios are refitted at each of LAGS; a closed-loop hover moves
  the PWMs by a few microseconds, so the residual barely changes with it while the roll and
  pitch gains do: ``lag_pinned`` is whether the best residual beats the worst by LAG_PINNED.
  Where it does, the ratios are those at the best lag, else at the file's.
Commands logged slower than MIN_COMMAND_RATE (a SIL log's 10 Hz) give no moment fit.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
from scipy import stats
import yaml

from quad_ftc_ros.bags.flight_log import (
    FlightLogError,
    flu_enu_attitude,
    imu_arrays,
    label,
    read_log_of,
    takeoff_ns,
    thrust_arrays,
)
from quad_ftc_ros.core.model import allocation
from quad_ftc_ros.core.timebase import NS_PER_S
from quad_ftc_ros.core.vehicle import VehicleParams

HOVER_AFTER = 2.0           # [s] after takeoff the hover begins
HOVER_BEFORE = 0.5          # [s] before the label's last healthy sample it ends
LEAST_HOVER = 3.0           # [s] shorter hovers are refused
BLOCK = 1.0                 # [s] of one block of the thrust fit
LAGS = (0.0, 0.005, 0.01, 0.02, 0.03, 0.05)     # [s] motor time constants tried
LAG_PINNED = 0.05           # the best lag's residual must beat the worst by this share
AXES = ('roll', 'pitch', 'yaw')
MIN_COMMAND_RATE = 50.0     # [Hz] commands logged slower than this give no moment fit


@dataclasses.dataclass(frozen=True)
class Fit:
    """One identified value beside the vehicle file's."""

    name: str
    unit: str
    value: float
    low: float              # 95 % interval
    high: float
    given: float            # the vehicle file's value
    residual: float         # RMS of what the fit leaves [its data's unit]

    @property
    def determined(self) -> bool:
        """Its interval is finite and of one sign."""
        return math.isfinite(self.high) and self.low * self.high > 0.0

    def row(self) -> tuple[str, str]:
        interval = (f'{self.low:.4g} .. {self.high:.4g}' if self.determined
                    else 'not determined: its interval reaches 0 or infinity')
        return (f'{self.name} [{self.unit}]', f'{self.value:.4g} ({interval}; file '
                f'{self.given:.4g}; residual {self.residual:.3g})')


@dataclasses.dataclass(frozen=True)
class Identification:
    """The fits of one log and the vehicle they give."""

    log: str
    hover: tuple[float, float]      # [s] of the log's clock
    fits: tuple[Fit, ...]
    specific_force: tuple[float, float]     # mean accelerometer z, mean thrust / mass [m/s^2]
    lag_residuals: dict             # lag [s] -> RMS residual over the three axes [rad/s^2]
    lag_gains: dict                 # lag [s] -> (roll, pitch, yaw gains)
    command_rate: float             # [Hz] median of actuator_outputs
    vehicle: VehicleParams

    @property
    def lag_pinned(self) -> bool:
        """The hover tells the motor time constant: its residual varies by LAG_PINNED."""
        return lag_pinned(self.lag_residuals)

    def rows(self) -> list[tuple[str, str]]:
        """The fits and what the hover could not pin down, as (what, value) rows."""
        rows = [('hover [s of the log]', f'{self.hover[0]:.2f} .. {self.hover[1]:.2f}')]
        rows += [fit.row() for fit in self.fits]
        rows.append(('specific force [m/s^2]', f'accelerometer {self.specific_force[0]:.3f}, '
                     f'thrust / mass {self.specific_force[1]:.3f}'))
        if not self.lag_residuals:
            rows.append(('moments', f'not fitted: the commands are logged at '
                         f'{self.command_rate:.0f} Hz (at least {MIN_COMMAND_RATE:g} asked)'))
            return rows
        spread = ', '.join(f'{lag * 1e3:g} ms: {res:.3f} (gains '
                           + ' / '.join(f'{g:.3g}' for g in self.lag_gains[lag]) + ')'
                           for lag, res in self.lag_residuals.items())
        rows.append(('motor time constant', (f'{self.vehicle.motor_time_constant * 1e3:g} ms '
                                             '(the least residual)' if self.lag_pinned else
                                             'not pinned down by the hover')
                     + f'; residual [rad/s^2] by lag: {spread}'))
        return rows


def lag_pinned(residuals: dict) -> bool:
    """The best lag's residual beats the worst by LAG_PINNED."""
    values = list(residuals.values())
    return min(values) < (1.0 - LAG_PINNED) * max(values)


def hover_window(log, path: Path) -> tuple[int, int]:
    """The hover's first and last stamps [ns]; FlightLogError when it is shorter than
    LEAST_HOVER or the log has no takeoff."""
    start = takeoff_ns(log)
    if start is None:
        raise FlightLogError(f'{path}: no takeoff (vehicle_land_detected never says landed '
                             'false): no hover to identify from')
    fault = label(log)
    end_of_log = log.last_timestamp * 1000
    end = fault['last_healthy_ns'] if fault is not None else end_of_log
    window = (int(start + HOVER_AFTER * NS_PER_S), int(end - HOVER_BEFORE * NS_PER_S))
    if window[1] - window[0] < LEAST_HOVER * NS_PER_S:
        raise FlightLogError(f'{path}: its hover ({(window[1] - window[0]) / NS_PER_S:.1f} s '
                             f'from takeoff + {HOVER_AFTER:g} s) is shorter than '
                             f'{LEAST_HOVER:g} s')
    return window


def lagged(stamps: np.ndarray, thrust: np.ndarray, tau: float) -> np.ndarray:
    """The thrust each command gives through a first-order lag ``tau``, at each stamp (each
    command held until the next)."""
    if tau <= 0.0:
        return thrust.copy()
    out = np.empty_like(thrust)
    out[0] = thrust[0]
    decay = np.exp(-np.diff(stamps) / NS_PER_S / tau)
    for i in range(1, len(thrust)):
        out[i] = thrust[i - 1] + (out[i - 1] - thrust[i - 1]) * decay[i - 1]
    return out


def regress(x: np.ndarray, y: np.ndarray) -> tuple[float, float, float]:
    """Least squares y = a x + c: (a, its 95 % half-width, the residual's RMS)."""
    design = np.column_stack([x, np.ones_like(x)])
    theta, *_ = np.linalg.lstsq(design, y, rcond=None)
    residual = y - design @ theta
    variance = residual @ residual / (len(y) - 2)
    cov = variance * np.linalg.inv(design.T @ design)
    return (float(theta[0]), float(stats.t.ppf(0.975, len(y) - 2) * math.sqrt(cov[0, 0])),
            float(math.sqrt(variance)))


def identify(path: Path, vehicle: VehicleParams) -> Identification:
    """The fits of the log at ``path`` for ``vehicle`` (module docstring)."""
    path = Path(path)
    log = read_log_of(path, vehicle)
    start, end = hover_window(log, path)
    imu_ns, gyro, accel = imu_arrays(log)
    command_ns, thrust = thrust_arrays(log, vehicle)
    attitude = log.get_dataset('vehicle_attitude').data
    attitude_ns = np.asarray(attitude['timestamp'], dtype=np.int64) * 1000
    quat = np.column_stack([np.asarray(attitude[f'q[{i}]'], dtype=float) for i in range(4)])
    tilt_cos = flu_enu_attitude(quat).as_matrix()[:, 2, 2]

    # thrust coefficient from the weight, block by block
    hover_cmd = (command_ns >= start) & (command_ns <= end)
    at = np.clip(np.searchsorted(attitude_ns, command_ns[hover_cmd]), 0, len(attitude_ns) - 1)
    lift = thrust[hover_cmd].sum(axis=1) * tilt_cos[at]
    blocks = ((command_ns[hover_cmd] - start) // int(BLOCK * NS_PER_S)).astype(int)
    scales = np.array([vehicle.mass * vehicle.gravity / lift[blocks == b].mean()
                       for b in np.unique(blocks)])
    half = stats.t.ppf(0.975, len(scales) - 1) * scales.std(ddof=1) / math.sqrt(len(scales))
    ct = vehicle.thrust_coeff
    fits = [Fit('thrust coefficient Ct', 'N s^2', ct * scales.mean(),
                ct * (scales.mean() - half), ct * (scales.mean() + half), ct,
                float(scales.std(ddof=1) * vehicle.mass * vehicle.gravity))]
    hover_imu = (imu_ns >= start) & (imu_ns <= end)
    specific = (float(accel[hover_imu, 2].mean()),
                float(thrust[hover_cmd].sum(axis=1).mean() / vehicle.mass))

    # moment-to-inertia ratios at each lag
    command_rate = NS_PER_S / float(np.median(np.diff(command_ns)))
    residuals, gains, fitted = {}, {}, {}
    if command_rate >= MIN_COMMAND_RATE:
        middle = (imu_ns[1:] + imu_ns[:-1]) // 2
        step = np.diff(imu_ns)
        alpha = np.diff(gyro, axis=0) / (np.maximum(step, 1)[:, None] / NS_PER_S)
        newest = np.searchsorted(command_ns, middle, side='right') - 1
        use = (step > 0) & (newest >= 0) & (middle >= start) & (middle <= end)
        arm = vehicle.arm_length
        for tau in sorted({*LAGS, vehicle.motor_time_constant}):
            efforts = allocation(lagged(command_ns, thrust, tau).T, vehicle).T
            moments = np.column_stack([arm * efforts[:, 1], arm * efforts[:, 2], efforts[:, 3]])
            fitted[tau] = [regress(moments[newest[use], axis], alpha[use, axis])
                           for axis in range(3)]
            residuals[tau] = float(math.sqrt(np.mean([f[2] ** 2 for f in fitted[tau]])))
            gains[tau] = tuple(f[0] for f in fitted[tau])
    changes = {'name': f'{vehicle.name}_identified', 'thrust_coeff': fits[0].value,
               'max_thrust': vehicle.max_thrust * fits[0].value / ct}
    if fitted:
        lag = (min(residuals, key=residuals.get) if lag_pinned(residuals)
               else vehicle.motor_time_constant)
        inertia = (vehicle.inertia_x, vehicle.inertia_y)
        scale = scales.mean()           # the fitted curve's thrusts are the file's times this
        for axis, (gain, width, rms) in enumerate(fitted[lag][:2]):
            fits.append(Fit(f'{AXES[axis]} inertia I{"xy"[axis]}', 'kg m^2', scale / gain,
                            scale / (gain + width),
                            scale / (gain - width) if gain > width else math.inf,
                            inertia[axis], rms))
        gain, width, rms = fitted[lag][2]
        per_gain = vehicle.drag_coeff * vehicle.inertia_z   # Cm of a yaw gain of 1 (Iz kept)
        fits.append(Fit('rotor drag Cm (Iz kept)', 'N m s^2', per_gain * gain,
                        per_gain * (gain - width), per_gain * (gain + width),
                        vehicle.drag_coeff, rms))
        changes.update(inertia_x=fits[1].value, inertia_y=fits[2].value,
                       drag_coeff=fits[3].value, motor_time_constant=lag)
    fitted_vehicle = dataclasses.replace(vehicle, **changes)
    return Identification(path.name, (start / NS_PER_S, end / NS_PER_S), tuple(fits), specific,
                          residuals, gains, command_rate, fitted_vehicle)


def vehicle_file(ident: Identification, source: dict) -> str:
    """The vehicle file ``source`` (its YAML mapping) with the identified values, as YAML
    text whose header says what each came from."""
    values = {fit.name: fit for fit in ident.fits}
    out = dict(source)
    out['name'] = ident.vehicle.name
    v = ident.vehicle
    out['inertia'] = [float(v.inertia_x), float(v.inertia_y), float(v.inertia_z)]
    out['thrust'] = {**source['thrust'], 'Ct': float(v.thrust_coeff), 'Cm': float(v.drag_coeff)}
    out['motor_time_constant'] = float(v.motor_time_constant)
    header = [f'# {source.get("name")} identified from the hover of {ident.log} '
              f'({ident.hover[0]:.2f} .. {ident.hover[1]:.2f} s of its clock) by quad-ftc '
              'identify;', '# each fit, its 95 % interval, the file it started from:']
    header += [f'#   {name}: {value}' for name, value in (fit.row() for fit in values.values())]
    if ident.lag_residuals and not ident.lag_pinned:
        header.append('# the motor time constant is not pinned down by the hover: the inertias '
                      "are fitted at the file's")
    return '\n'.join(header) + '\n' + yaml.safe_dump(out, sort_keys=False)
