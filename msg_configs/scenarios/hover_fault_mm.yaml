name: hover_fault_mm
description: hover_fault flown by the active FT-SMC on the multiple-model estimator instead of
  the injector's fault state. Rotor 1 (front) loses 30 % of its thrust at t = 1 s, and the law
  learns of it only from what mm makes of the fed-back state and the commanded thrusts (its
  decision, kind and k_hat).
duration: 20.0
control_rate: 200.0
initial_state: {}
reference: {x: 0.0, y: 0.0, z: 0.0, yaw: 0.0}
faults:
  - {rotor: 1, k: 0.7, start: 1.0, end: null}
delays: none
controller: aftsmc
estimator: mm
