# The default design plus a bound on the nominal's jerk (docs/method.md
# §14.5): |τ̄_j − τ̄_{j−1}| ≤ J Δt, J = 200 rad/s³ (ū in 50 ms). It kept the
# limits in all 200 constraint-study draws (the default: 197), but is not
# the default yet: with it two tests fail (CMPC settles a joint before
# SM-ATMPC on one scenario; a progress-callback time moves).
#   python docs/experiments/constraint_study.py --params drake_smpc/params/jerk-bound.yaml ...
mpc:
  input_rate_limit: 200.0
