<!--
  hoap2: a Fujitsu HOAP-2-class humanoid (about 7 kg, 0.5 m, 25 DOF) that stands on its own
  feet while its right arm is taught a whiteboard-cleaning skill by hand (SPEC section 5).

  Written here from the SPEC's public model data: chest 2.38 kg; thigh 0.100 and shank
  0.100 long; foot box 0.095 x 0.065; upper arm 0.101, forearm 0.100; shoulders at
  (-0.034, +-0.0995, 0.09) from the waist joint; joints about 9 N.m and 5 rad/s.  The other
  masses (kg) are ours, chosen so the total is about 7: pelvis 0.80, head 0.30 (neck
  links 0.04); per leg hip yaw link 0.10, hip roll link 0.10, thigh 0.35, shank 0.30,
  ankle link 0.10, foot 0.25; per arm shoulder 0.10, upper arm 0.20, forearm 0.12,
  hand 0.03; sponge 0.03.  Ankle 0.04 above the sole; hips 0.039 to each side.

  Degrees of freedom (25 actuated): per leg hip yaw, hip roll, hip pitch, knee, ankle
  pitch, ankle roll; per arm shoulder pitch, shoulder roll, upper-arm yaw, elbow; a hand
  (gripper) joint per arm; waist pitch; neck yaw and pitch.  Plus the sponge's passive
  two-DOF attachment at the right hand (sprung, damped, unactuated).  Every actuated joint
  is torque-controlled (motor, +-9 N.m; the env computes its PD and balance torques at
  the physics rate, as HOAP-2's modified 1 ms torque loop does).  The right arm's joints
  carry HOAP-2's high static friction (frictionloss) and viscous friction (damping), which
  the teaching controller compensates.

  Axes: x forward, y left, z up.  A positive pitch joint turns about +y (the limb below
  swings back), a positive roll joint about +x.

  Contact (bitmasks keep every other pair out): the four corner spheres of each sole meet
  the floor, each inside a touch-sensor site (the FSRs), with the high friction of the
  paper's anti-slip coating (the hand's push on the board turns the robot about the
  vertical, which the soles must hold: with MuJoCo's pyramidal cones the soles crept
  round under a steady 1.5 N.m, about 48 degrees in 5 s; elliptic cones with impratio 10
  hold it to about 1 degree). The option line's 12 solver iterations (16 line-search)
  and the sole spheres' solimp 0.99 0.999 0.001 came from the same search: neither alone
  held the soles (the foot's yaw 3.2 s into a reproduction went from -14 to -13
  degrees), they stayed in, and every hoap2 figure since is computed with them; 12
  iterations exceed physics.MAX_UNROLL, so the step runs MJX's solver loop. The sponge (a pad with four contact spheres
  on its face) meets the whiteboard, a mocap box whose pose the env sets per episode, inside a touch site (the
  true contact force the feet's estimate is judged against). Its spheres sit at the face's corners (1.5 cm either
  side of the middle) and its passive two-DOF attachment turns at most 45 degrees either way (a gimbal's working
  range): with the spheres 1 cm either side and the attachment free, the friction on the dragged face, 2.5 cm ahead
  of the attachment's axes, turned the pad over onto its side (sponge_b -0.27 to -2.15 rad in 0.6 s of a
  demonstration) and the teacher's press then went into the robot instead of the board.
