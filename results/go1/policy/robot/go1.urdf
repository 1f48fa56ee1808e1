<?xml version="1.0"?>
<!-- Unitree Go1, written for getup as the worked example of docs/robots.md ("add your robot").
     Facts: unitree_ros go1_description const.xacro (BSD-3-Clause): trunk 4.8 kg, hip 0.510, thigh 0.899,
     calf 0.158, foot 0.06 kg with their inertias; hips at (+/-0.1881, +/-0.04675), thigh offset 0.08,
     thigh and calf 0.213 m, foot radius 0.02. Joint ranges and actuator limits of the Go1 motors
     (hip and thigh 23.7 N m, 30.1 rad/s; knee 35.55 N m, 20.06 rad/s: the same motor through a 1.5x
     gear): unitree go1_description and MuJoCo Menagerie unitree_go1. Collision shapes are primitives
     (the xacro's "simplified collision" sizes); the visual meshes are left out. -->
<robot name="go1">
  <link name="base"/>
  <joint name="floating_base" type="fixed">
    <parent link="base"/>
    <child link="trunk"/>
  </joint>
  <link name="trunk">
    <visual>
      <geometry>
        <mesh filename="package://go1_description/meshes/trunk.dae"/>
      </geometry>
    </visual>
    <collision>
      <geometry>
        <box size="0.3762 0.0935 0.114"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0.011611 0.004437 0.000108"/>
      <mass value="4.8"/>
      <inertia ixx="0.016130741919" ixy="0.000593180607" ixz="0.000007324662" iyy="0.036507810812" iyz="0.000020969537" izz="0.044693872053"/>
    </inertial>
  </link>
  <joint name="FR_hip_joint" type="revolute">
    <origin xyz="0.1881 -0.04675 0"/>
    <parent link="trunk"/>
    <child link="FR_hip"/>
    <axis xyz="1 0 0"/>
    <dynamics damping="0.01" friction="0.2"/>
    <limit lower="-0.863" upper="0.863" effort="23.7" velocity="30.1"/>
  </joint>
  <link name="FR_hip">
    <collision>
      <origin rpy="1.5707963 0 0" xyz="0 -0.08 0"/>
      <geometry>
        <cylinder radius="0.046" length="0.04"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="-0.00541 0.00074 6e-06"/>
      <mass value="0.510299"/>
      <inertia ixx="0.00030528937" ixy="7.788013e-06" ixz="2.2016e-07" iyy="0.000590894859" iyz="1.7175e-08" izz="0.000396594572"/>
    </inertial>
  </link>
  <joint name="FR_thigh_joint" type="revolute">
    <origin xyz="0 -0.08 0"/>
    <parent link="FR_hip"/>
    <child link="FR_thigh"/>
    <axis xyz="0 1 0"/>
    <dynamics damping="0.01" friction="0.2"/>
    <limit lower="-0.686" upper="4.501" effort="23.7" velocity="30.1"/>
  </joint>
  <link name="FR_thigh">
    <collision>
      <origin rpy="0 1.5707963 0" xyz="0 0 -0.1065"/>
      <geometry>
        <box size="0.213 0.0245 0.034"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="-0.003468 0.018947 -0.032736"/>
      <mass value="0.898919"/>
      <inertia ixx="0.00539586768" ixy="-1.02809e-07" ixz="0.000337529085" iyy="0.00514245105" iyz="5.816563e-06" izz="0.00102478732"/>
    </inertial>
  </link>
  <joint name="FR_calf_joint" type="revolute">
    <origin xyz="0 0 -0.213"/>
    <parent link="FR_thigh"/>
    <child link="FR_calf"/>
    <axis xyz="0 1 0"/>
    <dynamics damping="0.01" friction="0.2"/>
    <limit lower="-2.818" upper="-0.888" effort="35.55" velocity="20.06"/>
  </joint>
  <link name="FR_calf">
    <collision>
      <origin rpy="0 1.5707963 0" xyz="0 0 -0.1065"/>
      <geometry>
        <box size="0.213 0.016 0.016"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0.006286 -0.001307 -0.122269"/>
      <mass value="0.158015"/>
      <inertia ixx="0.00360764822" ixy="-1.494971e-06" ixz="-0.000132778525" iyy="0.00362677149" iyz="2.8638535e-05" izz="3.5148003e-05"/>
    </inertial>
  </link>
  <joint name="FR_foot_fixed" type="fixed">
    <origin xyz="0 0 -0.213"/>
    <parent link="FR_calf"/>
    <child link="FR_foot"/>
  </joint>
  <link name="FR_foot">
    <collision>
      <geometry>
        <sphere radius="0.02"/>
      </geometry>
    </collision>
    <inertial>
      <mass value="0.06"/>
      <inertia ixx="9.6e-06" ixy="0" ixz="0" iyy="9.6e-06" iyz="0" izz="9.6e-06"/>
    </inertial>
  </link>
  <joint name="FL_hip_joint" type="revolute">
    <origin xyz="0.1881 0.04675 0"/>
    <parent link="trunk"/>
    <child link="FL_hip"/>
    <axis xyz="1 0 0"/>
    <dynamics damping="0.01" friction="0.2"/>
    <limit lower="-0.863" upper="0.863" effort="23.7" velocity="30.1"/>
  </joint>
  <link name="FL_hip">
    <collision>
      <origin rpy="1.5707963 0 0" xyz="0 0.08 0"/>
      <geometry>
        <cylinder radius="0.046" length="0.04"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="-0.00541 -0.00074 6e-06"/>
      <mass value="0.510299"/>
      <inertia ixx="0.00030528937" ixy="-7.788013e-06" ixz="2.2016e-07" iyy="0.000590894859" iyz="-1.7175e-08" izz="0.000396594572"/>
    </inertial>
  </link>
  <joint name="FL_thigh_joint" type="revolute">
    <origin xyz="0 0.08 0"/>
    <parent link="FL_hip"/>
    <child link="FL_thigh"/>
    <axis xyz="0 1 0"/>
    <dynamics damping="0.01" friction="0.2"/>
    <limit lower="-0.686" upper="4.501" effort="23.7" velocity="30.1"/>
  </joint>
  <link name="FL_thigh">
    <collision>
      <origin rpy="0 1.5707963 0" xyz="0 0 -0.1065"/>
      <geometry>
        <box size="0.213 0.0245 0.034"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="-0.003468 -0.018947 -0.032736"/>
      <mass value="0.898919"/>
      <inertia ixx="0.00539586768" ixy="1.02809e-07" ixz="0.000337529085" iyy="0.00514245105" iyz="-5.816563e-06" izz="0.00102478732"/>
    </inertial>
  </link>
  <joint name="FL_calf_joint" type="revolute">
    <origin xyz="0 0 -0.213"/>
    <parent link="FL_thigh"/>
    <child link="FL_calf"/>
    <axis xyz="0 1 0"/>
    <dynamics damping="0.01" friction="0.2"/>
    <limit lower="-2.818" upper="-0.888" effort="35.55" velocity="20.06"/>
  </joint>
  <link name="FL_calf">
    <collision>
      <origin rpy="0 1.5707963 0" xyz="0 0 -0.1065"/>
      <geometry>
        <box size="0.213 0.016 0.016"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0.006286 0.001307 -0.122269"/>
      <mass value="0.158015"/>
      <inertia ixx="0.00360764822" ixy="1.494971e-06" ixz="-0.000132778525" iyy="0.00362677149" iyz="-2.8638535e-05" izz="3.5148003e-05"/>
    </inertial>
  </link>
  <joint name="FL_foot_fixed" type="fixed">
    <origin xyz="0 0 -0.213"/>
    <parent link="FL_calf"/>
    <child link="FL_foot"/>
  </joint>
  <link name="FL_foot">
    <collision>
      <geometry>
        <sphere radius="0.02"/>
      </geometry>
    </collision>
    <inertial>
      <mass value="0.06"/>
      <inertia ixx="9.6e-06" ixy="0" ixz="0" iyy="9.6e-06" iyz="0" izz="9.6e-06"/>
    </inertial>
  </link>
  <joint name="RR_hip_joint" type="revolute">
    <origin xyz="-0.1881 -0.04675 0"/>
    <parent link="trunk"/>
    <child link="RR_hip"/>
    <axis xyz="1 0 0"/>
    <dynamics damping="0.01" friction="0.2"/>
    <limit lower="-0.863" upper="0.863" effort="23.7" velocity="30.1"/>
  </joint>
  <link name="RR_hip">
    <collision>
      <origin rpy="1.5707963 0 0" xyz="0 -0.08 0"/>
      <geometry>
        <cylinder radius="0.046" length="0.04"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0.00541 0.00074 6e-06"/>
      <mass value="0.510299"/>
      <inertia ixx="0.00030528937" ixy="-7.788013e-06" ixz="-2.2016e-07" iyy="0.000590894859" iyz="1.7175e-08" izz="0.000396594572"/>
    </inertial>
  </link>
  <joint name="RR_thigh_joint" type="revolute">
    <origin xyz="0 -0.08 0"/>
    <parent link="RR_hip"/>
    <child link="RR_thigh"/>
    <axis xyz="0 1 0"/>
    <dynamics damping="0.01" friction="0.2"/>
    <limit lower="-0.686" upper="4.501" effort="23.7" velocity="30.1"/>
  </joint>
  <link name="RR_thigh">
    <collision>
      <origin rpy="0 1.5707963 0" xyz="0 0 -0.1065"/>
      <geometry>
        <box size="0.213 0.0245 0.034"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="-0.003468 0.018947 -0.032736"/>
      <mass value="0.898919"/>
      <inertia ixx="0.00539586768" ixy="-1.02809e-07" ixz="0.000337529085" iyy="0.00514245105" iyz="5.816563e-06" izz="0.00102478732"/>
    </inertial>
  </link>
  <joint name="RR_calf_joint" type="revolute">
    <origin xyz="0 0 -0.213"/>
    <parent link="RR_thigh"/>
    <child link="RR_calf"/>
    <axis xyz="0 1 0"/>
    <dynamics damping="0.01" friction="0.2"/>
    <limit lower="-2.818" upper="-0.888" effort="35.55" velocity="20.06"/>
  </joint>
  <link name="RR_calf">
    <collision>
      <origin rpy="0 1.5707963 0" xyz="0 0 -0.1065"/>
      <geometry>
        <box size="0.213 0.016 0.016"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0.006286 -0.001307 -0.122269"/>
      <mass value="0.158015"/>
      <inertia ixx="0.00360764822" ixy="-1.494971e-06" ixz="-0.000132778525" iyy="0.00362677149" iyz="2.8638535e-05" izz="3.5148003e-05"/>
    </inertial>
  </link>
  <joint name="RR_foot_fixed" type="fixed">
    <origin xyz="0 0 -0.213"/>
    <parent link="RR_calf"/>
    <child link="RR_foot"/>
  </joint>
  <link name="RR_foot">
    <collision>
      <geometry>
        <sphere radius="0.02"/>
      </geometry>
    </collision>
    <inertial>
      <mass value="0.06"/>
      <inertia ixx="9.6e-06" ixy="0" ixz="0" iyy="9.6e-06" iyz="0" izz="9.6e-06"/>
    </inertial>
  </link>
  <joint name="RL_hip_joint" type="revolute">
    <origin xyz="-0.1881 0.04675 0"/>
    <parent link="trunk"/>
    <child link="RL_hip"/>
    <axis xyz="1 0 0"/>
    <dynamics damping="0.01" friction="0.2"/>
    <limit lower="-0.863" upper="0.863" effort="23.7" velocity="30.1"/>
  </joint>
  <link name="RL_hip">
    <collision>
      <origin rpy="1.5707963 0 0" xyz="0 0.08 0"/>
      <geometry>
        <cylinder radius="0.046" length="0.04"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0.00541 -0.00074 6e-06"/>
      <mass value="0.510299"/>
      <inertia ixx="0.00030528937" ixy="7.788013e-06" ixz="-2.2016e-07" iyy="0.000590894859" iyz="-1.7175e-08" izz="0.000396594572"/>
    </inertial>
  </link>
  <joint name="RL_thigh_joint" type="revolute">
    <origin xyz="0 0.08 0"/>
    <parent link="RL_hip"/>
    <child link="RL_thigh"/>
    <axis xyz="0 1 0"/>
    <dynamics damping="0.01" friction="0.2"/>
    <limit lower="-0.686" upper="4.501" effort="23.7" velocity="30.1"/>
  </joint>
  <link name="RL_thigh">
    <collision>
      <origin rpy="0 1.5707963 0" xyz="0 0 -0.1065"/>
      <geometry>
        <box size="0.213 0.0245 0.034"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="-0.003468 -0.018947 -0.032736"/>
      <mass value="0.898919"/>
      <inertia ixx="0.00539586768" ixy="1.02809e-07" ixz="0.000337529085" iyy="0.00514245105" iyz="-5.816563e-06" izz="0.00102478732"/>
    </inertial>
  </link>
  <joint name="RL_calf_joint" type="revolute">
    <origin xyz="0 0 -0.213"/>
    <parent link="RL_thigh"/>
    <child link="RL_calf"/>
    <axis xyz="0 1 0"/>
    <dynamics damping="0.01" friction="0.2"/>
    <limit lower="-2.818" upper="-0.888" effort="35.55" velocity="20.06"/>
  </joint>
  <link name="RL_calf">
    <collision>
      <origin rpy="0 1.5707963 0" xyz="0 0 -0.1065"/>
      <geometry>
        <box size="0.213 0.016 0.016"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0.006286 0.001307 -0.122269"/>
      <mass value="0.158015"/>
      <inertia ixx="0.00360764822" ixy="1.494971e-06" ixz="-0.000132778525" iyy="0.00362677149" iyz="-2.8638535e-05" izz="3.5148003e-05"/>
    </inertial>
  </link>
  <joint name="RL_foot_fixed" type="fixed">
    <origin xyz="0 0 -0.213"/>
    <parent link="RL_calf"/>
    <child link="RL_foot"/>
  </joint>
  <link name="RL_foot">
    <collision>
      <geometry>
        <sphere radius="0.02"/>
      </geometry>
    </collision>
    <inertial>
      <mass value="0.06"/>
      <inertia ixx="9.6e-06" ixy="0" ixz="0" iyy="9.6e-06" iyz="0" izz="9.6e-06"/>
    </inertial>
  </link>
</robot>
