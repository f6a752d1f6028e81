# A Panda-like arm (examples/panda_like_description, written the way
# third-party descriptions are: one-sided ranges on joints 4 and 6, a mimic
# finger joint, safety_controller tags) driven on joints 2, 4, 6 like the
# paper's arm; the others and the fingers locked. The constraints are the
# model's own ranges and speed limits; README, "Bring your own arm".
name: panda-like-arm
description: a Panda-like arm, joints 2, 4, 6 driven
duration_s: 4.0
controller_params: any-arm.yaml
plant:
  arm:
    model_file: package://panda_like_description/urdf/panda_like.urdf
    package_xml: [panda_like_description/package.xml]
    driven_joints: [panda_joint2, panda_joint4, panda_joint6]
    locked_positions: {panda_joint7: 0.785}
    tool_frame: panda_hand_tcp
  gravity_compensation: 1.0
reference:
  offset: [0.0, -1.9, 1.9]
  amplitude: [0.4, 0.5, 0.5]
  frequency_hz: 0.2
  phase: [0.0, 0.785, 1.571]
initial_offset: [0.1, -0.1, 0.1]
