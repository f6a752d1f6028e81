# The v2 design before the constraint guarantee (main at 2acde94), kept so
# that its figures can be rerun side by side with the default:
#   drake-smpc sweep --params drake_smpc/params/v2-unguarded.yaml ...
# The pieces of docs/method.md §14.5 are off (and δ_v is back at 0.05): the MPC's braking
# and velocity-approach rows, and the auxiliary controller's constraint layer. Every other value
# is controllers.yaml's.
mpc:
  rate_rows_exempt_braking: false
  backup_solver: none   # OSQP, then (19), as at 2acde94
  velocity_margin_rad_s: 0.05
  braking_rows: false
  velocity_approach_rate: 0.0
  input_rate_limit: 0.0
auxiliary:
  inertia_model_payload_kg: 0.0   # M̂ of the bare arm, as at 2acde94
  prediction_gain: 300.0
  constraint_layer: {enabled: false}
