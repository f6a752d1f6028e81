# The first reconstruction's parameter set (reconstruction v1), kept so that
# every figure can be rerun side by side with the default:
#   drake-smpc compare --params drake_smpc/params/reconstruction-v1.yaml ...
# It is the paper's table (docs/method.md §10) with docs/method.md's reading of the
# open parts of the auxiliary controller: K2 in torque units, B̂ learned from
# zero, the gradient-surrogate law e_a = a2 z (§4.5), Γ_f = 500.
# PAPER = printed in the paper; RECON/PROPOSED = docs/method.md's reconstruction.
hofa:
  a0: []          # PROPOSED: A0 = A1 = 0 (double integrator)
  a1: []
mpc:
  period_s: 0.01            # PAPER: Δt
  horizon_s: 0.05           # PAPER: T (N = 5)
  sliding_gain: []          # PROPOSED: c = 8 for every joint
  default_sliding_gain: 8.0
  reaching_gain: 20.0       # PROPOSED: k_s
  stage_weight: 1000.0      # PROPOSED: Q_s = 1e3 I
  terminal_weight_margin: 0.05   # PROPOSED: ε in P, condition (17)
  input_regularization: 0.01     # PROPOSED: ρ
  position_margin_rad: 0.05      # PROPOSED: δ_q
  velocity_margin_rad_s: 0.05    # PROPOSED: δ_v
  max_nominal_input: 30.0        # PROPOSED: ū [rad/s²]
  braking_rows: false       # v1: the state box alone (docs/method.md §14.5)
  velocity_approach_rate: 0.0
  input_rate_limit: 0.0
  soft_constraints: false    # hard rows + fallback (19); slacks cost OSQP 15x the iterations
  backup_solver: none       # v1: OSQP, then (19)
  slack_quadratic_weight: 1.0e6
  slack_linear_weight: 1.0e4
  osqp:                      # PROPOSED: eps as docs/method.md §3.4; adaptive ρ
    eps_abs: 1.0e-7          # every 10 iterations (deterministic; Drake's
    eps_rel: 1.0e-7          # 100 comes too late for these small QPs)
    max_iter: 4000
    polishing: false
    adaptive_rho: true
    adaptive_rho_interval: 10
    check_termination: 5
auxiliary:
  tube_amplitude: 3.0       # PAPER: γ = 3 e^{-0.4 t} + 0.5
  tube_decay_rate: 0.4
  tube_floor: 0.5
  k1: [1.5, 1.0, 1.0]       # PAPER
  k2: [25.0, 6.0, 10.0]     # PAPER
  tube_clip: 1.0e-6         # RECON: |x_e / γ| clipped to 1 - tube_clip
  node_growth_period_s: 0.01
  feedback_units: torque    # RECON (docs/method.md §4.4): τ_fb = −K2 z − â1 χ1 [N·m]
  inertia_prior: false      # B̂ learned from zero
  inertia_estimate_kg_m2: []
  inertia_model_payload_kg: 0.0   # M̂ of the bare arm, as v1 had it
  adaptation_error: tube    # RECON (docs/method.md §4.5): e_a = a2 z
  prediction_gain: 84.0     # unused with the tube error
  constraint_layer: {enabled: false}   # v1 has no commanded acceleration
  f_network:                # F̂(X): 8 initial nodes (PAPER)
    capacity: 40            # PROPOSED: l_max,F
    variance: 25.0          # PAPER
    growth_threshold: 0.8   # PAPER: Φ_f
    growth_neighbours: 6    # PAPER: m_f0
    center_memory: 0.4      # PAPER: o_f
    learning_rate: 500.0    # PROPOSED: Γ_f
    sigma_modification: 0.001   # PROPOSED: σ_f
  b_network:                # B̂(q): 2 initial nodes (PAPER)
    capacity: 10            # PROPOSED: l_max,B
    variance: 25.0          # PAPER
    growth_threshold: 0.7   # PAPER: Φ_B
    growth_neighbours: 3    # PAPER: m_B0
    center_memory: 0.2      # PAPER: o_B
    learning_rate: 2.0      # PROPOSED: Γ_B
    sigma_modification: 0.01    # PROPOSED: σ_B
# ---------------------------------------------------------------- baselines
pd:                         # PAPER §4 / docs/method.md §7.1
  k1_base: 2.0              # K_1f
  k1_boost: 3.0             # k1 = 1 + 3 e^{-5 ||z1||}
  k1_boost_rate: 5.0
  kp: [25.0, 10.0, 18.0]
  kq: [18.0, 8.0, 10.0]     # +K_q q̇ as printed
  position_error_sign: -1.0 # "−z1" as printed
annc:                       # PAPER §4 / docs/method.md §7.2
  k1: [1.5, 1.0, 1.0]
  kp: [18.0, 10.0, 8.0]
  variance: 25.0            # 64 fixed nodes
  learning_rate: 50.0       # PROPOSED: Γ_w
  sigma_modification: 0.001 # PROPOSED: σ_w
  position_error_sign: -1.0
cmpc:                       # docs/method.md §3.6: same nominal model, limits, aux
  cmpc:   {position_weight: 100.0, velocity_weight: 1.0, input_weight: 0.01, horizon_s: 0.05}
  cmpc-2: {position_weight: 100.0, velocity_weight: 1.0, input_weight: 0.05, horizon_s: 0.05}  # PAPER: R2
  cmpc-3: {position_weight: 100.0, velocity_weight: 1.0, input_weight: 0.01, horizon_s: 0.08}  # PAPER: T2
computed_torque:            # Drake's InverseDynamicsController, PROPOSED gains:
  kp: 300.0                 # PID poles all at -10 rad/s with a perfect model:
  kd: 30.0                  # (s + 10)^3 = s^3 + kd s^2 + kp s + ki
  ki: 1000.0
  model_mass_error: -0.2    # controller plant masses 20 % low
