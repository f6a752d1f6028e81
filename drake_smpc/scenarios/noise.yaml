# Scenario 'noise' (docs/method.md §8): the nominal experiment with one change.
name: noise
description: 2 % relative observation error on joint positions, redrawn every 1 ms
duration_s: 10.0
seed: 0
reference:          # q_d,i(t) = offset_i + amplitude_i * sin(2π frequency_hz t + phase_i)
  offset: [0.5, 0.3, -0.2]
  amplitude: [0.4, 0.5, 0.4]
  frequency_hz: 0.2
  phase: [0.0, 0.785, 1.571]
initial_offset: [0.15, -0.15, 0.15]     # q(0) - q_d(0), q̇(0) = 0
constraints: {position_rad: [1.5, 2.0, 2.0], velocity_rad_s: [1.5, 1.5, 1.5]}
plant: {model: xmate7pro_like_3dof, payload_kg: 0.0, gravity_compensation: 0.9}
disturbance: {amplitude_nm: 0.0}        # uniform random torque, redrawn every 1 ms
observation_noise: {relative: 0.02}     # q_meas = q (1 + relative ξ), ξ ~ U(-1, 1) every 1 ms
# The signal is held for 1 ms, so the integrator must stop at every
# redraw anyway: fixed-step RK2 at the hold period is the fastest candidate
# within the tolerances (settling time ±0.01 s, steady RMSE ±5 %) of a
# 1e-7-accuracy reference run, moves them by 0.000 s and 0.00 % here at
# 60 % of the error-controlled default's cost; RK3 costs 1.5×
# more, Euler breaks the RMSE tolerance (docs/experiments/integrators.py;
# table in the README, "Performance").
# No simulator_config: a scenario with a held signal integrates like this
# by itself (config/scenario.py, derived_simulator_config).
