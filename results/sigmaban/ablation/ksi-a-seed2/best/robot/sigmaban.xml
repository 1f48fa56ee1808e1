<!--
  Sigmaban (Rhoban kid-size humanoid), authored for getup from the public facts of the 2023
  Sigmaban URDF (Rhoban/placo-examples, no licence file: used as reference data only) and the
  paper authors' joint bounds (paper_authors_action_bounds.yaml, their 2020 runs, 18 joints).
  Masses as in the URDF (7.57 kg): torso 3.21 kg with the 0.30 kg head and neck as a fixed body,
  per leg 1.51 kg (hip yaw 0.063, hip roll 0.397, thigh 0.268, shin 0.105, ankle 0.397, foot 0.282),
  per arm 0.52 kg (shoulder 0.063, upper arm 0.214, forearm 0.244). Lengths: hips at
  (0, +/-0.0464, -0.021), hip yaw to roll 0.04, roll to pitch 0.025, thigh 0.14, shin 0.14, ankle
  pitch to roll 0.03, sole 0.06 below the ankle roll axis; shoulders at (0.028, +/-0.0795, 0.164),
  upper arm 0.142, forearm 0.15. Inertias are those of the primitives (uniform density): estimates.
  The head (2 DoF in the URDF) is fixed: the paper controls 18 joints (Table I).
  Joint ranges are the paper authors' bounds. Axes: pitch about +y (hip flexion negative, knee
  flexion positive), roll about +x, yaw about +z.
  Torque limits and PD gains live in robot.toml: getup applies PD torques itself, so there are no actuators.
