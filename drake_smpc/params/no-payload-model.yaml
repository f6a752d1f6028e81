# The design at 22ecf32: the controller's model of the arm carries no
# payload, M̂ = M(q_d(0)) of the bare nominal arm (docs/method.md §14.5). It
# kept the limits in 200 of 200 seed-7 study draws and 99 of 100 seed-11
# draws (draw 60: 0.23 rad/s over). Rerun side by side:
#   python docs/experiments/constraint_study.py --params drake_smpc/params/no-payload-model.yaml ...
mpc:
  rate_rows_exempt_braking: false
  backup_solver: none   # OSQP, then (19), as at 22ecf32
auxiliary:
  inertia_model_payload_kg: 0.0
  prediction_gain: 300.0
