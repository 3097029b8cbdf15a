<!-- The 3-DOF arm of arm.xml set up for whiteboard erasing (SPEC section 4, paper section V-B): no
     hammer weight; the forearm is two bodies joined rigidly at a 6-axis force/torque sensor site
     (MuJoCo force and torque sensors measure what the outer part receives from the inner one); an
     eraser on a passive pitch hinge at the tip; a vertical whiteboard, the plane x = 0.35 m facing the
     arm. Only the eraser and the board collide. The same masses, armature, friction loss, belt tendon
     and motors as arm.xml. -->
<mujoco model="arm_whiteboard">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="Euler" iterations="4" ls_iterations="6">
    <flag eulerdamp="disable"/>
  </option>
  <default>
    <geom contype="0" conaffinity="0" rgba="0.6 0.6 0.65 1"/>
    <joint frictionloss="0.383"/>
  </default>
  <worldbody>
    <geom name="board" type="plane" pos="0.35 0 0.3" zaxis="-1 0 0" size="0.5 0.5 0.01"
          contype="1" conaffinity="1" friction="0.3" rgba="0.95 0.95 0.95 1"/>
    <body name="shoulder" pos="0 0 0">
      <joint name="shoulder_yaw" type="hinge" axis="0 0 1" armature="4.143e-3" range="-1.57 1.57"/>
      <geom name="shoulder" type="cylinder" fromto="0 0 0 0 0 0.055" size="0.04" mass="1.278"/>
      <body name="upper_arm" pos="0 0 0.055">
        <joint name="shoulder_pitch" type="hinge" axis="0 -1 0" armature="10.501e-3"/>
        <geom name="upper_arm" type="capsule" fromto="0 0 0 0.223 0 0" size="0.015" mass="0.094"/>
        <body name="forearm" pos="0.223 0 0">
          <joint name="elbow_pitch" type="hinge" axis="0 -1 0" armature="8.502e-3" range="-2.8 2.8"/>
          <geom name="forearm_inner" type="capsule" fromto="0 0 0 0.145 0 0" size="0.015" mass="0.175"/>
          <body name="forearm_outer" pos="0.145 0 0">
            <site name="ft_sensor" size="0.012"/>
            <geom name="forearm_outer" type="capsule" fromto="0 0 0 0.145 0 0" size="0.015" mass="0.175"/>
            <body name="eraser" pos="0.145 0 0">
              <joint name="eraser_pitch" type="hinge" axis="0 -1 0" damping="0.05" stiffness="0.5"
                     frictionloss="0" range="-1.2 1.2"/>
              <geom name="eraser" type="capsule" fromto="0.02 -0.04 0 0.02 0.04 0" size="0.015"
                    mass="0.08" contype="1" conaffinity="1" friction="0.3" rgba="0.2 0.3 0.8 1"/>
            </body>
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
    <position name="yaw_servo" joint="shoulder_yaw" kp="60" kv="2" ctrlrange="-1.57 1.57"/>
  </actuator>
  <sensor>
    <force name="ft_force" site="ft_sensor"/>
    <torque name="ft_torque" site="ft_sensor"/>
  </sensor>
</mujoco>
