# Topic map: the topic, type and QoS of every role in the graph. This is the simulation's.
# QoS profiles: reliability (reliable | best_effort), history (keep_all | keep_last), depth,
# durability (volatile | transient_local). The lockstep graph needs `contract` (nothing lost).
qos_profiles:
  contract: {reliability: reliable, history: keep_all, depth: 1000, durability: volatile}
  sensor_data: {reliability: best_effort, history: keep_last, depth: 5, durability: volatile}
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
  # (v3) the sensor suite (the plant, with sensors.imu / sensors.mocap) and the state estimator
  imu:            {name: /imu, type: sensor_msgs/msg/Imu, qos: contract}
  mocap:          {name: /mocap/pose, type: geometry_msgs/msg/PoseStamped, qos: contract}
  sensors_sent:   {name: /quad/sensors_sent, type: sensor_msgs/msg/JointState, qos: contract}
  state_estimate: {name: /quad/odom_est, type: nav_msgs/msg/Odometry, qos: contract}
