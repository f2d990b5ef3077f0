<!--
  Experiment 3 (Gruendemann thesis [T] section 2.5, Fig. 2.5): the arm of Experiment 2b moving in
  the horizontal (transversal) plane, no gravity ([T] 2.5: "the gravity force field is negated"),
  no ball, a hand site at the end of the lower arm.

  Sources: [T] tables A.1, A.2; [S] Stroeve 1998 via [T].
  Conventions (docs/coupling.md):
    * The arm moves in the x-y plane (hinge axes +z). qpos(shoulder) = alpha1, the upper arm's
      angle from +x (x = to the right, y = forward); qpos(elbow) = alpha2 - alpha1 (relative).
    * Start pose (gap, [T] gives the Flash & Hogan start point only by reference): shoulder pi/4,
      elbow pi/2, which puts the hand 0.4525 m straight in front of the shoulder. It is qpos0
      (each hinge's ref); scenarios choose their own start through keyframes or qpos.
    * Muscles, damping and passive joint torque exactly as in arm_2dof_ball.xml.
-->
<mujoco model="arm_2dof_reach">
  <compiler angle="radian" autolimits="true" inertiafromgeom="false"/>
  <option timestep="0.00025" integrator="RK4" gravity="0 0 0"/>
  <size memory="1M"/>
  <visual>
    <global offwidth="640" offheight="480"/>
  </visual>
  <default>
    <geom contype="0" conaffinity="0" rgba="0.8 0.6 0.5 1"/>
  </default>

  <worldbody>
    <light name="key_light" pos="0 0 2" dir="0 0 -1" directional="true"/>
    <camera name="top" pos="0 0.25 1.6" xyaxes="1 0 0 0 1 0"/>
    <camera name="oblique" pos="0 -0.9 1.0" xyaxes="1 0 0 0 0.74 0.67"/>
    <geom name="table" type="plane" pos="0 0.25 -0.05" size="0.8 0.8 0.01" rgba="0.9 0.9 0.9 1"/>
    <site name="shoulder_anchor" pos="0 0 0" size="0.015" rgba="0.3 0.3 0.3 1"/>
    <!-- upper arm drawn at alpha1 = pi/4 -->
    <body name="upper_arm" pos="0 0 0" euler="0 0 0.7853981633974483">
      <joint name="shoulder" type="hinge" axis="0 0 1" ref="0.7853981633974483"
             range="0 3.141592653589793" limited="false" damping="0.3"/>
      <inertial pos="0.16 0 0" mass="1.8" diaginertia="0.0001 0.015 0.015"/>
      <geom name="upper_arm_geom" type="capsule" fromto="0 0 0 0.32 0 0" size="0.02"/>
      <!-- lower arm drawn at elbow = pi/2 -->
      <body name="lower_arm" pos="0.32 0 0" euler="0 0 1.5707963267948966">
        <joint name="elbow" type="hinge" axis="0 0 1" ref="1.5707963267948966"
               range="-0.3141592653589793 2.827433388230814" limited="false" damping="0.2"/>
        <inertial pos="0.16 0 0" mass="0.4" diaginertia="0.0001 0.013 0.013"/>
        <geom name="lower_arm_geom" type="capsule" fromto="0 0 0 0.32 0 0" size="0.018"/>
        <site name="hand" pos="0.32 0 0" size="0.015" rgba="0.2 0.4 0.8 1"/>
      </body>
    </body>
  </worldbody>

  <tendon>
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
    <motor name="shoulder_passive" joint="shoulder" gear="1"/>
    <motor name="elbow_passive" joint="elbow" gear="1"/>
  </actuator>

  <sensor>
    <jointpos name="shoulder_angle" joint="shoulder"/>
    <jointpos name="elbow_angle" joint="elbow"/>
    <framepos name="hand_position" objtype="site" objname="hand"/>
  </sensor>

  <keyframe>
    <key name="start" qpos="0.7853981633974483 1.5707963267948966"/>
  </keyframe>
</mujoco>
