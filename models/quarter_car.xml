<!--
  Quarter-car structure shared by ice.xml and ev.xml (included by both).

  Every number that depends on the vehicle (masses, stiffnesses, dampings, rest lengths,
  wheel radius) comes from a default class that the including file defines; this file
  holds only the layout. qc_mujoco.model.apply_params rewrites those same values for any
  QuarterCarParams, so the XML and the linear reference take their numbers from one place.

  Layout, z up, road surface at z = 0, all bodies at static equilibrium when every joint
  is at 0 (the rest lengths include the static preload):
    carriage  slides along x at the scenario speed (very heavy, plus a velocity servo)
      seat    slide z   seat cushion  tendon seat_spring  (k_seat, c_seat)  to the body
      body    slide z   suspension    tendon suspension   (k_susp, c_susp)  to the wheel
      wheel   slide z   tyre          tendon tyre         (k_tyre, c_tyre)  to the tread
      tread   slide z   a light sphere of the wheel radius that touches the terrain; its
                        contact pushes but cannot pull, so the wheel can leave the road.
                        Its mass is part of m_wheel (the wheel body carries the rest).
  Tendon geometry: all spring sites on the line x = 0, y = -0.3 (in front of the bodies, so
  the springs show in the viewer), so every tendon is exactly vertical:
    tyre         wheel_hub (z = R)      to tread_patch (z = 0)     length R
    suspension   wheel_hub (z = R)      to body_bottom (z = 0.65)  length 0.65 - R
    seat_spring  body_top  (z = 0.85)   to seat_bottom (z = 1.0)   length 0.15
