<!-- The low-inertia, backdrivable 3-DOF arm (SPEC section 4; papers/backdrivable-arm-hammer-whiteboard.txt),
     written here from the SPEC's facts.
     Frame: x forward, z up; the base (shoulder yaw axis) at the origin, the shoulder pitch axis 0.055 m
     above it. Pitch angles are counter-clockwise in the x-z plane seen from +y (axis 0 -1 0): at 0 the
     upper arm points along +x, at pi/2 straight up; the elbow angle is the forearm's relative to it.
     Masses: shoulder 1.278 kg, upper arm 0.094 kg, forearm 0.350 kg, each link as a rod of its length;
     rotor inertias through the 10:1 reducers as armature (4.143e-3, 10.501e-3, 8.502e-3 kg m^2); motor
     static friction 0.383 N m as frictionloss. The elbow motor sits at the shoulder and drives the elbow
     through a 1:1 timing belt, so its torque acts on the forearm's absolute angle (shoulder + elbow): a
     fixed tendon q_pitch + q_elbow carries it (its reaction is on the base). Torque motors, peak 24.8 N m;
     the yaw joint is held by a stiff position servo (the paper fixes it). No collisions: the hammer's
     nail region and the table are tested kinematically by the env. -->
<mujoco model="arm">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="Euler" iterations="2" ls_iterations="4">
    <flag eulerdamp="disable"/>
  </option>
  <default>
    <geom contype="0" conaffinity="0" rgba="0.6 0.6 0.65 1"/>
    <joint frictionloss="0.383"/>
  </default>
  <worldbody>
    <geom name="table" type="plane" size="0.8 0.8 0.01" rgba="0.8 0.75 0.7 1"/>
    <site name="nail" pos="-0.5 0 0.05" size="0.03" rgba="1 0.2 0.2 0.4"/>
    <body name="shoulder" pos="0 0 0">
      <joint name="shoulder_yaw" type="hinge" axis="0 0 1" armature="4.143e-3" range="-1.57 1.57"/>
      <geom name="shoulder" type="cylinder" fromto="0 0 0 0 0 0.055" size="0.04" mass="1.278"/>
      <body name="upper_arm" pos="0 0 0.055">
        <joint name="shoulder_pitch" type="hinge" axis="0 -1 0" armature="10.501e-3"/>
        <geom name="upper_arm" type="capsule" fromto="0 0 0 0.223 0 0" size="0.015" mass="0.094"/>
        <body name="forearm" pos="0.223 0 0">
          <joint name="elbow_pitch" type="hinge" axis="0 -1 0" armature="8.502e-3" range="-2.8 2.8"/>
          <geom name="forearm" type="capsule" fromto="0 0 0 0.29 0 0" size="0.015" mass="0.35"/>
          <body name="hammer" pos="0.29 0 0">
            <geom name="weight" type="sphere" size="0.025" mass="0.5" rgba="0.3 0.3 0.3 1"/>
            <site name="end_effector" size="0.01"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <tendon>
    <fixed name="belt">
      <joint joint="shoulder_pitch" coef="1"/>
      <joint joint="elbow_pitch" coef="1"/>
    </fixed>
  </tendon>
  <actuator>
    <motor name="motor1" joint="shoulder_pitch" ctrlrange="-24.8 24.8"/>
    <motor name="motor2" tendon="belt" ctrlrange="-24.8 24.8"/>
    <position name="yaw_hold" joint="shoulder_yaw" kp="200" kv="5" ctrlrange="-1.57 1.57"/>
  </actuator>
  <sensor>
    <framepos name="ee_pos" objtype="site" objname="end_effector"/>
    <framelinvel name="ee_vel" objtype="site" objname="end_effector"/>
  </sensor>
</mujoco>
