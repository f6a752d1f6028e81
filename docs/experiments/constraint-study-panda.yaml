# The constraint study on the Panda-like arm's joints 2, 4, 6
# (examples/panda_like_arm.yaml): the same draw model `reference` as
# constraint-study.yaml, references drawn about the middle of each of its
# (one-sided) ranges, the model's own ranges and speed limits as the
# constraints, its parameter file any-arm.yaml (add --params
# docs/experiments/joint-ranges-input.yaml for ū sized over the ranges):
#   .venv/bin/python docs/experiments/constraint_study.py --draws 200 \
#       --base docs/experiments/constraint-study-panda.yaml \
#       --controllers sm-atmpc,cmpc --out out/constraint_study_panda
name: constraint-study-panda
description: base of the constraint study on the Panda-like arm
duration_s: 4.0
log_period_s: 0.001
seed: 0
controller_params: any-arm.yaml
initial_offset: [0.0, 0.0, 0.0]
plant:
  arm:
    model_file: package://panda_like_description/urdf/panda_like.urdf
    package_xml: [../../examples/panda_like_description/package.xml]
    driven_joints: [panda_joint2, panda_joint4, panda_joint6]
    locked_positions: {panda_joint7: 0.785}
    tool_frame: panda_hand_tcp
  payload_kg: 0.0
  gravity_compensation: 1.0
reference:
  offset: [0.0, -1.9, 1.9]
  amplitude: [0.4, 0.5, 0.5]
disturbance: {amplitude_nm: 0.0}
observation_noise: {relative: 0.0}
