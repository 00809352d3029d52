name: nominal
description: The {10 m, 10 m} step with healthy rotors and undelayed feedback.
duration: 20.0
control_rate: 200.0
initial_state: {}
reference: {x: 10.0, y: 10.0, z: 0.0, yaw: 0.0}
faults: []
delays: none
