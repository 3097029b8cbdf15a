<!--
  nao: a NAO H25-class humanoid (0.57 m, 5.26 kg) standing on rounded soles, balanced
  only by swinging both arms at the shoulder pitch joints (SPEC section 2).

  Written here from public NAO facts: link masses (kg) torso 1.0496, neck 0.0644,
  head 0.6053; per side shoulder 0.0750 + upper arm 0.1578, elbow 0.0648 + forearm
  0.0776 + hand 0.1853, pelvis 0.0698 + hip 0.1405, thigh 0.3897, tibia 0.3014,
  ankle 0.1342 + foot 0.1718 (the SPEC's list plus the small joint links, so the total
  is the robot's 5.26 kg).  Lengths: shoulders at (0, +-0.098, 0.100) and hips at
  (0, +-0.050, -0.085) from the torso origin, thigh 0.100, tibia 0.1029, ankle to sole
  0.0452; foot 0.16 x 0.088.  ShoulderPitch range +-2.0857 rad, 1.33 N.m, 8.3 rad/s.

  The legs are held stiff in the starting pose (paper section 3.3), so they are rigid
  parts of the torso body: the robot is a free body plus two shoulder pitch hinges
  (nv = 8).  Shoulder pitch follows NAO's convention: 0 = arm straight forward,
  +pi/2 = arm hanging down (the start), larger = arm further back; the arms are drawn
  hanging down (joint ref = pi/2) with NAO's start roll of 10 degrees outward.

  Contact: the two rounded soles touch the floor (thickest point 1.6 cm, under the
  standing centre of mass; each sole is a sphere for its sharply curved side plus a thin
  convex mesh for its flatter side: see mjxbal/envs/nao/sole.py, which wrote the numbers),
  and the head touches the stand's front and back poles.
  Integrator: explicit Euler.  With implicitfast, MJX and native MuJoCo disagree (5 mrad in
  one control period) whenever a servo saturates, as they treat the damping derivative of
  a force-clamped actuator differently; the servo's damping is small, so Euler is stable.
  The timestep (4.3 ms) divides both of the paper's control periods: 12 steps = 51.6 ms (ad-hoc),
  20 steps = 86 ms (DQN).
-->
<mujoco model="nao">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.0043" iterations="4" ls_iterations="8" integrator="Euler">
    <flag eulerdamp="disable"/>
  </option>

  <asset>
    <mesh name="left_sole" vertex="0.00084 -0.04400 -0.01600 0.00750 -0.04400 -0.01594 0.01417 -0.04400 -0.01575 0.02084 -0.04400 -0.01544 0.02750 -0.04400 -0.01500 0.03417 -0.04400 -0.01444 0.04084 -0.04400 -0.01375 0.04750 -0.04400 -0.01294 0.05417 -0.04400 -0.01200 0.06084 -0.04400 -0.01094 0.06750 -0.04400 -0.00975 0.07417 -0.04400 -0.00844 0.08084 -0.04400 -0.00700 0.08750 -0.04400 -0.00544 0.09417 -0.04400 -0.00375 0.10084 -0.04400 -0.00194 0.10750 -0.04400 -0.00000 0.00084 0.04400 -0.01600 0.00750 0.04400 -0.01594 0.01417 0.04400 -0.01575 0.02084 0.04400 -0.01544 0.02750 0.04400 -0.01500 0.03417 0.04400 -0.01444 0.04084 0.04400 -0.01375 0.04750 0.04400 -0.01294 0.05417 0.04400 -0.01200 0.06084 0.04400 -0.01094 0.06750 0.04400 -0.00975 0.07417 0.04400 -0.00844 0.08084 0.04400 -0.00700 0.08750 0.04400 -0.00544 0.09417 0.04400 -0.00375 0.10084 0.04400 -0.00194 0.10750 0.04400 -0.00000"/>
    <mesh name="right_sole" vertex="0.00084 -0.04400 -0.01600 0.00750 -0.04400 -0.01594 0.01417 -0.04400 -0.01575 0.02084 -0.04400 -0.01544 0.02750 -0.04400 -0.01500 0.03417 -0.04400 -0.01444 0.04084 -0.04400 -0.01375 0.04750 -0.04400 -0.01294 0.05417 -0.04400 -0.01200 0.06084 -0.04400 -0.01094 0.06750 -0.04400 -0.00975 0.07417 -0.04400 -0.00844 0.08084 -0.04400 -0.00700 0.08750 -0.04400 -0.00544 0.09417 -0.04400 -0.00375 0.10084 -0.04400 -0.00194 0.10750 -0.04400 -0.00000 0.00084 0.04400 -0.01600 0.00750 0.04400 -0.01594 0.01417 0.04400 -0.01575 0.02084 0.04400 -0.01544 0.02750 0.04400 -0.01500 0.03417 0.04400 -0.01444 0.04084 0.04400 -0.01375 0.04750 0.04400 -0.01294 0.05417 0.04400 -0.01200 0.06084 0.04400 -0.01094 0.06750 0.04400 -0.00975 0.07417 0.04400 -0.00844 0.08084 0.04400 -0.00700 0.08750 0.04400 -0.00544 0.09417 0.04400 -0.00375 0.10084 0.04400 -0.00194 0.10750 0.04400 -0.00000"/>
  </asset>

  <default>
    <geom contype="0" conaffinity="0" rgba="0.85 0.85 0.9 1"/>
    <default class="sole">
      <geom contype="2" conaffinity="0" condim="3" friction="1.0 0.005 0.0001"
            mass="0" rgba="0.2 0.2 0.2 0.4"/>
    </default>
  </default>

  <worldbody>
    <geom name="floor" type="plane" size="0 0 0.05" contype="1" conaffinity="2" condim="3" rgba="0.8 0.8 0.8 1"/>
    <!-- The paper's stand (section 3.1, Fig. 2): a 50 cm square whose poles, about 70 cm
         high, catch the robot when it tips.  The poles stand at the middle of the square's
         sides, 25 cm from the robot: at the corners (25 cm to each side) they would not
         catch a fall straight forward or backward, as nothing of the robot reaches 13 cm
         to the side.  Only the head touches them (contype 4): it is the first part to
         reach a pole tipping forward or backward; the side poles are drawn only (the
         robot on two feet 10 cm apart does not tip sideways).  The surface is drawn, not collided
         (the floor plane is its top). -->
    <geom name="stand" type="box" pos="0 0 -0.01" size="0.25 0.25 0.0099" rgba="0.55 0.4 0.25 1"/>
    <geom name="front_pole" type="capsule" fromto="0.25 0 0 0.25 0 0.7" size="0.012"
          contype="0" conaffinity="4" condim="3" rgba="0.3 0.3 0.35 1"/>
    <geom name="back_pole" type="capsule" fromto="-0.25 0 0 -0.25 0 0.7" size="0.012"
          contype="0" conaffinity="4" condim="3" rgba="0.3 0.3 0.35 1"/>
    <geom name="left_pole" type="capsule" fromto="0 0.25 0 0 0.25 0.7" size="0.012"
          rgba="0.3 0.3 0.35 1"/>
    <geom name="right_pole" type="capsule" fromto="0 -0.25 0 0 -0.25 0.7" size="0.012"
          rgba="0.3 0.3 0.35 1"/>
    <light pos="0 0 2" dir="0 0 -1"/>

    <!-- torso origin 0.3489 m up: sole 0.016 + ankle 0.0452 + tibia 0.1029 + thigh 0.100 + hip 0.085 -->
    <body name="torso" pos="0 0 0.3489">
      <freejoint name="root"/>
      <site name="imu" pos="-0.008 0 0.075" size="0.01"/>
      <geom name="torso" type="box" pos="-0.004 0 0.043" size="0.045 0.07 0.08" mass="1.0496"/>
      <geom name="neck" type="sphere" pos="0 0 0.1265" size="0.02" mass="0.0644"/>
      <geom name="head" type="sphere" pos="0 0 0.175" size="0.065" mass="0.6053" contype="4" conaffinity="0" condim="3"/>

      <geom name="left_hip" type="sphere" pos="0 0.05 -0.085" size="0.03" mass="0.2103"/>
      <geom name="left_thigh" type="capsule" fromto="0 0.05 -0.085 0 0.05 -0.185" size="0.03" mass="0.3897"/>
      <geom name="left_tibia" type="capsule" fromto="0 0.05 -0.185 0 0.05 -0.2879" size="0.025" mass="0.3014"/>
      <geom name="left_ankle" type="sphere" pos="0 0.05 -0.2879" size="0.025" mass="0.1342"/>
      <geom name="left_foot" type="box" pos="0.025 0.05 -0.3229" size="0.08 0.044 0.01" mass="0.1718"/>
      <frame pos="0 0.05 -0.3329">  <!-- the flat foot bottom under the ankle -->
        <geom name="left_sole_round" class="sole" type="sphere" size="0.08889" pos="0.00084 0.00000 0.07289"/>
        <geom name="left_sole_flat" class="sole" type="mesh" mesh="left_sole"/>
      </frame>

      <geom name="right_hip" type="sphere" pos="0 -0.05 -0.085" size="0.03" mass="0.2103"/>
      <geom name="right_thigh" type="capsule" fromto="0 -0.05 -0.085 0 -0.05 -0.185" size="0.03" mass="0.3897"/>
      <geom name="right_tibia" type="capsule" fromto="0 -0.05 -0.185 0 -0.05 -0.2879" size="0.025" mass="0.3014"/>
      <geom name="right_ankle" type="sphere" pos="0 -0.05 -0.2879" size="0.025" mass="0.1342"/>
      <geom name="right_foot" type="box" pos="0.025 -0.05 -0.3229" size="0.08 0.044 0.01" mass="0.1718"/>
      <frame pos="0 -0.05 -0.3329">  <!-- the flat foot bottom under the ankle -->
        <geom name="right_sole_round" class="sole" type="sphere" size="0.08889" pos="0.00084 0.00000 0.07289"/>
        <geom name="right_sole_flat" class="sole" type="mesh" mesh="right_sole"/>
      </frame>

      <!-- arms: upper arm 0.2328 (shoulder + bicep), forearm 0.1424 (elbow + forearm), hand 0.1853 -->
      <body name="left_arm" pos="0 0.098 0.100" euler="0.1745 0 0">
        <joint name="left_shoulder_pitch" axis="0 1 0" range="-2.0857 2.0857" ref="1.5708"
               damping="0.01" armature="0.001"/>
        <geom name="left_upper_arm" type="capsule" fromto="0 0 0 0 0 -0.105" size="0.025" mass="0.2328"/>
        <geom name="left_forearm" type="capsule" fromto="0 0 -0.105 0 0 -0.161" size="0.022" mass="0.1424"/>
        <geom name="left_hand" type="sphere" pos="0 0 -0.19" size="0.025" mass="0.1853"/>
      </body>
      <body name="right_arm" pos="0 -0.098 0.100" euler="-0.1745 0 0">
        <joint name="right_shoulder_pitch" axis="0 1 0" range="-2.0857 2.0857" ref="1.5708"
               damping="0.01" armature="0.001"/>
        <geom name="right_upper_arm" type="capsule" fromto="0 0 0 0 0 -0.105" size="0.025" mass="0.2328"/>
        <geom name="right_forearm" type="capsule" fromto="0 0 -0.105 0 0 -0.161" size="0.022" mass="0.1424"/>
        <geom name="right_hand" type="sphere" pos="0 0 -0.19" size="0.025" mass="0.1853"/>
      </body>
    </body>
  </worldbody>

  <!-- NAO's servos hold a commanded angle; torque limited to the motor's 1.33 N.m.
       The 8.3 rad/s speed limit is applied to the commanded angle by the env. -->
  <actuator>
    <position name="left_shoulder_pitch" joint="left_shoulder_pitch" kp="8" kv="0.25"
              ctrlrange="-2.0857 2.0857" forcerange="-1.33 1.33"/>
    <position name="right_shoulder_pitch" joint="right_shoulder_pitch" kp="8" kv="0.25"
              ctrlrange="-2.0857 2.0857" forcerange="-1.33 1.33"/>
  </actuator>

  <sensor>
    <framezaxis name="torso_zaxis" objtype="site" objname="imu"/>
    <gyro name="torso_gyro" site="imu"/>
    <jointpos name="left_shoulder" joint="left_shoulder_pitch"/>
    <jointpos name="right_shoulder" joint="right_shoulder_pitch"/>
  </sensor>
</mujoco>
