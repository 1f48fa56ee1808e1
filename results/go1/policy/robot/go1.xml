<!--
  go1: imported by `getup import` from go1.urdf through MuJoCo's URDF loader (links, joints, limits,
  masses, inertias). Visual meshes dropped; collision shapes are primitives. Each foot is its own body
  with a site. No actuators: getup applies the PD torques itself (gains and limits in robot.toml).
-->
<mujoco model="go1">
  <compiler angle="radian" autolimits="true" inertiafromgeom="false"/>
  <default>
    <default class="go1">
      <!-- Stiff contacts: MuJoCo's default solref 0.02 lets bodies sink centimetres. -->
      <geom solref="0.005 1" friction="1.0 0.005 0.0001" rgba="0.4 0.4 0.45 1"/>
      <joint armature="0.01"/>
    </default>
  </default>
  <worldbody>
    <body name="trunk" pos="0.0 0.0 0.294805846" childclass="go1">
      <freejoint name="root"/>
      <inertial mass="4.8" pos="0.011611 0.004437 0.000108" quat="0.011194942 0.707127798 -0.00936474 0.706935111" diaginertia="0.044693929 0.036525009 0.016113487"/>
      <geom type="box" size="0.1881 0.04675 0.057" pos="0.0 0.0 0.0"/>
      <body name="FR_hip" pos="0.1881 -0.04675 0.0">
        <inertial mass="0.510299" pos="-0.00541 0.00074 0.000006" quat="0.506126001 0.507400782 0.493704634 0.49258162" diaginertia="0.000591107 0.000396595 0.000305077"/>
        <joint name="FR_hip_joint" pos="0.0 0.0 0.0" axis="1.0 0.0 0.0" range="-0.863 0.863" damping="0.01" frictionloss="0.2"/>
        <geom type="cylinder" size="0.046 0.02" pos="0.0 -0.08 0.0" quat="0.707106791 0.707106772 0.0 0.0"/>
        <body name="FR_thigh" pos="0.0 -0.08 0.0">
          <inertial mass="0.898919" pos="-0.003468 0.018947 -0.032736" quat="0.99926594 0.00067676 -0.038297698 0.000639813" diaginertia="0.005421778 0.005142459 0.000998869"/>
          <joint name="FR_thigh_joint" pos="0.0 0.0 0.0" axis="0.0 1.0 0.0" range="-0.686 4.501" damping="0.01" frictionloss="0.2"/>
          <geom type="box" size="0.1065 0.01225 0.017" pos="0.0 0.0 -0.1065" quat="0.707106791 0.0 0.707106772 0.0"/>
          <body name="FR_calf" pos="0.0 0.0 -0.213">
            <inertial mass="0.158015" pos="0.006286 -0.001307 -0.122269" quat="0.644338189 0.016739588 0.008914769 0.764505469" diaginertia="0.003627438 0.003612137 0.000029993"/>
            <joint name="FR_calf_joint" pos="0.0 0.0 0.0" axis="0.0 1.0 0.0" range="-2.818 -0.888" damping="0.01" frictionloss="0.2"/>
            <geom type="box" size="0.1065 0.008 0.008" pos="0.0 0.0 -0.1065" quat="0.707106791 0.0 0.707106772 0.0"/>
            <body name="FR_foot" pos="0.0 0.0 -0.213">
              <inertial mass="0.06" pos="0.0 0.0 0.0" diaginertia="0.0000096 0.0000096 0.0000096"/>
              <geom type="sphere" size="0.02" pos="0.0 0.0 0.0"/>
              <site name="FR_foot" pos="0.0 0.0 0.0"/>
            </body>
          </body>
        </body>
      </body>
      <body name="FL_hip" pos="0.1881 0.04675 0.0">
        <inertial mass="0.510299" pos="-0.00541 -0.00074 0.000006" quat="0.49258162 0.493704634 0.507400782 0.506126001" diaginertia="0.000591107 0.000396595 0.000305077"/>
        <joint name="FL_hip_joint" pos="0.0 0.0 0.0" axis="1.0 0.0 0.0" range="-0.863 0.863" damping="0.01" frictionloss="0.2"/>
        <geom type="cylinder" size="0.046 0.02" pos="0.0 0.08 0.0" quat="0.707106791 0.707106772 0.0 0.0"/>
        <body name="FL_thigh" pos="0.0 0.08 0.0">
          <inertial mass="0.898919" pos="-0.003468 -0.018947 -0.032736" quat="0.99926594 -0.00067676 -0.038297698 -0.000639813" diaginertia="0.005421778 0.005142459 0.000998869"/>
          <joint name="FL_thigh_joint" pos="0.0 0.0 0.0" axis="0.0 1.0 0.0" range="-0.686 4.501" damping="0.01" frictionloss="0.2"/>
          <geom type="box" size="0.1065 0.01225 0.017" pos="0.0 0.0 -0.1065" quat="0.707106791 0.0 0.707106772 0.0"/>
          <body name="FL_calf" pos="0.0 0.0 -0.213">
            <inertial mass="0.158015" pos="0.006286 0.001307 -0.122269" quat="0.764505469 0.008914769 0.016739588 0.644338189" diaginertia="0.003627438 0.003612137 0.000029993"/>
            <joint name="FL_calf_joint" pos="0.0 0.0 0.0" axis="0.0 1.0 0.0" range="-2.818 -0.888" damping="0.01" frictionloss="0.2"/>
            <geom type="box" size="0.1065 0.008 0.008" pos="0.0 0.0 -0.1065" quat="0.707106791 0.0 0.707106772 0.0"/>
            <body name="FL_foot" pos="0.0 0.0 -0.213">
              <inertial mass="0.06" pos="0.0 0.0 0.0" diaginertia="0.0000096 0.0000096 0.0000096"/>
              <geom type="sphere" size="0.02" pos="0.0 0.0 0.0"/>
              <site name="FL_foot" pos="0.0 0.0 0.0"/>
            </body>
          </body>
        </body>
      </body>
      <body name="RR_hip" pos="-0.1881 -0.04675 0.0">
        <inertial mass="0.510299" pos="0.00541 0.00074 0.000006" quat="0.493704634 0.49258162 0.506126001 0.507400782" diaginertia="0.000591107 0.000396595 0.000305077"/>
        <joint name="RR_hip_joint" pos="0.0 0.0 0.0" axis="1.0 0.0 0.0" range="-0.863 0.863" damping="0.01" frictionloss="0.2"/>
        <geom type="cylinder" size="0.046 0.02" pos="0.0 -0.08 0.0" quat="0.707106791 0.707106772 0.0 0.0"/>
        <body name="RR_thigh" pos="0.0 -0.08 0.0">
          <inertial mass="0.898919" pos="-0.003468 0.018947 -0.032736" quat="0.99926594 0.00067676 -0.038297698 0.000639813" diaginertia="0.005421778 0.005142459 0.000998869"/>
          <joint name="RR_thigh_joint" pos="0.0 0.0 0.0" axis="0.0 1.0 0.0" range="-0.686 4.501" damping="0.01" frictionloss="0.2"/>
          <geom type="box" size="0.1065 0.01225 0.017" pos="0.0 0.0 -0.1065" quat="0.707106791 0.0 0.707106772 0.0"/>
          <body name="RR_calf" pos="0.0 0.0 -0.213">
            <inertial mass="0.158015" pos="0.006286 -0.001307 -0.122269" quat="0.644338189 0.016739588 0.008914769 0.764505469" diaginertia="0.003627438 0.003612137 0.000029993"/>
            <joint name="RR_calf_joint" pos="0.0 0.0 0.0" axis="0.0 1.0 0.0" range="-2.818 -0.888" damping="0.01" frictionloss="0.2"/>
            <geom type="box" size="0.1065 0.008 0.008" pos="0.0 0.0 -0.1065" quat="0.707106791 0.0 0.707106772 0.0"/>
            <body name="RR_foot" pos="0.0 0.0 -0.213">
              <inertial mass="0.06" pos="0.0 0.0 0.0" diaginertia="0.0000096 0.0000096 0.0000096"/>
              <geom type="sphere" size="0.02" pos="0.0 0.0 0.0"/>
              <site name="RR_foot" pos="0.0 0.0 0.0"/>
            </body>
          </body>
        </body>
      </body>
      <body name="RL_hip" pos="-0.1881 0.04675 0.0">
        <inertial mass="0.510299" pos="0.00541 -0.00074 0.000006" quat="0.507400782 0.506126001 0.49258162 0.493704634" diaginertia="0.000591107 0.000396595 0.000305077"/>
        <joint name="RL_hip_joint" pos="0.0 0.0 0.0" axis="1.0 0.0 0.0" range="-0.863 0.863" damping="0.01" frictionloss="0.2"/>
        <geom type="cylinder" size="0.046 0.02" pos="0.0 0.08 0.0" quat="0.707106791 0.707106772 0.0 0.0"/>
        <body name="RL_thigh" pos="0.0 0.08 0.0">
          <inertial mass="0.898919" pos="-0.003468 -0.018947 -0.032736" quat="0.99926594 -0.00067676 -0.038297698 -0.000639813" diaginertia="0.005421778 0.005142459 0.000998869"/>
          <joint name="RL_thigh_joint" pos="0.0 0.0 0.0" axis="0.0 1.0 0.0" range="-0.686 4.501" damping="0.01" frictionloss="0.2"/>
          <geom type="box" size="0.1065 0.01225 0.017" pos="0.0 0.0 -0.1065" quat="0.707106791 0.0 0.707106772 0.0"/>
          <body name="RL_calf" pos="0.0 0.0 -0.213">
            <inertial mass="0.158015" pos="0.006286 0.001307 -0.122269" quat="0.764505469 0.008914769 0.016739588 0.644338189" diaginertia="0.003627438 0.003612137 0.000029993"/>
            <joint name="RL_calf_joint" pos="0.0 0.0 0.0" axis="0.0 1.0 0.0" range="-2.818 -0.888" damping="0.01" frictionloss="0.2"/>
            <geom type="box" size="0.1065 0.008 0.008" pos="0.0 0.0 -0.1065" quat="0.707106791 0.0 0.707106772 0.0"/>
            <body name="RL_foot" pos="0.0 0.0 -0.213">
              <inertial mass="0.06" pos="0.0 0.0 0.0" diaginertia="0.0000096 0.0000096 0.0000096"/>
              <geom type="sphere" size="0.02" pos="0.0 0.0 0.0"/>
              <site name="RL_foot" pos="0.0 0.0 0.0"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
