<?xml version="1.0"?>
<package format="3">
  <name>panda_like_description</name>
  <version>0.1.0</version>
  <description>
    A Panda-like arm described the way third-party robot descriptions are
    (one-sided joint ranges, a mimic finger joint, safety_controller tags,
    package:// meshes with STL collision meshes, a TCP frame). Its
    kinematics, limits and inertias follow the public facts of the Franka
    Emika Panda; it exists to test drake_smpc on such an arm.
  </description>
  <maintainer email="drake-smpc@example.org">drake_smpc</maintainer>
  <license>BSD-3-Clause</license>
</package>
