<?xml version="1.0"?>
<!-- A small mobile manipulator written for this test: a lift, a two-link arm, a wrist roll. -->
<robot name="testbot">
  <link name="base_link"/>
  <link name="torso"/>
  <link name="upper"/>
  <link name="fore"/>
  <link name="hand"/>
  <joint name="lift" type="prismatic">
    <parent link="base_link"/><child link="torso"/>
    <origin xyz="0 0 0.4"/><axis xyz="0 0 1"/>
    <limit lower="0" upper="0.3" effort="100" velocity="0.1"/>
  </joint>
  <joint name="shoulder" type="revolute">
    <parent link="torso"/><child link="upper"/>
    <origin xyz="0.1 0 0.3"/><axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="10" velocity="1.0"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper"/><child link="fore"/>
    <origin xyz="0.3 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="10" velocity="1.2"/>
  </joint>
  <joint name="wrist" type="continuous">
    <parent link="fore"/><child link="hand"/>
    <origin xyz="0.25 0 0"/><axis xyz="1 0 0"/>
    <limit effort="5" velocity="2.0"/>
  </joint>
</robot>
