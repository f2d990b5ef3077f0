<!--
  Experiment 2b (Gruendemann thesis [T] section 2.4.2, Fig. 2.4B): upper and lower arm held
  upright, a ball at the hand, six muscles (two shoulder, two elbow, two bi-articular).

  Sources:  [T] thesis tables A.1-A.3, sections 2.2.1 and 2.4;  [S] Stroeve 1998 via [T] A.1/A.2.
  Conventions (docs/coupling.md):
    * The arm moves in the x-z plane; gravity is -z. qpos(shoulder) = alpha1, the absolute angle
      of the upper arm from +x; qpos(elbow) = alpha2 - alpha1, the elbow's relative angle (0 = straight).
      The thesis start "all joint angles 0.5 pi" (absolute angles, upright) is qpos0 = [pi/2, 0, 0]
      through each hinge's ref.
    * Muscles: fixed tendons with the moment arms of [T] table A.2 as coefficients ([T] eq. 2.4;
      flexors -r, extensors +r); rest lengths l_r in arm_2dof_ball.muscles.toml.
    * Joint damping B1 = 0.3, B2 = 0.2 N m s/rad ([T] table A.1) is MuJoCo joint damping; the
      exponential passive joint torque of [T] eq. 2.45 is written by the control callback into
      the two "*_passive" motors (parameters in the .muscles.toml file).
    * ctrl of a muscle motor (gear -1) is the muscle tension in N.
-->
<mujoco model="arm_2dof_ball">
  <compiler angle="radian" autolimits="true" inertiafromgeom="false"/>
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
    <camera name="side" pos="0 -2.0 0.35" xyaxes="1 0 0 0 0 1"/>
    <camera name="oblique" pos="1.2 -1.4 0.9" xyaxes="0.76 0.65 0 -0.25 0.29 0.92"/>
    <geom name="floor" type="plane" pos="0 0 -0.1" size="1 1 0.01" rgba="0.9 0.9 0.9 1"/>
    <site name="shoulder_anchor" pos="0 0 0" size="0.015" rgba="0.3 0.3 0.3 1"/>
    <!-- upper arm: l1 = 0.32 m, m1 = 1.8 kg, J1 = 0.015 kg m^2 ([T] A.1); centre of mass mid-segment -->
    <body name="upper_arm" pos="0 0 0">
      <joint name="shoulder" type="hinge" axis="0 -1 0" ref="1.5707963267948966"
             range="0 3.141592653589793" limited="false" damping="0.3"/>
      <inertial pos="0 0 0.16" mass="1.8" diaginertia="0.015 0.015 0.0001"/>
      <geom name="upper_arm_geom" type="capsule" fromto="0 0 0 0 0 0.32" size="0.02"/>
      <!-- lower arm: l2 = 0.32 m, m2 = 0.4 kg, J2 = 0.013 kg m^2 ([T] A.1); centre of mass mid-segment
           (gap: [T] gives no centre-of-mass position). Elbow range [alpha1 - 0.1 pi, alpha1 + 0.9 pi]
           ([T] 2.1.1) is the relative range [-0.1 pi, 0.9 pi]. -->
      <body name="lower_arm" pos="0 0 0.32">
        <joint name="elbow" type="hinge" axis="0 -1 0" ref="0"
               range="-0.3141592653589793 2.827433388230814" limited="false" damping="0.2"/>
        <inertial pos="0 0 0.16" mass="0.4" diaginertia="0.013 0.013 0.0001"/>
        <geom name="lower_arm_geom" type="capsule" fromto="0 0 0 0 0 0.32" size="0.018"/>
        <site name="hand" pos="0 0 0.32" size="0.01"/>
        <!-- ball: m3 = 1 kg, J3 = 0.0008 kg m^2 ([T] A.1, 2.4.2) on its own free hinge (alpha3) -->
        <body name="ball" pos="0 0 0.32">
          <joint name="ball_spin" type="hinge" axis="0 -1 0"/>
          <inertial pos="0 0 0" mass="1.0" diaginertia="0.0008 0.0008 0.0008"/>
          <geom name="ball_geom" type="sphere" size="0.04" rgba="0.2 0.4 0.8 1"/>
          <site name="ball" pos="0 0 0" size="0.01"/>
        </body>
      </body>
    </body>
  </worldbody>

  <tendon>
    <!-- moment arms r_i1 (shoulder), r_i2 (elbow) of [T] table A.2 ([S]) -->
    <fixed name="m1_shoulder_flexor"><joint joint="shoulder" coef="-0.03"/></fixed>
    <fixed name="m2_shoulder_extensor"><joint joint="shoulder" coef="0.03"/></fixed>
    <fixed name="m3_elbow_flexor"><joint joint="elbow" coef="-0.03"/></fixed>
    <fixed name="m4_elbow_extensor"><joint joint="elbow" coef="0.03"/></fixed>
    <fixed name="m5_biarticular_flexor">
      <joint joint="shoulder" coef="-0.025"/>
      <joint joint="elbow" coef="-0.04"/>
    </fixed>
    <fixed name="m6_biarticular_extensor">
      <joint joint="shoulder" coef="0.025"/>
      <joint joint="elbow" coef="0.04"/>
    </fixed>
  </tendon>

  <actuator>
    <motor name="m1_shoulder_flexor" tendon="m1_shoulder_flexor" gear="-1"/>
    <motor name="m2_shoulder_extensor" tendon="m2_shoulder_extensor" gear="-1"/>
    <motor name="m3_elbow_flexor" tendon="m3_elbow_flexor" gear="-1"/>
    <motor name="m4_elbow_extensor" tendon="m4_elbow_extensor" gear="-1"/>
    <motor name="m5_biarticular_flexor" tendon="m5_biarticular_flexor" gear="-1"/>
    <motor name="m6_biarticular_extensor" tendon="m6_biarticular_extensor" gear="-1"/>
    <!-- passive joint torque of [T] eq. 2.45 (stiffness part), written by the callback -->
    <motor name="shoulder_passive" joint="shoulder" gear="1"/>
    <motor name="elbow_passive" joint="elbow" gear="1"/>
  </actuator>

  <sensor>
    <jointpos name="shoulder_angle" joint="shoulder"/>
    <jointpos name="elbow_angle" joint="elbow"/>
    <jointvel name="shoulder_velocity" joint="shoulder"/>
    <jointvel name="elbow_velocity" joint="elbow"/>
    <framepos name="ball_position" objtype="site" objname="ball"/>
  </sensor>

  <keyframe>
    <key name="upright" qpos="1.5707963267948966 0 0"/>
  </keyframe>
</mujoco>
