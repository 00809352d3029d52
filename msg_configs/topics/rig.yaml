# Topic map for a real rig: a motion-capture pose (vrpn_mocap: geometry_msgs/PoseStamped in
# `world`, stamped with the time it describes) and an IMU (sensor_msgs/Imu in base_link), both
# with sensor-data QoS (best effort), feed the state_estimator node; the graph's own topics keep
# their names. Use it without the plant, on the wall clock, with a scenario that names a
# state_estimator:   quad-ftc run SCENARIO --realtime --no-plant --topics rig
# The sensors' rates need not divide the control rate (the rules of sensors.imu and
# sensors.mocap bind simulated sensors only).
qos_profiles:
  contract: {reliability: reliable, history: keep_all, depth: 1000, durability: volatile}
  # Best effort, as sensors publish; 50 deep (50 ms of a 1 kHz IMU) so that a node busy for a
  # moment finds the samples still queued instead of overwritten.
  sensor_data: {reliability: best_effort, history: keep_last, depth: 50, durability: volatile}
topics:
  clock:          {name: /clock, type: rosgraph_msgs/msg/Clock, qos: contract}
  state_in:       {name: /quad/odom, type: nav_msgs/msg/Odometry, qos: contract}
  state_delayed:  {name: /quad/odom_delayed, type: nav_msgs/msg/Odometry, qos: contract}
  effort:         {name: /quad/control_effort, type: geometry_msgs/msg/WrenchStamped, qos: contract}
  thrust_cmd:     {name: /quad/thrust_cmd, type: sensor_msgs/msg/JointState, qos: contract}
  thrust_applied: {name: /quad/thrust_applied, type: sensor_msgs/msg/JointState, qos: contract}
  fault_state:    {name: /quad/fault_state, type: sensor_msgs/msg/JointState, qos: contract}
  reference:      {name: /quad/reference, type: geometry_msgs/msg/PoseStamped, qos: contract}
  markers:        {name: /quad/markers, type: visualization_msgs/msg/MarkerArray, qos: contract}
  disturbance:    {name: /quad/disturbance, type: geometry_msgs/msg/WrenchStamped, qos: contract}
  diagnostics:    {name: /diagnostics, type: diagnostic_msgs/msg/DiagnosticArray, qos: contract}
  fault_estimate: {name: /quad/fault_estimate, type: sensor_msgs/msg/JointState, qos: contract}
  fault_stuck_thrust: {name: /quad/fault_stuck_thrust, type: sensor_msgs/msg/JointState, qos: contract}
  imu:            {name: /imu/data, type: sensor_msgs/msg/Imu, qos: sensor_data}
  mocap:          {name: /vrpn_mocap/quad/pose, type: geometry_msgs/msg/PoseStamped, qos: sensor_data}
  sensors_sent:   {name: /quad/sensors_sent, type: sensor_msgs/msg/JointState, qos: contract}
  state_estimate: {name: /quad/odom_est, type: nav_msgs/msg/Odometry, qos: contract}
