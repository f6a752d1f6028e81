# The constraint design of docs/method.md §14.5 without the bound on the
# nominal's jerk (main at 7e01a5b): it kept the limits in 197 of the
# constraint study's 200 draws (worst 0.068 rad/s over, payloads ≥ 1.8 kg).
#   python docs/experiments/constraint_study.py --params drake_smpc/params/v2-guarded-no-jerk.yaml ...
mpc:
  input_rate_limit: 0.0
