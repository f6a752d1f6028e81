# Scenario 'seven-joint': all seven joints of the xMate7-Pro-like arm (not
# in the paper, which drives joints 2, 4, 6). The pitch joints 2, 4, 6 move
# as in 'nominal'; the roll joints 1, 3, 5, 7 swing by ±0.3 rad. It runs the
# parameter file that serves any arm (M̂(q̄), one gain per joint in 1/s);
# params/controllers_7dof.yaml is the constant-M̂ design before it.
name: seven-joint
description: every joint of the 7-DOF arm tracks a sinusoid
duration_s: 10.0
seed: 0
controller_params: any-arm.yaml
reference:
  offset: [0.0, 0.5, 0.0, 0.3, 0.0, -0.2, 0.0]
  amplitude: [0.3, 0.4, 0.3, 0.5, 0.3, 0.4, 0.3]
  frequency_hz: 0.2
  phase: [0.0, 0.0, 1.0, 0.785, 2.0, 1.571, 3.0]
initial_offset: [0.1, 0.15, -0.1, -0.15, 0.1, 0.15, -0.1]
constraints:
  position_rad: [2.5, 1.5, 2.5, 2.0, 2.5, 2.0, 3.0]
  velocity_rad_s: [1.5, 1.5, 1.5, 1.5, 1.5, 1.5, 1.5]
plant: {model: xmate7pro_like, payload_kg: 0.0, gravity_compensation: 0.9}
disturbance: {amplitude_nm: 0.0}
observation_noise: {relative: 0.0}
