<!--
  ars humanoid: an adult of ~70 kg and ~1.75 m, for the arm rotation strategy
  (SPEC section 1; Table I of the ARS paper).  Written here from anthropometric
  segment fractions of body mass (trunk+head 0.58, upper arm 0.028, forearm+hand 0.022,
  thigh 0.100, shank 0.047, foot 0.015) and standard segment lengths as fractions of
  height (hip 0.53 H, knee 0.285 H, shoulder 0.818 H).

  Degrees of freedom: free root (trunk), 2-DOF shoulders (pitch, roll) with a rigid
  forearm (the paper's Table I gives the forearm 0 DOF), hip pitch/roll, knee,
  ankle pitch/roll.  Axes: x forward, y left, z up.

  Speed choices (MJX on CPU): collisions only between the floor and geoms of class
  "contact": four spheres per sole.  The bodies whose floor contact means a failed trial
  (hands, knees, trunk, head; class "touch") are checked by their height above the floor,
  without collision.  Every other geom is visual only.  Robot geoms never
  collide with each other (contype 2 / conaffinity 0 against the floor's 1 / 2).
-->
<mujoco model="ars_humanoid">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.005" iterations="2" ls_iterations="4" integrator="implicitfast">
    <flag eulerdamp="disable"/>
  </option>
  <size memory="1M"/>

  <default>
    <joint damping="2" armature="0.05" limited="true"/>
    <geom contype="0" conaffinity="0" density="0" rgba="0.75 0.6 0.5 1"/>
    <motor ctrllimited="true"/>
    <default class="contact">
      <geom contype="2" conaffinity="0" condim="3" friction="1.0 0.005 0.0001" mass="0" rgba="0.3 0.3 0.8 1"/>
    </default>
    <!-- bodies whose floor touch ends a trial: tested kinematically (envs/base.floor_gap),
         so they need no collision and add no constraint rows -->
    <default class="touch">
      <geom contype="0" conaffinity="0" mass="0" rgba="0.5 0.5 0.9 1"/>
    </default>
  </default>

  <worldbody>
    <geom name="floor" type="plane" size="0 0 0.05" contype="1" conaffinity="2" condim="3" rgba="0.8 0.8 0.8 1"/>
    <light pos="0 0 3" dir="0 0 -1"/>

    <!-- trunk: pelvis, torso and head, 40.6 kg (0.58 of 70 kg); frame at the pelvis centre, 0.94 m up -->
    <body name="trunk" pos="0 0 0.94">
      <freejoint name="root"/>
      <geom name="pelvis" type="capsule" fromto="0 -0.09 0 0 0.09 0" size="0.10" mass="12.0"/>
      <geom name="torso" class="touch" type="capsule" fromto="0 0 0.08 0 0 0.42" size="0.13" mass="23.6"/>
      <geom name="head" class="touch" type="sphere" pos="0 0 0.69" size="0.11" mass="5.0"/>
      <site name="push" pos="0 0 0.30" size="0.02"/>

      <!-- arms: upper arm 1.96 kg + rigid forearm and hand 1.54 kg; shoulders 0.50 m above the pelvis -->
      <body name="left_arm" pos="0 0.19 0.505">
        <joint name="left_shoulder_pitch" axis="0 1 0" range="-3.0 1.0"/>
        <joint name="left_shoulder_roll" axis="1 0 0" range="-0.3 3.0"/>
        <geom name="left_upper_arm" type="capsule" fromto="0 0 0 0 0 -0.30" size="0.045" mass="1.96"/>
        <geom name="left_forearm" type="capsule" fromto="0 0 -0.30 0 0 -0.56" size="0.035" mass="1.14"/>
        <geom name="left_hand" class="touch" type="sphere" pos="0 0 -0.64" size="0.045" mass="0.40"/>
      </body>
      <body name="right_arm" pos="0 -0.19 0.505">
        <joint name="right_shoulder_pitch" axis="0 1 0" range="-3.0 1.0"/>
        <joint name="right_shoulder_roll" axis="1 0 0" range="-3.0 0.3"/>
        <geom name="right_upper_arm" type="capsule" fromto="0 0 0 0 0 -0.30" size="0.045" mass="1.96"/>
        <geom name="right_forearm" type="capsule" fromto="0 0 -0.30 0 0 -0.56" size="0.035" mass="1.14"/>
        <geom name="right_hand" class="touch" type="sphere" pos="0 0 -0.64" size="0.045" mass="0.40"/>
      </body>

      <!-- legs: thigh 7.0 kg (0.43 m), shank 3.29 kg (0.425 m), foot 1.05 kg; ankle 0.08 m above the sole -->
      <body name="left_thigh" pos="0 0.09 -0.005">
        <joint name="left_hip_roll" axis="1 0 0" range="-0.5 0.8"/>
        <joint name="left_hip_pitch" axis="0 1 0" range="-1.2 2.0"/>
        <geom name="left_thigh" type="capsule" fromto="0 0 0 0 0 -0.43" size="0.07" mass="7.0"/>
        <body name="left_shank" pos="0 0 -0.43">
          <joint name="left_knee" axis="0 1 0" range="-0.05 2.4"/>
          <geom name="left_knee" class="touch" type="sphere" pos="0.04 0 0" size="0.055"/>
          <geom name="left_shank" type="capsule" fromto="0 0 0 0 0 -0.425" size="0.05" mass="3.29"/>
          <body name="left_foot" pos="0 0 -0.425">
            <joint name="left_ankle_pitch" axis="0 1 0" range="-0.8 0.6"/>
            <joint name="left_ankle_roll" axis="1 0 0" range="-0.4 0.4"/>
            <geom name="left_foot" type="box" pos="0.06 0 -0.045" size="0.13 0.05 0.035" mass="1.05"/>
            <geom name="left_heel_in" class="contact" type="sphere" pos="-0.05 -0.03 -0.06" size="0.02"/>
            <geom name="left_heel_out" class="contact" type="sphere" pos="-0.05 0.03 -0.06" size="0.02"/>
            <geom name="left_toe_in" class="contact" type="sphere" pos="0.17 -0.03 -0.06" size="0.02"/>
            <geom name="left_toe_out" class="contact" type="sphere" pos="0.17 0.03 -0.06" size="0.02"/>
          </body>
        </body>
      </body>
      <body name="right_thigh" pos="0 -0.09 -0.005">
        <joint name="right_hip_roll" axis="1 0 0" range="-0.8 0.5"/>
        <joint name="right_hip_pitch" axis="0 1 0" range="-1.2 2.0"/>
        <geom name="right_thigh" type="capsule" fromto="0 0 0 0 0 -0.43" size="0.07" mass="7.0"/>
        <body name="right_shank" pos="0 0 -0.43">
          <joint name="right_knee" axis="0 1 0" range="-0.05 2.4"/>
          <geom name="right_knee" class="touch" type="sphere" pos="0.04 0 0" size="0.055"/>
          <geom name="right_shank" type="capsule" fromto="0 0 0 0 0 -0.425" size="0.05" mass="3.29"/>
          <body name="right_foot" pos="0 0 -0.425">
            <joint name="right_ankle_pitch" axis="0 1 0" range="-0.8 0.6"/>
            <joint name="right_ankle_roll" axis="1 0 0" range="-0.4 0.4"/>
            <geom name="right_foot" type="box" pos="0.06 0 -0.045" size="0.13 0.05 0.035" mass="1.05"/>
            <geom name="right_heel_in" class="contact" type="sphere" pos="-0.05 0.03 -0.06" size="0.02"/>
            <geom name="right_heel_out" class="contact" type="sphere" pos="-0.05 -0.03 -0.06" size="0.02"/>
            <geom name="right_toe_in" class="contact" type="sphere" pos="0.17 0.03 -0.06" size="0.02"/>
            <geom name="right_toe_out" class="contact" type="sphere" pos="0.17 -0.03 -0.06" size="0.02"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="left_shoulder_pitch" joint="left_shoulder_pitch" ctrlrange="-60 60"/>
    <motor name="left_shoulder_roll" joint="left_shoulder_roll" ctrlrange="-60 60"/>
    <motor name="right_shoulder_pitch" joint="right_shoulder_pitch" ctrlrange="-60 60"/>
    <motor name="right_shoulder_roll" joint="right_shoulder_roll" ctrlrange="-60 60"/>
    <motor name="left_hip_roll" joint="left_hip_roll" ctrlrange="-200 200"/>
    <motor name="left_hip_pitch" joint="left_hip_pitch" ctrlrange="-200 200"/>
    <motor name="left_knee" joint="left_knee" ctrlrange="-250 250"/>
    <motor name="left_ankle_pitch" joint="left_ankle_pitch" ctrlrange="-150 150"/>
    <motor name="left_ankle_roll" joint="left_ankle_roll" ctrlrange="-80 80"/>
    <motor name="right_hip_roll" joint="right_hip_roll" ctrlrange="-200 200"/>
    <motor name="right_hip_pitch" joint="right_hip_pitch" ctrlrange="-200 200"/>
    <motor name="right_knee" joint="right_knee" ctrlrange="-250 250"/>
    <motor name="right_ankle_pitch" joint="right_ankle_pitch" ctrlrange="-150 150"/>
    <motor name="right_ankle_roll" joint="right_ankle_roll" ctrlrange="-80 80"/>
  </actuator>
</mujoco>
