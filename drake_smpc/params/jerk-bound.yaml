# The default design plus a bound on the nominal's jerk (docs/method.md
# §14.5): |τ̄_j − τ̄_{j−1}| ≤ J Δt, J = 200 rad/s³ (ū = 10 rad/s² in 50 ms,
# the horizon). An option under study, not yet the default: it removed the
# three failures of the constraint study's default run, and its cost on
# the named scenarios and the sweeps is not fully measured.
#   python docs/experiments/constraint_study.py --params drake_smpc/params/jerk-bound.yaml ...
mpc:
  input_rate_limit: 200.0
