<?xml version="1.0"?>
<package format="3">
  <name>six_joint_description</name>
  <version>0.1.0</version>
  <description>
    A six-joint arm described the way third-party robot descriptions are
    (a world joint, massless frames, package:// meshes, STL collision
    meshes, no transmissions). Its kinematics and masses are close to a
    UR5's; it exists to test drake_smpc's "Bring your own arm" path.
  </description>
  <maintainer email="drake-smpc@example.org">drake_smpc</maintainer>
  <license>BSD-3-Clause</license>
</package>
