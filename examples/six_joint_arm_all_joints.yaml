# The same arm as six_joint_arm.yaml with all six joints driven (README,
# "Bring your own arm"); the same parameter file, no per-arm tuning.
name: six-joint-arm-all-joints
description: a third-party-style arm, all six joints driven
duration_s: 4.0
controller_params: any-arm.yaml
plant:
  arm:
    model_file: package://six_joint_description/urdf/six_joint_arm.urdf
    package_xml: [six_joint_description/package.xml]
    tool_frame: tool0
  gravity_compensation: 0.9
reference:
  offset: [0.0, -0.5, 0.8, 0.3, 0.0, 0.0]
  amplitude: [0.3, 0.3, 0.4, 0.4, 0.3, 0.3]
  frequency_hz: 0.2
  phase: [0.0, 0.0, 0.785, 1.571, 2.0, 3.0]
initial_offset: [0.1, 0.1, -0.1, 0.1, -0.1, 0.1]
constraints:
  position_rad: [2.5, 2.5, 2.5, 2.5, 2.5, 2.5]
  velocity_rad_s: [1.5, 1.5, 1.5, 1.5, 1.5, 1.5]
