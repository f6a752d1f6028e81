# Controller parameters for all seven joints of the xMate7-Pro-like arm
# (scenario 'seven-joint'). The paper's table (docs/method.md §10) for joints
# 2, 4, 6; the roll joints 1, 3, 5, 7 get PROPOSED gains scaled to their
# much smaller inertia.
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
  velocity_margin_rad_s: 0.15    # PROPOSED: δ_v, as controllers.yaml (§14.5)
  max_nominal_input: 10.0        # PROPOSED: ū [rad/s²] (v1: 30); M̂ ū uses < 45 % of the effort limits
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
  k1: [1.0, 1.5, 1.0, 1.0, 1.0, 1.0, 1.0]      # joints 2, 4, 6: PAPER
  # Joints 2, 4, 6: PAPER. With K2 in acceleration units (through M̂) the
  # roll joints need no scaling to their small inertia: PROPOSED 10 1/s,
  # joint 6's value. (The torque-unit set of reconstruction v1 was
  # [10, 25, 3, 6, 1, 10, 0.3] with the F̂ rates of joints 5 and 7 scaled by
  # 0.4 and 0.067 to tame the wrist-roll modes.)
  k2: [10.0, 25.0, 10.0, 6.0, 10.0, 10.0, 10.0]
  tube_clip: 1.0e-6         # RECON: |x_e / γ| clipped to 1 - tube_clip
  node_growth_period_s: 0.01
  feedback_units: acceleration    # PROPOSED, as controllers.yaml
  inertia_prior: true
  inertia_estimate_kg_m2: []      # the nominal arm's M(q_d(0))
  inertia_model: constant         # stated, so that --params over any-arm.yaml reruns this design
  inertia_model_payload_kg: 0.0   # the scenario carries no payload
  adaptation_error: prediction
  # L [1/s]: ζ = 0.7 at ω = 60 rad/s, not the 3-joint set's ω = 100, ζ = 1.5.
  # The constant M̂ models the roll joints' configuration-dependent inertia
  # poorly (λ of M⁻¹M̂ up to ~16), and the identifier's fast root is ~L λ:
  # with L = 300 it reached 4830 1/s and the run took 18 486 steps, with
  # L = 84 it takes 6314 (same settling, limits and tube). This scenario
  # carries no payload, so it does not need the wider damping margin.
  prediction_gain: 84.0
  constraint_layer:
    # No raised identifier gain near the limits: L_c λ would reach ~16 000
    # 1/s on the roll joints with the constant M̂ (λ up to ~16); not sized
    # for this arm yet (a configuration-dependent M̂ first).
    prediction_gain: 84.0
  f_network:                # F̂(X): 8 initial nodes (PAPER)
    capacity: 40            # PROPOSED: l_max,F
    variance: 25.0          # PAPER
    growth_threshold: 0.8   # PAPER: Φ_f
    growth_neighbours: 6    # PAPER: m_f0
    center_memory: 0.4      # PAPER: o_f
    learning_rate: 3600.0   # PROPOSED: ω² of the identifier [1/s²]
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
# The paper's baselines are printed for 3 joints only; for 7 joints only
# SM-ATMPC, the CMPC variants and computed torque are configured.
cmpc:
  cmpc:   {position_weight: 100.0, velocity_weight: 1.0, input_weight: 0.01, horizon_s: 0.05}
  cmpc-2: {position_weight: 100.0, velocity_weight: 1.0, input_weight: 0.05, horizon_s: 0.05}
  cmpc-3: {position_weight: 100.0, velocity_weight: 1.0, input_weight: 0.01, horizon_s: 0.08}
computed_torque: {kp: 300.0, kd: 30.0, ki: 1000.0, model_mass_error: -0.2}