-->
<mujoco>
  <compiler angle="degree" inertiafromgeom="true"/>

  <!-- Defaults for the engine; qc_mujoco.engine sets integrator and timestep per run. -->
  <option timestep="0.001" integrator="RK4" gravity="0 0 -9.81">
    <!-- A diverging run must raise, not silently jump back to the initial state. -->
    <flag autoreset="disable"/>
  </option>

  <visual>
    <global azimuth="120" elevation="-15" offwidth="1280" offheight="720"/>
    <headlight ambient="0.4 0.4 0.4" diffuse="0.6 0.6 0.6"/>
  </visual>

  <default>
    <!-- Visual geoms: no collisions, no mass (masses sit on the *_mass geoms). -->
    <default class="visual">
      <geom contype="0" conaffinity="0" group="1" mass="0"/>
    </default>
    <!-- Terrain: collides only with the tread (contype 0, conaffinity 1). -->
    <default class="terrain">
      <geom type="box" contype="0" conaffinity="1" group="0" material="asphalt"/>
    </default>
    <default class="spring_site">
      <site size="0.012" group="3" rgba="1 1 1 1"/>
    </default>
  </default>

  <asset>
    <texture name="grid" type="2d" builtin="checker" width="256" height="256"
             rgb1="0.30 0.30 0.32" rgb2="0.26 0.26 0.28"/>
    <material name="asphalt" texture="grid" texrepeat="4 4" texuniform="true"/>
    <material name="seat" rgba="0.20 0.45 0.80 1"/>
    <material name="body" rgba="0.80 0.30 0.25 1"/>
    <material name="wheel" rgba="0.15 0.15 0.15 1"/>
    <material name="hub" rgba="0.70 0.70 0.72 1"/>
    <material name="carriage" rgba="0.55 0.55 0.55 0.35"/>
  </asset>

  <worldbody>
    <light name="sun" pos="0 -3 4" dir="0 0.6 -0.8" directional="true"/>
    <camera name="side" pos="-0.3 -3.2 0.7" xyaxes="1 0 0 0 0.2 1" mode="trackcom"/>

    <!-- Terrain: the default pothole (depth 0.1 m, length 0.6 m, sharp edges) starting at
         x = 0. qc_mujoco.model replaces these geoms with the scenario's terrain. -->
    <geom name="terrain_0" class="terrain" size="3 1 0.25" pos="-3 0 -0.25"/>
    <geom name="terrain_1" class="terrain" size="0.3 1 0.25" pos="0.3 0 -0.35"/>
    <geom name="terrain_2" class="terrain" size="3 1 0.25" pos="3.6 0 -0.25"/>

    <!-- The car starts with the tread 1 m before the pothole's leading edge. -->
    <body name="carriage" pos="-1 0 0">
      <joint name="carriage_x" type="slide" axis="1 0 0"/>
      <!-- 1e6 kg: contact impulses at the pothole edges change the forward speed by well
           under 0.1%; the servo "drive" restores it. Its motion is orthogonal to the
           slide joints below, so it adds nothing to their dynamics. -->
      <inertial pos="0 0 0.6" mass="1e6" diaginertia="1 1 1"/>
      <geom name="carriage_rail" class="visual" type="box" size="0.02 0.3 0.6" pos="-0.45 0 0.6" material="carriage"/>

      <body name="seat">
        <joint name="seat_z" type="slide" axis="0 0 1"/>
        <geom name="seat_mass" class="seat_mass" type="box" size="0.18 0.18 0.05" pos="0 0 1.05"
              contype="0" conaffinity="0" material="seat"/>
        <site name="seat_bottom" class="spring_site" pos="0 -0.3 1.0"/>
        <site name="seat_imu" class="spring_site" pos="0 0 1.05"/>
      </body>

      <body name="body">
        <joint name="body_z" type="slide" axis="0 0 1"/>
        <geom name="body_mass" class="body_mass" type="box" size="0.35 0.28 0.10" pos="0 0 0.75"
              contype="0" conaffinity="0" material="body"/>
        <site name="body_top" class="spring_site" pos="0 -0.3 0.85"/>
        <site name="body_bottom" class="spring_site" pos="0 -0.3 0.65"/>
        <site name="body_imu" class="spring_site" pos="0 0 0.75"/>
      </body>

      <body name="wheel">
        <joint name="wheel_z" type="slide" axis="0 0 1"/>
        <geom name="wheel_mass" class="wheel_mass" type="cylinder" euler="90 0 0"
              contype="0" conaffinity="0" material="hub"/>
        <site name="wheel_hub" class="wheel_hub"/>
      </body>

      <body name="tread">
        <joint name="tread_z" type="slide" axis="0 0 1"/>
        <!-- Contact: frictionless (condim 1; the tread slides, it need not roll), and stiff
             enough to add no spring of its own: time constant two timesteps (the least
             that refsafe allows; qc_mujoco.model sets it per run), impedance 0.999. The
             static penetration is then about 30 um under a 2.4-2.9 kN load, 0.17% of the
             17-24 mm tyre deflection. MuJoCo's maximum impedance, 0.9999, would cut that
             tenfold, but its contact force then vanishes for a step whenever the surface
             falls away at a few mm/s (at every corner of a polyline road): spurious
             lift-offs. priority 1 makes these values win over the terrain's. -->
        <geom name="tread" class="tread" type="sphere" group="3" contype="1" conaffinity="0"
              condim="1" priority="1" solref="0.002 1" solimp="0.999 0.999 0.001"
              rgba="0.3 1 0.4 0.3"/>
        <geom name="tyre_visual" class="tyre_visual" type="cylinder" euler="90 0 0" material="wheel"/>
        <site name="tread_patch" class="spring_site" pos="0 -0.3 0"/>
      </body>
    </body>
  </worldbody>

  <tendon>
    <spatial name="seat_spring" class="seat_spring" width="0.015" rgba="0.3 0.7 1 1">
      <site site="body_top"/>
      <site site="seat_bottom"/>
    </spatial>
    <spatial name="suspension" class="suspension" width="0.02" rgba="1 0.8 0.2 1">
      <site site="wheel_hub"/>
      <site site="body_bottom"/>
    </spatial>
    <spatial name="tyre" class="tyre" width="0.015" rgba="0.3 1 0.4 1">
      <site site="tread_patch"/>
      <site site="wheel_hub"/>
    </spatial>
  </tendon>

  <actuator>
    <!-- Forward-speed servo on the carriage: force = kv (ctrl - v). With the 1e6 kg carriage
         its time constant is 1e6 / 2e7 = 0.05 s; kv dt / m = 0.02 at dt = 1 ms keeps the
         explicit integrators stable. ctrl is the scenario speed [m/s]. -->
    <velocity name="drive" joint="carriage_x" kv="2e7"/>
  </actuator>

  <sensor>
    <!-- Accelerations in the world frame; MuJoCo's frame accelerations include the
         gravity offset (+9.81 at rest), which qc_mujoco.engine removes. -->
    <framelinacc name="seat_acc" objtype="site" objname="seat_imu"/>
    <framelinacc name="body_acc" objtype="site" objname="body_imu"/>
    <framelinacc name="wheel_acc" objtype="site" objname="wheel_hub"/>
    <!-- Net force of all tread-terrain contacts, world frame. -->
    <contact name="tyre_contact" geom1="tread" data="found force" reduce="netforce"/>
  </sensor>
</mujoco>
