name: fig4_real_world
description: >
  The Fig. 4 task with DSF (10 m step in x and y, Table I delays) where real vehicles fly:
  noisy, biased sensors that drop samples, a steady wind with gusts, a plant 8 % heavier than
  the controller's model, rotor 3 degrading over 3 s to 0.8 and rotor 2 stuck at 1.7 N for
  one second. Every key of the v2 scenario contract in one run.
duration: 20.0
control_rate: 200.0
seed: 2026
initial_state: {}
reference: {x: 10.0, y: 10.0, z: 0.0, yaw: 0.0}
controller: ftsmc
faults:
  - {rotor: 3, kind: ramp, k: 0.8, start: 4.0, ramp: 3.0}
  - {rotor: 2, kind: stuck, thrust: 1.7, start: 12.0, end: 13.0}
  - {rotor: 1, kind: intermittent, k: 0.6, start: 15.0, end: 17.0, period: 0.5, duty: 0.2}
delays: table1
sensors:
  noise: {x: 0.01, y: 0.01, z: 0.005, vx: 0.02, vy: 0.02, vz: 0.02, roll: 0.002, pitch: 0.002, yaw: 0.002}
  bias: {z: 0.02}
  dropout: 0.02
disturbance:
  force: [0.2, -0.1, 0.0]
  gust: {std: [0.15, 0.15, 0.05], tau: 1.0}
plant: {mass: 0.70, inertia_z: 0.014}