-->
<mujoco model="sigmaban">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="sigmaban">
      <geom solref="0.005 1" friction="1.0 0.005 0.0001" rgba="0.3 0.3 0.33 1"/>
      <joint damping="0.1" armature="0.01" frictionloss="0.02"/>
      <default class="yaw"><joint axis="0 0 1"/></default>
      <default class="roll"><joint axis="1 0 0"/></default>
      <default class="pitch"><joint axis="0 1 0"/></default>
      <default class="limb"><geom type="capsule" rgba="0.85 0.85 0.88 1"/></default>
      <default class="servo"><geom type="box" size="0.02 0.02 0.023" rgba="0.15 0.15 0.17 1"/></default>
    </default>
  </default>

  <worldbody>
    <body name="torso" pos="0 0 0.47" childclass="sigmaban">
      <freejoint name="root"/>
      <inertial mass="3.21" pos="0 0 0.07" diaginertia="0.0182 0.01625 0.01028"/>
      <geom name="torso" type="box" size="0.05 0.075 0.095" pos="0 0 0.085" rgba="0.2 0.45 0.8 1"/>
      <site name="imu" pos="0 0 0"/>
      <body name="head" pos="0.01 0 0.235">
        <inertial mass="0.30" pos="0 0 0" diaginertia="0.0003 0.0003 0.0003"/>
        <geom type="sphere" size="0.045" rgba="0.2 0.2 0.22 1"/>
      </body>

      <body name="right_hip_yaw_link" pos="0 -0.0464 -0.021">
        <inertial mass="0.063" pos="0 0 -0.02" diaginertia="2e-5 4e-5 4e-5"/>
        <joint name="right_hip_yaw" class="yaw" range="-0.349066 0.349066"/>
        <body name="right_hip_roll_link" pos="0 0 -0.04">
          <inertial mass="0.397" pos="0 0 -0.015" diaginertia="4.3e-4 3.7e-4 1.8e-4"/>
          <joint name="right_hip_roll" class="roll" range="-0.663225 0.383972"/>
          <geom class="servo" pos="0 0 -0.012"/>
          <body name="right_thigh" pos="0 0 -0.025">
            <inertial mass="0.268" pos="0 0 -0.07" diaginertia="5.4e-4 4.6e-4 1.2e-4"/>
            <joint name="right_hip_pitch" class="pitch" range="-2.181662 0.680678"/>
            <geom class="limb" size="0.022" fromto="0 0 -0.01 0 0 -0.13"/>
            <body name="right_shin" pos="0 0 -0.14">
              <inertial mass="0.105" pos="0 0 -0.07" diaginertia="3.5e-4 2.7e-4 1e-4"/>
              <joint name="right_knee" class="pitch" range="0 2.356194"/>
              <geom class="limb" size="0.02" fromto="0 0 -0.01 0 0 -0.13"/>
              <body name="right_ankle" pos="0 0 -0.14">
                <inertial mass="0.397" pos="0 0 -0.015" diaginertia="1.8e-4 3.7e-4 4.3e-4"/>
                <joint name="right_ankle_pitch" class="pitch" range="-1.48353 1.48353"/>
                <geom class="servo" pos="0 0 -0.012"/>
                <body name="right_foot" pos="0 0 -0.03">
                  <inertial mass="0.282" pos="0.01 0 -0.03" diaginertia="7.2e-4 9.2e-4 2.7e-4"/>
                  <joint name="right_ankle_roll" class="roll" range="-0.663225 0.663225"/>
                  <geom type="box" size="0.08 0.045 0.008" pos="0.01 -0.005 -0.052" rgba="0.15 0.15 0.17 1"/>
                  <site name="right_foot" pos="0.01 -0.005 -0.06"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>

      <body name="right_shoulder" pos="0.028 -0.0795 0.164">
        <inertial mass="0.063" pos="0 -0.01 0" diaginertia="2e-5 4e-5 4e-5"/>
        <joint name="right_shoulder_pitch" class="pitch" range="-2.443461 2.443461"/>
        <body name="right_upper_arm" pos="0 -0.03 0">
          <inertial mass="0.214" pos="0 0 -0.06" diaginertia="5.8e-4 5.7e-4 6e-5"/>
          <joint name="right_shoulder_roll" class="roll" range="-2.443461 0"/>
          <geom class="limb" size="0.02" fromto="0 0 0 0 0 -0.12"/>
          <body name="right_forearm" pos="0 0 -0.142">
            <inertial mass="0.244" pos="0 0 -0.065" diaginertia="8.9e-4 9e-4 1.2e-4"/>
            <joint name="right_elbow" class="pitch" range="-2.792527 0"/>
            <geom class="limb" size="0.018" fromto="0 0 -0.01 0 0 -0.14"/>
            <site name="right_hand" pos="0 0 -0.15"/>
          </body>
        </body>
      </body>

      <body name="left_hip_yaw_link" pos="0 0.0464 -0.021">
        <inertial mass="0.063" pos="0 0 -0.02" diaginertia="2e-5 4e-5 4e-5"/>
        <joint name="left_hip_yaw" class="yaw" range="-0.349066 0.349066"/>
        <body name="left_hip_roll_link" pos="0 0 -0.04">
          <inertial mass="0.397" pos="0 0 -0.015" diaginertia="4.3e-4 3.7e-4 1.8e-4"/>
          <joint name="left_hip_roll" class="roll" range="-0.383972 0.663225"/>
          <geom class="servo" pos="0 0 -0.012"/>
          <body name="left_thigh" pos="0 0 -0.025">
            <inertial mass="0.268" pos="0 0 -0.07" diaginertia="5.4e-4 4.6e-4 1.2e-4"/>
            <joint name="left_hip_pitch" class="pitch" range="-2.181662 0.680678"/>
            <geom class="limb" size="0.022" fromto="0 0 -0.01 0 0 -0.13"/>
            <body name="left_shin" pos="0 0 -0.14">
              <inertial mass="0.105" pos="0 0 -0.07" diaginertia="3.5e-4 2.7e-4 1e-4"/>
              <joint name="left_knee" class="pitch" range="0 2.356194"/>
              <geom class="limb" size="0.02" fromto="0 0 -0.01 0 0 -0.13"/>
              <body name="left_ankle" pos="0 0 -0.14">
                <inertial mass="0.397" pos="0 0 -0.015" diaginertia="1.8e-4 3.7e-4 4.3e-4"/>
                <joint name="left_ankle_pitch" class="pitch" range="-1.48353 1.48353"/>
                <geom class="servo" pos="0 0 -0.012"/>
                <body name="left_foot" pos="0 0 -0.03">
                  <inertial mass="0.282" pos="0.01 0 -0.03" diaginertia="7.2e-4 9.2e-4 2.7e-4"/>
                  <joint name="left_ankle_roll" class="roll" range="-0.663225 0.663225"/>
                  <geom type="box" size="0.08 0.045 0.008" pos="0.01 0.005 -0.052" rgba="0.15 0.15 0.17 1"/>
                  <site name="left_foot" pos="0.01 0.005 -0.06"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>

      <body name="left_shoulder" pos="0.028 0.0795 0.164">
        <inertial mass="0.063" pos="0 0.01 0" diaginertia="2e-5 4e-5 4e-5"/>
        <joint name="left_shoulder_pitch" class="pitch" range="-2.443461 2.443461"/>
        <body name="left_upper_arm" pos="0 0.03 0">
          <inertial mass="0.214" pos="0 0 -0.06" diaginertia="5.8e-4 5.7e-4 6e-5"/>
          <joint name="left_shoulder_roll" class="roll" range="0 2.443461"/>
          <geom class="limb" size="0.02" fromto="0 0 0 0 0 -0.12"/>
          <body name="left_forearm" pos="0 0 -0.142">
            <inertial mass="0.244" pos="0 0 -0.065" diaginertia="8.9e-4 9e-4 1.2e-4"/>
            <joint name="left_elbow" class="pitch" range="-2.792527 0"/>
            <geom class="limb" size="0.018" fromto="0 0 -0.01 0 0 -0.14"/>
            <site name="left_hand" pos="0 0 -0.15"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
