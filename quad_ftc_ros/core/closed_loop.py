"""The whole loop in one process: plant, delay line, FT-SMC and faults, step by step.

It runs exactly the lockstep protocol of the ROS graph: at t_k the true state goes through the
delay line, the controller answers with thrusts, the fault schedule scales them, and the plant
integrates [t_k, t_k+1] under that zero-order hold.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from quad_ftc_ros.core.delays import StateDelayLine
from quad_ftc_ros.core.model import STATE_NAMES, STATE_SIZE
from quad_ftc_ros.core.params import CHANNELS, load_model_config, ModelConfig
from quad_ftc_ros.core.plant import Plant
from quad_ftc_ros.core.scenario import Scenario
from quad_ftc_ros.core.smc import SlidingModeController
from quad_ftc_ros.core.timebase import NS_PER_S


@dataclasses.dataclass
class Result:
    """Every signal of a run, one row per control step k (stamp t_k)."""

    scenario: Scenario
    config: ModelConfig
    stamps_ns: np.ndarray       # (N,) int64
    state: np.ndarray           # (N, 12) true state at t_k, paper order
    state_delayed: np.ndarray   # (N, 12) what the controller saw at t_k
    effort: np.ndarray          # (N, 4) U1..U4 asked by the controller
    thrust_cmd: np.ndarray      # (N, 4) F1..F4 commanded (mixer output) [N]
    thrust_applied: np.ndarray  # (N, 4) k_i F_i reaching the rotors [N]
    fault_k: np.ndarray         # (N, 4) Delta(t_k)
    surfaces: np.ndarray        # (N, 6) S per channel, CHANNELS order
    final_state: np.ndarray     # (12,) state at t_N = duration

    @property
    def t(self) -> np.ndarray:
        """Time of each step [s]."""
        return self.stamps_ns / NS_PER_S

    def arrays(self) -> dict[str, np.ndarray]:
        """The arrays under the names ``--out`` saves them with."""
        return {
            't': self.t, 'stamp_ns': self.stamps_ns, 'state': self.state,
            'state_delayed': self.state_delayed, 'effort': self.effort,
            'thrust_cmd': self.thrust_cmd, 'thrust_applied': self.thrust_applied,
            'fault_k': self.fault_k, 'surfaces': self.surfaces,
            'final_state': self.final_state, 'state_names': np.array(STATE_NAMES),
            'surface_names': np.array(CHANNELS),
            'reference': self.scenario.reference.as_array(),
        }

    def save(self, path: Path) -> None:
        """Write every array to an ``.npz`` file."""
        np.savez_compressed(path, **self.arrays())


def simulate(scenario: Scenario, config: ModelConfig | None = None) -> Result:
    """Run ``scenario`` in process and return every signal."""
    config = load_model_config() if config is None else config
    steps, period = scenario.steps, scenario.period_ns
    dt = period / NS_PER_S
    plant = Plant(config.vehicle, config.rotor, substeps=config.substeps,
                  initial_state=scenario.initial_state)
    delay = StateDelayLine(scenario.delays)
    controller = SlidingModeController(config.vehicle, config.controller)
    schedule = scenario.fault_schedule()
    stamps = scenario.stamps_ns()
    rows = {name: np.empty((steps, width)) for name, width in (
        ('state', STATE_SIZE), ('state_delayed', STATE_SIZE), ('effort', 4),
        ('thrust_cmd', 4), ('thrust_applied', 4), ('fault_k', 4), ('surfaces', len(CHANNELS)))}
    for k, stamp in enumerate(stamps):
        stamp = int(stamp)
        rows['state'][k] = plant.state
        delay.push(stamp, plant.state)
        measured = delay.release(stamp)
        output = controller.update(dt, measured, scenario.reference)
        effectiveness = schedule.effectiveness(stamp)
        applied = effectiveness * output.thrusts
        rows['state_delayed'][k] = measured
        rows['effort'][k] = output.efforts
        rows['thrust_cmd'][k] = output.thrusts
        rows['thrust_applied'][k] = applied
        rows['fault_k'][k] = effectiveness
        rows['surfaces'][k] = output.surfaces
        plant.step(applied, dt)
    return Result(scenario=scenario, config=config, stamps_ns=stamps,
                  final_state=plant.state.copy(), **rows)
