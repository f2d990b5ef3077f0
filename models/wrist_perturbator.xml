<!--
  Wrist ramp-and-hold perturbation set-up of Vardy, de Vlugt & van der Helm ([V], seed 000,
  Fig. 2): a rotational perturbator (stiff position servo) drives a handle, the hand is coupled to
  the handle by a spring-damper (hand-handle interaction), and a lumped wrist-flexor
  muscle-tendon complex acts on the wrist.

  Conventions (docs/coupling.md):
    * All rotations are about -y (x-z plane); positive angle = wrist flexion. The flexor shortens
      with flexion (coef -r); the ramp-and-hold extension that stretches it is a negative ramp.
    * Perturbator ([V] II.B, units garbled - gap, seed-notes): rotational inertia 0.0015 kg m^2,
      servo stiffness 2570 N m/rad and damping 0.14 N m s/rad (we read the printed "stiffness
      0.14 N/m, damping 2570 Ns/m" as swapped: a 0.14 N m/rad servo could not track a ramp against
      a 2 N m load; 2570 N m/rad with 0.0015 kg m^2 is a 208 Hz servo). The servo reference is the
      actuator's own integrator state: ctrl = reference velocity (rad/s), so a ramp-and-hold is
      ctrl = ramp speed for 0.15 rad / speed, then 0.
    * Hand-handle interaction ([V]: m_hand, k_hand, b_hand are estimated, values not printed -
      gap): hand inertia 0.003 kg m^2, k_hand 250 N m/rad, b_hand 1.0 N m s/rad. These are
      starting values for the fit, not results; see docs/coupling.md.
    * Lumped wrist flexor: moment arm 0.015 m (gap; see wrist_perturbator.muscles.toml).
    * ctrl of the muscle motor (gear -1) is the muscle tension in N.
-->
<mujoco model="wrist_perturbator">
  <compiler angle="radian" autolimits="true" inertiafromgeom="false"/>
  <option timestep="0.0001" integrator="RK4" gravity="0 0 0"/>
  <size memory="1M"/>
  <visual>
    <global offwidth="640" offheight="480"/>
  </visual>
  <default>
    <geom contype="0" conaffinity="0" rgba="0.8 0.6 0.5 1"/>
  </default>

  <worldbody>
    <light name="key_light" pos="0 -1 1" dir="0 1 -1" directional="true"/>
    <camera name="side" pos="0.05 -0.6 0.05" xyaxes="1 0 0 0 0 1"/>
    <camera name="oblique" pos="0.45 -0.45 0.3" xyaxes="0.71 0.71 0 -0.3 0.3 0.9"/>
    <geom name="forearm_geom" type="capsule" fromto="-0.25 0 0 -0.02 0 0" size="0.03"/>
    <!-- the hand rotates about the wrist -->
    <body name="hand" pos="0 0 0">
      <joint name="wrist" type="hinge" axis="0 -1 0"/>
      <inertial pos="0.07 0 0" mass="0.4" diaginertia="0.0001 0.003 0.003"/>
      <geom name="hand_geom" type="box" pos="0.07 0 0" size="0.07 0.04 0.012"/>
      <site name="hand_tip" pos="0.14 0 0" size="0.008"/>
    </body>
    <!-- the handle, on the perturbator's shaft, coaxial with the wrist -->
    <body name="handle" pos="0 -0.09 0">
      <joint name="handle" type="hinge" axis="0 -1 0"/>
      <inertial pos="0 0 0" mass="0.2" diaginertia="0.0015 0.0015 0.0015"/>
      <geom name="handle_geom" type="box" pos="0.07 0 0" size="0.07 0.01 0.02" rgba="0.3 0.3 0.35 1"/>
      <site name="handle_torque_site" pos="0 0 0" size="0.008"/>
    </body>
  </worldbody>

  <tendon>
    <!-- lumped wrist flexor, moment arm 0.015 m -->
    <fixed name="wrist_flexor"><joint joint="wrist" coef="-0.015"/></fixed>
    <!-- hand-handle interaction: a torsional spring-damper on (wrist - handle) -->
    <fixed name="hand_handle" stiffness="250" damping="1.0" springlength="0 0">
      <joint joint="wrist" coef="1"/>
      <joint joint="handle" coef="-1"/>
    </fixed>
  </tendon>

  <actuator>
    <motor name="wrist_flexor" tendon="wrist_flexor" gear="-1"/>
    <!-- stiff position servo on an integrated velocity reference: force = kp (act - q) - kv qdot -->
    <general name="perturbator" joint="handle" dyntype="integrator" gaintype="fixed" gainprm="2570"
             biastype="affine" biasprm="0 -2570 -0.14"/>
  </actuator>

  <sensor>
    <!-- torque the perturbator shaft transmits to the handle, about the rotation axis (site y) -->
    <torque name="handle_torque" site="handle_torque_site"/>
    <jointpos name="handle_angle" joint="handle"/>
    <jointpos name="wrist_angle" joint="wrist"/>
    <jointvel name="wrist_velocity" joint="wrist"/>
    <actuatorfrc name="perturbator_torque" actuator="perturbator"/>
    <tendonpos name="wrist_flexor_length" tendon="wrist_flexor"/>
  </sensor>

  <keyframe>
    <key name="neutral" qpos="0 0" act="0"/>
  </keyframe>
</mujoco>
