<?xml version="1.0"?>
<!-- A small test robot for mpc-spec's UI tests: an arm, and branches with every quirk. -->
<robot name="test_arm">
  <link name="base_link"/>
  <link name="arm_base"/>
  <link name="upper_arm"/>
  <link name="forearm"/>
  <link name="hand"/>
  <link name="tool"/>
  <link name="head"/>
  <link name="dummy_link"/>
  <link name="caster_link"/>
  <link name="floater"/>
  <link name="finger"/>
  <link name="finger_mimic_link"/>
  <link name="mimic_link"/>
  <link name="weird_link"/>
  <link name="x_link"/>

  <joint name="arm_mount" type="fixed">
    <parent link="base_link"/>
    <child link="arm_base"/>
  </joint>
  <joint name="shoulder" type="revolute">
    <parent link="arm_base"/>
    <child link="upper_arm"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5" upper="1.5" effort="10" velocity="1.2"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="10" velocity="1.5"/>
  </joint>
  <joint name="wrist" type="continuous">
    <parent link="forearm"/>
    <child link="hand"/>
    <axis xyz="1 0 0"/>
    <limit effort="5" velocity="2.0"/>
  </joint>
  <joint name="tool_mount" type="fixed">
    <parent link="hand"/>
    <child link="tool"/>
  </joint>

  <joint name="head_pan" type="revolute">
    <parent link="base_link"/>
    <child link="head"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <joint name="dummy_joint" type="revolute">
    <parent link="base_link"/>
    <child link="dummy_link"/>
    <limit lower="0" upper="0" effort="1" velocity="1"/>
  </joint>
  <joint name="caster_joint" type="continuous">
    <parent link="base_link"/>
    <child link="caster_link"/>
  </joint>
  <joint name="float_joint" type="floating">
    <parent link="base_link"/>
    <child link="floater"/>
  </joint>
  <joint name="finger_joint" type="prismatic">
    <parent link="hand"/>
    <child link="finger"/>
    <limit lower="0" upper="0.04" effort="1" velocity="0.05"/>
  </joint>
  <joint name="finger_mimic_joint" type="prismatic">
    <parent link="finger"/>
    <child link="finger_mimic_link"/>
    <limit lower="0" upper="0.04" effort="1" velocity="0.05"/>
    <mimic joint="finger_joint" multiplier="-1" offset="0.01"/>
  </joint>
  <joint name="mimic_joint" type="revolute">
    <parent link="base_link"/>
    <child link="mimic_link"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
    <mimic joint="head_pan"/>
  </joint>
  <joint name="arm-1" type="revolute">
    <parent link="base_link"/>
    <child link="weird_link"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <joint name="x" type="revolute">
    <parent link="base_link"/>
    <child link="x_link"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>
