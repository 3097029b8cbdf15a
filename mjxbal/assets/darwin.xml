<!--
  darwin: a DARwIn-OP-class kid-size humanoid (about 2.9 kg, 0.45 m, 20 DOF) for walking
  on slopes with a coupled-oscillator gait and a Q-learned pitch correction (SPEC section 3).

  Written here from public DARwIn-OP facts (ROBOTIS e-manual kinematics), masses in kg:
  body 0.975, neck 0.024, head 0.158; per arm shoulder 0.026, upper arm 0.168, lower arm
  0.059; per leg pelvis (hip yaw link) 0.027, hip 0.167, thigh 0.119, calf 0.070, ankle
  0.167, foot 0.079 (total 2.92).  Lengths: hips 0.037 to each side of the pelvis centre,
  thigh 0.093, calf 0.093, ankle to sole 0.0335, shoulders at (0, +-0.082, 0.122), upper
  arm 0.060, lower arm 0.129, neck 0.1725 above the hips; foot 0.104 x 0.066 x 0.008.

  Joints (6 per leg, 3 per arm, 2 in the neck) are MX-28-class position servos: 2.5 N.m
  stall (forcerange), back-EMF damping 0.45 N.m.s/rad (stall torque / 5.5 rad/s no-load
  speed), a reflected rotor inertia (armature); the env limits the commanded rate to
  5.5 rad/s.  Axes: x forward, y left, z up; a positive pitch joint turns about +y (the
  limb below swings back), a positive roll joint about +x.

  Contact: only the four corner spheres of each sole meet the terrain (class "sole"); the
  other bodies are tested by height in the env (as ars does).  The terrain is two mocap
  boxes, so one compiled program serves every slope: "ground" (top at z = 0 until its
  +x end) and "board" (a ramp hinged at the ground's end, or a board under the feet
  whose inclination changes during an episode); the env places both every physics step.
