# Scenario 'reference-change' (the paper's Fig. 6): the desired trajectory
# switches between waypoints by rest-to-rest quintic segments of 2 s each.
name: reference-change
description: quintic moves between waypoints every 2 s (a changing reference)
duration_s: 10.0
seed: 0
reference: !QuinticWaypoints
  waypoints:
    - [0.5, 0.3, -0.2]
    - [0.9, 0.8, 0.2]
    - [0.2, -0.2, -0.5]
    - [0.8, 0.5, 0.1]
    - [0.5, 0.3, -0.2]
  segment_duration_s: 2.0
initial_offset: [0.15, -0.15, 0.15]     # q(0) - q_d(0), q̇(0) = 0
constraints: {position_rad: [1.5, 2.0, 2.0], velocity_rad_s: [1.5, 1.5, 1.5]}
plant: {model: xmate7pro_like_3dof, payload_kg: 0.0, gravity_compensation: 0.9}
disturbance: {amplitude_nm: 0.0}
observation_noise: {relative: 0.0}
