# The constraint study in the servo form (docs/method.md §15): the robot at 1 kHz with 1 ms latency,
# else constraint-study.yaml.
name: constraint-study-servo
description: base of the constraint study (drawn references and arms)
duration_s: 4.0
log_period_s: 0.001
seed: 0
initial_offset: [0.0, 0.0, 0.0]
constraints: {position_rad: [1.5, 2.0, 2.0], velocity_rad_s: [1.5, 1.5, 1.5]}
plant: {model: xmate7pro_like_3dof, payload_kg: 0.0, gravity_compensation: 0.9}
disturbance: {amplitude_nm: 0.0}
observation_noise: {relative: 0.0}
servo: {period_s: 0.001, latency_s: 0.001, position_resolution_rad: 6.0e-6, velocity: differentiated, velocity_filter_hz: 200}