-->
<mujoco model="hoap2">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.004" iterations="12" ls_iterations="16" integrator="implicitfast" cone="elliptic" impratio="10">
    <flag eulerdamp="disable"/>
  </option>

  <default>
    <geom contype="0" conaffinity="0" rgba="0.85 0.85 0.9 1"/>
    <joint damping="0.05" armature="0.01" limited="false"/>
    <motor ctrlrange="-9 9"/>
    <site rgba="1 0.2 0.2 0.3"/>
    <default class="fsr">
      <geom type="sphere" size="0.005" contype="2" conaffinity="1" condim="3" solimp="0.99 0.999 0.001"
            friction="1.5 0.005 0.0001" mass="0" rgba="0.2 0.2 0.2 1"/>
      <site type="sphere" size="0.008"/>
    </default>
    <default class="pad">
      <!-- a sponge is soft: a slow, well-damped contact (40 ms) -->
      <geom type="sphere" size="0.005" contype="8" conaffinity="4" condim="3" solref="0.04 1"
            friction="0.3 0.005 0.0001" mass="0" rgba="1 0.85 0.2 1"/>
    </default>
    <default class="arm">
      <joint frictionloss="0.1" damping="0.1"/>
    </default>
  </default>

  <worldbody>
    <light pos="0 0 2" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="0 0 0.05" contype="1" conaffinity="2" condim="3"
          rgba="0.8 0.8 0.8 1"/>
    <!-- the whiteboard: its face (the -x side) 0.26 m ahead of the pelvis by default -->
    <body name="board" mocap="true" pos="0.27 0 0.35">
      <geom name="board" type="box" size="0.01 0.3 0.25" contype="4" conaffinity="8"
            condim="3" friction="0.3 0.005 0.0001" rgba="0.95 0.95 0.95 1"/>
    </body>

    <!-- the hip joints sit 0.24 m above the sole with straight legs -->
    <body name="pelvis" pos="0 0 0.24">
      <freejoint name="root"/>
      <geom name="pelvis" type="box" pos="0 0 0.035" size="0.045 0.07 0.035" mass="0.80"/>
      <body name="chest" pos="0 0 0.06">
        <joint name="waist" axis="0 1 0"/>
        <geom name="chest" type="box" pos="-0.02 0 0.07" size="0.05 0.075 0.07" mass="2.38"/>
        <body name="neck" pos="-0.02 0 0.12">
          <joint name="neck_yaw" axis="0 0 1"/>
          <geom type="sphere" size="0.015" mass="0.04"/>
          <body name="head" pos="0 0 0.01">
            <joint name="neck_pitch" axis="0 1 0"/>
            <geom name="head" type="sphere" pos="0 0 0.045" size="0.045" mass="0.30"/>
          </body>
        </body>
        <body name="left_shoulder" pos="-0.034 0.0995 0.09">
          <joint name="left_shoulder_pitch" axis="0 1 0"/>
          <geom type="sphere" size="0.02" mass="0.10"/>
          <body name="left_upper_arm">
            <joint name="left_shoulder_roll" axis="1 0 0"/>
            <joint name="left_arm_yaw" axis="0 0 1"/>
            <geom type="capsule" fromto="0 0 0 0 0 -0.101" size="0.018" mass="0.20"/>
            <body name="left_forearm" pos="0 0 -0.101">
              <joint name="left_elbow" axis="0 1 0"/>
              <geom type="capsule" fromto="0 0 0 0 0 -0.085" size="0.016" mass="0.12"/>
              <body name="left_hand" pos="0 0 -0.085">
                <joint name="left_hand" axis="1 0 0"/>
                <geom name="left_hand" type="box" pos="0 0 -0.0075" size="0.012 0.006 0.0075"
                      mass="0.03"/>
              </body>
            </body>
          </body>
        </body>
        <body name="right_shoulder" pos="-0.034 -0.0995 0.09">
          <joint name="right_shoulder_pitch" class="arm" axis="0 1 0"/>
          <geom type="sphere" size="0.02" mass="0.10"/>
          <body name="right_upper_arm">
            <joint name="right_shoulder_roll" class="arm" axis="1 0 0"/>
            <joint name="right_arm_yaw" class="arm" axis="0 0 1"/>
            <geom type="capsule" fromto="0 0 0 0 0 -0.101" size="0.018" mass="0.20"/>
            <body name="right_forearm" pos="0 0 -0.101">
              <joint name="right_elbow" class="arm" axis="0 1 0"/>
              <geom type="capsule" fromto="0 0 0 0 0 -0.085" size="0.016" mass="0.12"/>
              <body name="right_hand" pos="0 0 -0.085">
                <joint name="right_hand" axis="1 0 0"/>
                <geom name="right_hand" type="box" pos="0 0 -0.0075" size="0.012 0.006 0.0075"
                      mass="0.03"/>
                <!-- the sponge on its passive two-DOF attachment -->
                <body name="sponge_link" pos="0 0 -0.015">
                  <joint name="sponge_a" axis="0 1 0" limited="true" range="-0.785 0.785"
                         stiffness="0.05" damping="0.01" armature="0.0001"/>
                  <joint name="sponge_b" axis="1 0 0" limited="true" range="-0.785 0.785"
                         stiffness="0.05" damping="0.01" armature="0.0001"/>
                  <!-- a flat pad: four contact spheres at its face's corners, so that it
                       lies flat on the board (a single sphere could not resist the
                       attachment's turning); the attachment turns 45 degrees either way -->
                  <geom name="sponge" type="box" pos="0 0 -0.012" size="0.015 0.015 0.006"
                        mass="0.03" rgba="1 0.85 0.2 1"/>
                  <geom name="sponge_0" class="pad" pos="0.015 0.015 -0.02"/>
                  <geom name="sponge_1" class="pad" pos="0.015 -0.015 -0.02"/>
                  <geom name="sponge_2" class="pad" pos="-0.015 0.015 -0.02"/>
                  <geom name="sponge_3" class="pad" pos="-0.015 -0.015 -0.02"/>
                  <site name="sponge" type="box" pos="0 0 -0.02" size="0.018 0.018 0.008"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>

      <body name="left_hip_yaw" pos="0 0.039 0">
        <joint name="left_hip_yaw" axis="0 0 1"/>
        <geom type="sphere" size="0.015" mass="0.10"/>
        <body name="left_hip_roll">
          <joint name="left_hip_roll" axis="1 0 0"/>
          <geom type="sphere" size="0.015" mass="0.10"/>
          <body name="left_thigh">
            <joint name="left_hip_pitch" axis="0 1 0"/>
            <geom type="capsule" fromto="0 0 0 0 0 -0.1" size="0.022" mass="0.35"/>
            <body name="left_shank" pos="0 0 -0.1">
              <joint name="left_knee" axis="0 1 0"/>
              <geom name="left_knee" type="capsule" fromto="0 0 0 0 0 -0.1" size="0.02"
                    mass="0.30"/>
              <body name="left_ankle" pos="0 0 -0.1">
                <joint name="left_ankle_pitch" axis="0 1 0"/>
                <geom type="sphere" size="0.015" mass="0.10"/>
                <body name="left_foot">
                  <joint name="left_ankle_roll" axis="1 0 0"/>
                  <geom name="left_foot" type="box" pos="0.01 0 -0.03" size="0.0475 0.0325 0.01"
                        mass="0.25"/>
                  <geom name="left_fsr_0" class="fsr" pos="0.0575 0.0275 -0.035"/>
                  <geom name="left_fsr_1" class="fsr" pos="0.0575 -0.0275 -0.035"/>
                  <geom name="left_fsr_2" class="fsr" pos="-0.0375 0.0275 -0.035"/>
                  <geom name="left_fsr_3" class="fsr" pos="-0.0375 -0.0275 -0.035"/>
                  <site name="left_fsr_0" class="fsr" pos="0.0575 0.0275 -0.035"/>
                  <site name="left_fsr_1" class="fsr" pos="0.0575 -0.0275 -0.035"/>
                  <site name="left_fsr_2" class="fsr" pos="-0.0375 0.0275 -0.035"/>
                  <site name="left_fsr_3" class="fsr" pos="-0.0375 -0.0275 -0.035"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>

      <body name="right_hip_yaw" pos="0 -0.039 0">
        <joint name="right_hip_yaw" axis="0 0 1"/>
        <geom type="sphere" size="0.015" mass="0.10"/>
        <body name="right_hip_roll">
          <joint name="right_hip_roll" axis="1 0 0"/>
          <geom type="sphere" size="0.015" mass="0.10"/>
          <body name="right_thigh">
            <joint name="right_hip_pitch" axis="0 1 0"/>
            <geom type="capsule" fromto="0 0 0 0 0 -0.1" size="0.022" mass="0.35"/>
            <body name="right_shank" pos="0 0 -0.1">
              <joint name="right_knee" axis="0 1 0"/>
              <geom name="right_knee" type="capsule" fromto="0 0 0 0 0 -0.1" size="0.02"
                    mass="0.30"/>
              <body name="right_ankle" pos="0 0 -0.1">
                <joint name="right_ankle_pitch" axis="0 1 0"/>
                <geom type="sphere" size="0.015" mass="0.10"/>
                <body name="right_foot">
                  <joint name="right_ankle_roll" axis="1 0 0"/>
                  <geom name="right_foot" type="box" pos="0.01 0 -0.03" size="0.0475 0.0325 0.01"
                        mass="0.25"/>
                  <geom name="right_fsr_0" class="fsr" pos="0.0575 0.0275 -0.035"/>
                  <geom name="right_fsr_1" class="fsr" pos="0.0575 -0.0275 -0.035"/>
                  <geom name="right_fsr_2" class="fsr" pos="-0.0375 0.0275 -0.035"/>
                  <geom name="right_fsr_3" class="fsr" pos="-0.0375 -0.0275 -0.035"/>
                  <site name="right_fsr_0" class="fsr" pos="0.0575 0.0275 -0.035"/>
                  <site name="right_fsr_1" class="fsr" pos="0.0575 -0.0275 -0.035"/>
                  <site name="right_fsr_2" class="fsr" pos="-0.0375 0.0275 -0.035"/>
                  <site name="right_fsr_3" class="fsr" pos="-0.0375 -0.0275 -0.035"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="left_hip_yaw" joint="left_hip_yaw"/>
    <motor name="left_hip_roll" joint="left_hip_roll"/>
    <motor name="left_hip_pitch" joint="left_hip_pitch"/>
    <motor name="left_knee" joint="left_knee"/>
    <motor name="left_ankle_pitch" joint="left_ankle_pitch"/>
    <motor name="left_ankle_roll" joint="left_ankle_roll"/>
    <motor name="right_hip_yaw" joint="right_hip_yaw"/>
    <motor name="right_hip_roll" joint="right_hip_roll"/>
    <motor name="right_hip_pitch" joint="right_hip_pitch"/>
    <motor name="right_knee" joint="right_knee"/>
    <motor name="right_ankle_pitch" joint="right_ankle_pitch"/>
    <motor name="right_ankle_roll" joint="right_ankle_roll"/>
    <motor name="waist" joint="waist"/>
    <motor name="neck_yaw" joint="neck_yaw"/>
    <motor name="neck_pitch" joint="neck_pitch"/>
    <motor name="left_shoulder_pitch" joint="left_shoulder_pitch"/>
    <motor name="left_shoulder_roll" joint="left_shoulder_roll"/>
    <motor name="left_arm_yaw" joint="left_arm_yaw"/>
    <motor name="left_elbow" joint="left_elbow"/>
    <motor name="left_hand" joint="left_hand"/>
    <motor name="right_shoulder_pitch" joint="right_shoulder_pitch"/>
    <motor name="right_shoulder_roll" joint="right_shoulder_roll"/>
    <motor name="right_arm_yaw" joint="right_arm_yaw"/>
    <motor name="right_elbow" joint="right_elbow"/>
    <motor name="right_hand" joint="right_hand"/>
  </actuator>

  <sensor>
    <touch name="left_fsr_0" site="left_fsr_0"/>
    <touch name="left_fsr_1" site="left_fsr_1"/>
    <touch name="left_fsr_2" site="left_fsr_2"/>
    <touch name="left_fsr_3" site="left_fsr_3"/>
    <touch name="right_fsr_0" site="right_fsr_0"/>
    <touch name="right_fsr_1" site="right_fsr_1"/>
    <touch name="right_fsr_2" site="right_fsr_2"/>
    <touch name="right_fsr_3" site="right_fsr_3"/>
    <touch name="sponge" site="sponge"/>
  </sensor>
</mujoco>
