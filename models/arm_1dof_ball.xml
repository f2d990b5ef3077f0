<!--
  Experiment 2a (Gruendemann thesis [T] section 2.4.1, Fig. 2.4A): one segment held upright,
  carrying a ball at its distal end, stabilised only by two antagonist mono-articular muscles.

  Sources:  [T] thesis tables A.1-A.3 and section 2.4;  [S] Stroeve 1998 via [T] table A.2.
  Conventions (docs/coupling.md):
    * The arm moves in the x-z plane; gravity is -z. Joint angles are the thesis's absolute
      segment angles: qpos = alpha, alpha = pi/2 is upright. The bodies are drawn in that upright
      pose and every hinge has ref = its initial angle, so qpos0 (and mj_resetData) is the start
      pose of [T] 2.4.1: [alpha1, alpha2] = [pi/2, 0].
    * Muscles are fixed tendons whose coefficients are the moment arms ([T] eq. 2.4); the
      constant offset l_r of eq. 2.4 is in arm_1dof_ball.muscles.toml and is added by the binding.
      The flexor shortens when alpha grows (coef -r), the antagonist lengthens (coef +r).
    * Each muscle drives a <motor> on its tendon with gear -1: ctrl is the muscle (tendon)
      tension in N, positive = pulling. The control callback (musclesim.sim) writes it.
-->
<mujoco model="arm_1dof_ball">
  <compiler angle="radian" autolimits="true" inertiafromgeom="false"/>
  <!-- 9.81 m/s^2: [T] 2.4. RK4 as in [T] Fig. 2.3; time step: docs/coupling.md -->
  <option timestep="0.00025" integrator="RK4" gravity="0 0 -9.81"/>
  <size memory="1M"/>
  <visual>
    <global offwidth="640" offheight="480"/>
  </visual>
  <default>
    <geom contype="0" conaffinity="0" rgba="0.8 0.6 0.5 1"/>
  </default>

  <worldbody>
    <light name="key_light" pos="0 -1.5 1.5" dir="0 1 -1" directional="true"/>
    <camera name="side" pos="0 -1.4 0.2" xyaxes="1 0 0 0 0 1"/>
    <camera name="oblique" pos="0.9 -1.0 0.6" xyaxes="0.74 0.67 0 -0.25 0.28 0.93"/>
    <geom name="floor" type="plane" pos="0 0 -0.1" size="1 1 0.01" rgba="0.9 0.9 0.9 1"/>
    <site name="shoulder_anchor" pos="0 0 0" size="0.015" rgba="0.3 0.3 0.3 1"/>
    <!-- upper segment: l1 = 0.32 m, m1 = 1.8 kg, J1 = 0.015 kg m^2 about its centre of mass
         ([T] 2.4.1, table A.1); centre of mass at mid-segment (J1 = m1 l1^2 / 12 of a uniform rod) -->
    <body name="arm" pos="0 0 0">
      <joint name="shoulder" type="hinge" axis="0 -1 0" ref="1.5707963267948966"
             range="0 3.141592653589793" limited="false"/>
      <inertial pos="0 0 0.16" mass="1.8" diaginertia="0.015 0.015 0.0001"/>
      <geom name="arm_geom" type="capsule" fromto="0 0 0 0 0 0.32" size="0.02"/>
      <!-- the ball: m = 1 kg, J = 0.0008 kg m^2 ([T] 2.4.1), on its own free hinge (alpha2) -->
      <body name="ball" pos="0 0 0.32">
        <joint name="ball_spin" type="hinge" axis="0 -1 0"/>
        <inertial pos="0 0 0" mass="1.0" diaginertia="0.0008 0.0008 0.0008"/>
        <geom name="ball_geom" type="sphere" size="0.04" rgba="0.2 0.4 0.8 1"/>
        <site name="ball" pos="0 0 0" size="0.01"/>
      </body>
    </body>
  </worldbody>

  <tendon>
    <!-- moment arms 0.03 m ([T] 2.4.1); mono-articular: the proximal end is fixed at the shoulder -->
    <fixed name="m1_flexor">
      <joint joint="shoulder" coef="-0.03"/>
    </fixed>
    <fixed name="m2_extensor">
      <joint joint="shoulder" coef="0.03"/>
    </fixed>
  </tendon>

  <actuator>
    <motor name="m1_flexor" tendon="m1_flexor" gear="-1"/>
    <motor name="m2_extensor" tendon="m2_extensor" gear="-1"/>
  </actuator>

  <sensor>
    <jointpos name="shoulder_angle" joint="shoulder"/>
    <jointvel name="shoulder_velocity" joint="shoulder"/>
    <framepos name="ball_position" objtype="site" objname="ball"/>
    <tendonpos name="m1_flexor_length" tendon="m1_flexor"/>
    <tendonpos name="m2_extensor_length" tendon="m2_extensor"/>
  </sensor>

  <keyframe>
    <key name="upright" qpos="1.5707963267948966 0"/>
  </keyframe>
</mujoco>
