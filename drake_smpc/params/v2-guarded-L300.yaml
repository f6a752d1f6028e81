# The first constraint design of docs/method.md §14.5 (main at 67d8ef5):
# braking and approach rows, the constraint layer, δ_v = 0.15 rad/s, and
# the identifier's L = 300 1/s everywhere (no raised gain near the speed
# limits), no jerk bound. It kept the limits in 93 of the constraint study's first 100
# draws (worst 0.185 rad/s over). Rerun side by side:
#   python docs/experiments/constraint_study.py --params drake_smpc/params/v2-guarded-L300.yaml ...
mpc:
  rate_rows_exempt_braking: false
  backup_solver: none   # OSQP, then (19), as at 67d8ef5
  input_rate_limit: 0.0
auxiliary:
  inertia_model_payload_kg: 0.0   # M̂ of the bare arm, as at 67d8ef5
  prediction_gain: 300.0
  constraint_layer:
    prediction_gain: 300.0
