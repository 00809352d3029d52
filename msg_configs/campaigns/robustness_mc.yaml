name: robustness_mc
description: >
  Monte-Carlo robustness of the built-in laws on the paper's 10 m step with DSF: the plant's
  mass and inertias off the model (uniform), one fault on a random rotor at a random time and
  effectiveness, and noisy sensors (each run its own noise seed).
base: paper_fig4_dsf
set:
  sensors.noise: {x: 0.01, y: 0.01, z: 0.01, vx: 0.02, vy: 0.02, vz: 0.02, roll: 0.002,
                  pitch: 0.002, yaw: 0.002}
grid:
  controller.name: [ftsmc, aftsmc, lqr]
random:
  n: 100
  seed: 2026
  vary:
    plant.mass: {uniform: [0.55, 0.78]}
    plant.inertia_x: {uniform: [0.005, 0.011]}
    plant.inertia_y: {uniform: [0.005, 0.011]}
    plant.inertia_z: {uniform: [0.009, 0.018]}
    faults.0.rotor: {choice: [1, 2, 3, 4]}
    faults.0.start: {uniform: [1.0, 8.0]}
    faults.0.k: {uniform: [0.65, 1.0]}
