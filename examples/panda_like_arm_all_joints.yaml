# The Panda-like arm of panda_like_arm.yaml with all seven arm joints
# driven, the fingers (a coupled pair) locked together; the same
# parameter file, the model's own ranges and speed limits.
name: panda-like-arm-all-joints
description: a Panda-like arm, all seven joints driven
duration_s: 4.0
controller_params: any-arm.yaml
plant:
  arm:
    model_file: package://panda_like_description/urdf/panda_like.urdf
    package_xml: [panda_like_description/package.xml]
    driven_joints: [panda_joint1, panda_joint2, panda_joint3, panda_joint4,
                    panda_joint5, panda_joint6, panda_joint7]
    locked_positions: {panda_finger_joint1: 0.02}
    tool_frame: panda_hand_tcp
  gravity_compensation: 1.0
reference:
  offset: [0.0, -0.3, 0.0, -2.0, 0.0, 1.9, 0.785]
  amplitude: [0.4, 0.4, 0.4, 0.5, 0.4, 0.5, 0.4]
  frequency_hz: 0.2
  phase: [0.0, 0.785, 1.571, 2.356, 3.142, 3.927, 4.712]
initial_offset: [0.1, -0.1, 0.1, -0.1, 0.1, 0.1, -0.1]
