# The constraint study's base scenario (docs/method.md §14.5): the nominal
# scenario, 4 s, logged at 1 ms so the limit check sees every excursion.
# The draw model `reference` (drake_smpc/draws/reference.yaml) replaces its
# reference, start state, arm and gravity compensation run by run.
name: constraint-study
description: base of the constraint study (drawn references and arms)
duration_s: 4.0
log_period_s: 0.001
seed: 0
initial_offset: [0.0, 0.0, 0.0]
constraints: {position_rad: [1.5, 2.0, 2.0], velocity_rad_s: [1.5, 1.5, 1.5]}
plant: {model: xmate7pro_like_3dof, payload_kg: 0.0, gravity_compensation: 0.9}
disturbance: {amplitude_nm: 0.0}
observation_noise: {relative: 0.0}
