name: x450_hover
description: RflyMAD's X450 (msg_configs/vehicles/rflymad_x450.yaml) hovering at the reference;
  motor 1 (front right) loses 30 % of its thrust at t = 1 s, as hover_fault does on the OS4.
vehicle: rflymad_x450
duration: 10.0
control_rate: 200.0
reference: {x: 0.0, y: 0.0, z: 0.0, yaw: 0.0}
faults:
  - {rotor: 1, k: 0.7, start: 1.0, end: null}
delays: none
