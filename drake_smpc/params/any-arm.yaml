# One parameter file for any arm and any number of driven joints (README,
# "Bring your own arm"): the paper's table (controllers.yaml, docs/method.md
# §10) with every per-joint gain a rate in 1/s and the inertia estimate the
# controller's model of the arm at the nominal configuration, M̂(q̄)
# (docs/method.md §14.2). Nothing in it is tuned to one arm.
# PAPER = printed in the paper; RECON/PROPOSED = docs/method.md's reconstruction.
hofa:
  a0: []          # PROPOSED: A0 = A1 = 0 (double integrator)
  a1: []
mpc:
  period_s: 0.01            # PAPER: Δt
  horizon_s: 0.05           # PAPER: T (N = 5)
  sliding_gain: []          # PROPOSED: c = default_sliding_gain for every joint
  default_sliding_gain: 10.0   # PROPOSED (v1: 8): nominal at 0.01 rad by 0.27 s
  reaching_gain: 20.0       # PROPOSED: k_s
  stage_weight: 1000.0      # PROPOSED: Q_s = 1e3 I
  terminal_weight_margin: 0.05   # PROPOSED: ε in P, condition (17)
  input_regularization: 0.01     # PROPOSED: ρ
  position_margin_rad: 0.05      # PROPOSED: δ_q
  velocity_margin_rad_s: 0.15    # PROPOSED: δ_v (v2 before §14.5: 0.05); room for the arm's lead, §14.5
  max_nominal_input: 10.0        # PROPOSED: ū [rad/s²] at most (v1: 30)
  # PROPOSED (§14.7): ū from the arm, so that M̂(q_d(0)) ū of every joint at
  # once takes at most half of any joint's effort limit (the paper's arm:
  # 46 % at 10 rad/s², so ū stays 10 there, on seven-joint and on the
  # examples' six-joint arm); a weaker arm gets a smaller ū.
  max_nominal_input_effort_share: 0.5
  braking_rows: true        # PROPOSED (§14.5): |q̄ + (q̄̇max/ū) q̄̇| ≤ q̄max, feasible for any reference
  velocity_approach_rate: 10.0   # PROPOSED (§14.5): κ_n [1/s], the nominal nears q̄̇max exponentially
  input_rate_limit: 200.0        # PROPOSED (§14.5): J [rad/s³], ū reached in 50 ms
  input_rate_limit_band_rad_s: 0.2   # w: the J rows bind once a nominal speed is within w of q̄̇max, off below 2w
  rate_rows_exempt_braking: true     # PROPOSED (§14.5): no J rows on a joint whose braking row is within a horizon's reach
  backup_solver: clarabel   # PROPOSED (§14.5): a program OSQP does not solve goes to Clarabel before (19)
  soft_constraints: false    # hard rows + fallback (19); slacks cost OSQP 15x the iterations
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
  k1: []                    # every joint default_k1
  k2: []
  default_k1: 1.0           # PROPOSED [1/s]: the paper's joints 4 and 6
  default_k2: 10.0          # PROPOSED [1/s]: K2/γ ≥ 10/3.5 at t = 0, 20 at the floor
  tube_clip: 1.0e-6         # RECON: |x_e / γ| clipped to 1 - tube_clip
  node_growth_period_s: 0.01
  # PROPOSED (README "Design choices"; the first reconstruction's choices
  # are in reconstruction-v1.yaml): K2 acts through the inertia estimate M̂
  # (the nominal arm's M(q_d(0))), so K2/γ is every joint's bandwidth [1/s];
  # B̂ = M̂ + network; the networks learn from the prediction error of a
  # series-parallel identifier, whose modes s² + L s + ω² (ω² = Γ_f) do not
  # depend on K2 or γ: ω = 100 rad/s. On an arm whose inertia differs from
  # M̂ the pair is s² + λ L s + λ ω² for each eigenvalue λ of M⁻¹M̂.
  feedback_units: acceleration
  inertia_prior: true
  inertia_estimate_kg_m2: []      # empty: the model's M(q̄), below
  # PROPOSED (§14.2): M̂ = M(q̄) of the controller's model of the arm,
  # refreshed every 10 ms from the nominal configuration. A constant
  # M(q_d(0)) leaves the roll joints of a 7-joint arm with λ(M⁻¹M̂) up to
  # ~16 (controllers_7dof.yaml had to lower L and ω for it); with M(q̄) λ only
  # spans the class's mass and payload error, on any arm.
  inertia_model: configuration
  inertia_update_period_s: 0.01
  # PROPOSED (§14.5): the controller's model of the arm carries 0.5 kg at
  # the flange. Over the sweep's ±30 % masses and 0–2 kg payloads λ is then
  # 0.37–2.92 (bare model: 0.18–1.43; the ratio is the class's, the model
  # payload only moves it): 0.5 kg is its geometric middle, so the heavy
  # arms' λ, which sets how far the arm can run ahead of its commanded
  # motion, doubles (seed 11's draw 60: 0.23 rad/s over with a bare model,
  # 0.18 inside). params/no-payload-model.yaml is the design before.
  inertia_model_payload_kg: 0.5
  adaptation_error: prediction
  # L [1/s]: the nominal arm's λ reaches 2.04 with the model payload, so
  # λL ≤ 408 1/s keeps the loop's fastest mode below 500 1/s
  # (tests/test_stiffness.py); damping ζ = L√λ/(2ω) ≥ 0.61 over the class.
  prediction_gain: 200.0
  constraint_layer:         # PROPOSED (docs/method.md §14.5): barriers on the measured state
    enabled: true
    velocity_rate: 30.0     # κ_v [1/s] ≥ κ_n: never binds on a nominal motion
    position_rate: 20.0     # κ_p [1/s] ≥ 2ū/q̄̇max and √(ū/Δq): likewise (§14.5)
    position_margin_rad: 0.01
    velocity_margin_rad_s: 0.05   # barrier at 1.45 rad/s, the nominal at 1.35
    # L_c [1/s] near the speed limit (§14.5): after a step d in the unlearned
    # acceleration (another joint braking, coupled through M ≠ M̂) the arm
    # runs ahead by ≈ d/(λ L), λ = λ_min(M⁻¹M̂) = 0.18 over the sweep's arms;
    # d ≈ ‖M⁻¹M̂ − I‖ ū ≈ 14 rad/s² must fit in the 0.15 rad/s between the
    # nominal's speed limit and the arm's: L ≥ 520, twice that. L = 300 left
    # 0.19 rad/s over (params/v2-guarded-L300.yaml).
    prediction_gain: 1000.0
    # w: one L for all joints rises from 300 to L_c as the fastest nominal
    # joint goes from 1.05 to 1.25 rad/s, so the loop away from the limits
    # keeps its modes (< 500 1/s, tests/test_stiffness.py); per-joint gains
    # made M⁻¹M̂ diag(L) unstable on a payload arm (§14.5).
    prediction_gain_band_rad_s: 0.2
  f_network:                # F̂(X): 8 initial nodes (PAPER)
    capacity: 40            # PROPOSED: l_max,F
    variance: 25.0          # PAPER
    growth_threshold: 0.8   # PAPER: Φ_f
    growth_neighbours: 6    # PAPER: m_f0
    center_memory: 0.4      # PAPER: o_f
    learning_rate: 10000.0  # PROPOSED: ω² of the identifier [1/s²]
    sigma_modification: 0.0001  # PROPOSED: σ_f
  b_network:                # B̂(q): 2 initial nodes (PAPER)
    capacity: 10            # PROPOSED: l_max,B
    variance: 25.0          # PAPER
    growth_threshold: 0.7   # PAPER: Φ_B
    growth_neighbours: 3    # PAPER: m_B0
    center_memory: 0.2      # PAPER: o_B
    learning_rate: 100.0    # PROPOSED: Γ_B (normalised, 1/s²)
    sigma_modification: 0.001   # PROPOSED: σ_B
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
