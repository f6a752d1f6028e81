# A user's own arm (examples/six_joint_description, a UR5-like description
# as third-party ones come) driven on its three pitch joints, the others
# locked; README, "Bring your own arm".
name: six-joint-arm
description: a third-party-style arm, three pitch joints driven
duration_s: 4.0
controller_params: any-arm.yaml
plant:
  arm:
    model_file: package://six_joint_description/urdf/six_joint_arm.urdf
    package_xml: [six_joint_description/package.xml]
    driven_joints: [shoulder_lift_joint, elbow_joint, wrist_1_joint]
    locked_positions: {shoulder_pan_joint: 0.0, wrist_2_joint: 0.5}
    tool_frame: tool0
  gravity_compensation: 0.9
reference:
  offset: [-0.5, 0.8, 0.3]
  amplitude: [0.3, 0.4, 0.4]
  frequency_hz: 0.2
  phase: [0.0, 0.785, 1.571]
initial_offset: [0.1, -0.1, 0.1]
constraints: {position_rad: [2.5, 2.5, 2.5], velocity_rad_s: [1.5, 1.5, 1.5]}
