# ū sized over the driven joints' whole ranges, after gravity
# (mpc.max_nominal_input_configurations: joint_ranges, docs/method.md
# §14.8), over the scenario's table: for arms whose shoulder is weak
# against their own weight (the Panda-like arm: ū 2.0 rad/s² instead of
# 8.4). Used by the Panda-like constraint study:
#   .venv/bin/python docs/experiments/constraint_study.py --draws 200 \
#       --base docs/experiments/constraint-study-panda.yaml \
#       --params docs/experiments/joint-ranges-input.yaml \
#       --controllers sm-atmpc,cmpc --out docs/results/panda_like/constraint_study
mpc:
  max_nominal_input_configurations: joint_ranges
