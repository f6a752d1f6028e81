# The jerk rows always on (docs/method.md §14.5): |τ̄_j − τ̄_{j−1}| ≤ J Δt,
# J = 200 rad/s³, at every update, not only near the speed limits as the
# default schedules them (w = 0.2 rad/s). Rerun side by side:
#   python docs/experiments/constraint_study.py --params drake_smpc/params/jerk-bound.yaml ...
mpc:
  rate_rows_exempt_braking: false
  backup_solver: none   # OSQP, then (19), as when it was measured (22ecf32)
  input_rate_limit: 200.0
  input_rate_limit_band_rad_s: 0.0
auxiliary:
  inertia_model_payload_kg: 0.0   # M̂ of the bare arm, as when it was measured (22ecf32)
  prediction_gain: 300.0
