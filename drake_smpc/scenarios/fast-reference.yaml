# Scenario 'fast-reference' (docs/method.md §14.5): a reference whose peak
# speed is 120 % of the velocity limit on every joint, with an unmodelled
# payload. The reference itself is infeasible; the limits must still hold
# (the run warns once and records reference_outside_limits_s).
name: fast-reference
description: peak reference speed 120 % of the velocity limit, 1 kg payload
duration_s: 10.0
seed: 0
reference:          # amplitude 1.2 · 1.5 rad/s / (2π · 0.25 Hz) = 1.146 rad
  offset: [0.2, 0.0, 0.0]
  amplitude: [1.146, 1.146, 1.146]
  frequency_hz: 0.25
  phase: [0.0, 0.785, 1.571]
initial_offset: [0.15, -0.15, 0.15]
constraints: {position_rad: [1.5, 2.0, 2.0], velocity_rad_s: [1.5, 1.5, 1.5]}
plant: {model: xmate7pro_like_3dof, payload_kg: 1.0, gravity_compensation: 0.9}
disturbance: {amplitude_nm: 0.0}
observation_noise: {relative: 0.0}