-->
<mujoco model="darwin">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.005" iterations="4" ls_iterations="8" integrator="Euler"/>

  <default>
    <geom contype="0" conaffinity="0" rgba="0.3 0.3 0.35 1"/>
    <joint damping="0.45" armature="0.005" limited="false"/>
    <position kp="40" kv="0.6" forcerange="-2.5 2.5"/>
    <default class="sole">
      <geom type="sphere" size="0.005" contype="2" conaffinity="1" condim="3"
            friction="0.5 0.005 0.0001" mass="0" rgba="0.1 0.1 0.1 1"/>
    </default>
    <default class="terrain">
      <geom type="box" contype="1" conaffinity="2" condim="3" friction="0.5 0.005 0.0001"
            rgba="0.75 0.7 0.6 1"/>
    </default>
  </default>

  <worldbody>
    <light pos="0 0 2" dir="0 0 -1" directional="true"/>
    <body name="ground" mocap="true" pos="-4.5 0 -0.05">
      <geom name="ground" class="terrain" size="5 2 0.05" rgba="0.8 0.8 0.8 1"/>
    </body>
    <body name="board" mocap="true" pos="2 0 -1">
      <geom name="board" class="terrain" size="1.5 1 0.02"/>
    </body>

    <!-- pelvis centre (hip joints) 0.2195 m up with straight legs -->
    <body name="torso" pos="0 0 0.2195">
      <freejoint name="root"/>
      <site name="imu" pos="-0.005 0 0.06" size="0.01"/>
      <geom name="torso" type="box" pos="-0.005 0 0.065" size="0.05 0.06 0.065" mass="0.975"
            rgba="0.8 0.8 0.85 1"/>
      <body name="neck" pos="0 0 0.1725">
        <joint name="head_pan" axis="0 0 1" range="-1.5 1.5"/>
        <geom type="sphere" size="0.012" mass="0.024"/>
        <body name="head">
          <joint name="head_tilt" axis="0 1 0" range="-0.8 0.8"/>
          <geom name="head" type="sphere" pos="0 0 0.03" size="0.04" mass="0.158"
                rgba="0.8 0.8 0.85 1"/>
        </body>
      </body>
      <body name="left_pelvis" pos="0 0.037 0">
        <joint name="left_hip_yaw" axis="0 0 1" range="-0.9 0.9"/>
        <geom type="sphere" size="0.012" mass="0.027"/>
        <body name="left_hip">
          <joint name="left_hip_roll" axis="1 0 0" range="-0.6 0.6"/>
          <geom type="box" size="0.02 0.02 0.02" mass="0.167"/>
          <body name="left_thigh">
            <joint name="left_hip_pitch" axis="0 1 0" range="-1.7 0.7"/>
            <geom name="left_thigh" type="capsule" fromto="0 0 0 0 0 -0.093" size="0.018" mass="0.119"/>
            <body name="left_calf" pos="0 0 -0.093">
              <joint name="left_knee" axis="0 1 0" range="0 2.3"/>
              <geom name="left_calf" type="capsule" fromto="0 0 0 0 0 -0.093" size="0.016" mass="0.070"/>
              <body name="left_ankle" pos="0 0 -0.093">
                <joint name="left_ankle_pitch" axis="0 1 0" range="-1.4 1.4"/>
                <geom type="box" size="0.02 0.02 0.02" mass="0.167"/>
                <body name="left_foot">
                  <joint name="left_ankle_roll" axis="1 0 0" range="-0.6 0.6"/>
                  <site name="left_sole" pos="0 0 -0.0335" size="0.005"/>
                  <geom name="left_sole" type="box" pos="0 0 -0.0295" size="0.052 0.033 0.004" mass="0.079"/>
                  <geom name="left_toe_in" class="sole" pos="0.046 -0.027 -0.0285"/>
                  <geom name="left_toe_out" class="sole" pos="0.046 0.027 -0.0285"/>
                  <geom name="left_heel_in" class="sole" pos="-0.046 -0.027 -0.0285"/>
                  <geom name="left_heel_out" class="sole" pos="-0.046 0.027 -0.0285"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="right_pelvis" pos="0 -0.037 0">
        <joint name="right_hip_yaw" axis="0 0 1" range="-0.9 0.9"/>
        <geom type="sphere" size="0.012" mass="0.027"/>
        <body name="right_hip">
          <joint name="right_hip_roll" axis="1 0 0" range="-0.6 0.6"/>
          <geom type="box" size="0.02 0.02 0.02" mass="0.167"/>
          <body name="right_thigh">
            <joint name="right_hip_pitch" axis="0 1 0" range="-1.7 0.7"/>
            <geom name="right_thigh" type="capsule" fromto="0 0 0 0 0 -0.093" size="0.018" mass="0.119"/>
            <body name="right_calf" pos="0 0 -0.093">
              <joint name="right_knee" axis="0 1 0" range="0 2.3"/>
              <geom name="right_calf" type="capsule" fromto="0 0 0 0 0 -0.093" size="0.016" mass="0.070"/>
              <body name="right_ankle" pos="0 0 -0.093">
                <joint name="right_ankle_pitch" axis="0 1 0" range="-1.4 1.4"/>
                <geom type="box" size="0.02 0.02 0.02" mass="0.167"/>
                <body name="right_foot">
                  <joint name="right_ankle_roll" axis="1 0 0" range="-0.6 0.6"/>
                  <site name="right_sole" pos="0 0 -0.0335" size="0.005"/>
                  <geom name="right_sole" type="box" pos="0 0 -0.0295" size="0.052 0.033 0.004" mass="0.079"/>
                  <geom name="right_toe_in" class="sole" pos="0.046 0.027 -0.0285"/>
                  <geom name="right_toe_out" class="sole" pos="0.046 -0.027 -0.0285"/>
                  <geom name="right_heel_in" class="sole" pos="-0.046 0.027 -0.0285"/>
                  <geom name="right_heel_out" class="sole" pos="-0.046 -0.027 -0.0285"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="left_shoulder" pos="0 0.082 0.122">
        <joint name="left_shoulder_pitch" axis="0 1 0" range="-3.1 3.1"/>
        <geom type="sphere" size="0.012" mass="0.026"/>
        <body name="left_upper_arm">
          <joint name="left_shoulder_roll" axis="1 0 0" range="-1.6 1.6"/>
          <geom type="capsule" fromto="0 0 0 0 0 -0.060" size="0.018" mass="0.168"/>
          <body name="left_lower_arm" pos="0 0 -0.060">
            <joint name="left_elbow" axis="0 1 0" range="-2.6 0"/>
            <geom name="left_hand" type="capsule" fromto="0 0 0 0 0 -0.129" size="0.014" mass="0.059"/>
          </body>
        </body>
      </body>
      <body name="right_shoulder" pos="0 -0.082 0.122">
        <joint name="right_shoulder_pitch" axis="0 1 0" range="-3.1 3.1"/>
        <geom type="sphere" size="0.012" mass="0.026"/>
        <body name="right_upper_arm">
          <joint name="right_shoulder_roll" axis="1 0 0" range="-1.6 1.6"/>
          <geom type="capsule" fromto="0 0 0 0 0 -0.060" size="0.018" mass="0.168"/>
          <body name="right_lower_arm" pos="0 0 -0.060">
            <joint name="right_elbow" axis="0 1 0" range="-2.6 0"/>
            <geom name="right_hand" type="capsule" fromto="0 0 0 0 0 -0.129" size="0.014" mass="0.059"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <!-- actuator order: left leg, right leg (hip yaw, hip roll, hip pitch, knee, ankle
       pitch, ankle roll), left arm, right arm (shoulder pitch, shoulder roll, elbow), neck -->
  <actuator>
    <position name="left_hip_yaw" joint="left_hip_yaw"/>
    <position name="left_hip_roll" joint="left_hip_roll"/>
    <position name="left_hip_pitch" joint="left_hip_pitch"/>
    <position name="left_knee" joint="left_knee"/>
    <position name="left_ankle_pitch" joint="left_ankle_pitch"/>
    <position name="left_ankle_roll" joint="left_ankle_roll"/>
    <position name="right_hip_yaw" joint="right_hip_yaw"/>
    <position name="right_hip_roll" joint="right_hip_roll"/>
    <position name="right_hip_pitch" joint="right_hip_pitch"/>
    <position name="right_knee" joint="right_knee"/>
    <position name="right_ankle_pitch" joint="right_ankle_pitch"/>
    <position name="right_ankle_roll" joint="right_ankle_roll"/>
    <position name="left_shoulder_pitch" joint="left_shoulder_pitch"/>
    <position name="left_shoulder_roll" joint="left_shoulder_roll"/>
    <position name="left_elbow" joint="left_elbow"/>
    <position name="right_shoulder_pitch" joint="right_shoulder_pitch"/>
    <position name="right_shoulder_roll" joint="right_shoulder_roll"/>
    <position name="right_elbow" joint="right_elbow"/>
    <position name="head_pan" joint="head_pan"/>
    <position name="head_tilt" joint="head_tilt"/>
  </actuator>

  <sensor>
    <accelerometer name="accelerometer" site="imu"/>
    <gyro name="gyro" site="imu"/>
  </sensor>
</mujoco>
