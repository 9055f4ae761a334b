<!--
  ICE quarter car: Holden Barina Spark, kerb weight 960 kg, about 240 kg per wheel.

  Source: Table 2 of Kulkarni, Ranjha, Kapoor (2017), "A quarter-car suspension model for
  dynamic evaluations of an in-wheel electric vehicle", Proc IMechE Part D,
  doi:10.1177/0954407017727165. These numbers equal linear_ref.ICE (tests/test_models.py
  reads them back); models/README.md lists them with their sources. This file holds the car
  alone and compiles alone; scene_ice.xml puts it on a road:
    python -m mujoco.viewer --mjcf=models/scene_ice.xml

  Layout, z up, road surface at z = 0, every joint at 0 is the static equilibrium (the rest
  lengths include the static preload):
    carriage  slides along x at the scenario speed (1e6 kg, held by the velocity servo "drive")
      seat    slide z   seat cushion  tendon seat_spring  (Kds, Cds)  to the body
      body    slide z   suspension    tendon suspension   (Ks, Cs)    to the wheel
      wheel   slide z   tyre          tendon tyre         (Kt)        to the tread
      tread   slide z   a light sphere of the wheel radius that touches the road: its contact
                        pushes but cannot pull, so the wheel can leave the road. Its mass
                        is part of Mu (the wheel body carries the rest).
  All spring sites lie on the line x = 0, y = -0.3 (in front of the bodies, so the springs
  show in the viewer): every tendon is exactly vertical, of geometric length
    seat_spring  body_top (z = 0.85) to seat_bottom (z = 1.0)      0.15 m
    suspension   wheel_hub (z = R)   to body_bottom (z = 0.65)     0.65 - R
    tyre         tread_patch (z = 0) to wheel_hub (z = R)          R
  and rest length = geometric length + static load / stiffness.

  qc_mujoco.model.apply_params writes any QuarterCarParams into this same structure (the
  one place where parameters become MuJoCo numbers); ev.xml has the same structure.
-->
<mujoco model="quarter_car_ice">
  <compiler angle="degree" inertiafromgeom="true"/>

  <!-- Defaults for the engine; qc_mujoco.model.set_integrator sets integrator and timestep per run. -->
  <option timestep="0.001" integrator="RK4" gravity="0 0 -9.81">
    <!-- A diverging run must raise, not silently jump back to the initial state. -->
    <flag autoreset="disable"/>
  </option>

  <default>
    <default class="quarter_car">
      <!-- Every body below the carriage slides vertically; nothing collides but the tread. -->
      <joint type="slide" axis="0 0 1"/>
      <geom contype="0" conaffinity="0"/>
      <site size="0.012" group="3"/>

      <!-- Drawing only: no collision, no mass. -->
      <default class="visual">
        <geom group="1" mass="0"/>
      </default>
      <!-- Where springs attach (and the accelerometers sit). -->
      <default class="spring_site">
        <site rgba="1 1 1 1"/>
      </default>

      <!-- Masses [kg]: each body's mass is that of one geom of its class. -->
      <default class="seat">
        <geom mass="90"/>  <!-- Mds, driver + seat, Table 2 -->
      </default>
      <default class="sprung">
        <geom mass="110"/>  <!-- Ms, the body's share above this wheel, Table 2 -->
      </default>

      <!-- The wheel. Its loaded radius R = 0.29 m is an ASSUMPTION: the paper gives none
           (155/70 R14 tyres are about 0.29 m loaded). Everything that depends on R is in
           this class: the wheel centre at height R (geoms and hub site) and the tyre's
           size (radius R, half width 0.1 m; the tread sphere reads only the radius). MJCF
           has no variables: these three attributes each state R (the hub size and the
           rest lengths below are worked out from it). -->
      <default class="wheel">
        <geom pos="0 0 0.29" size="0.29 0.1"/>
        <site pos="0 -0.3 0.29"/>
        <!-- Mu = 40 kg (Table 2) = this 39.9 kg hub + the 0.1 kg tread
             (qc_mujoco.mjcf_params.TREAD_MASS). The hub is drawn inside the tyre, radius 0.6 R =
             0.174 m; its size sets only rotational inertia, which the slide joints never use. -->
        <default class="unsprung">
          <geom type="cylinder" size="0.174 0.11" euler="90 0 0" mass="39.9" material="hub"/>
        </default>
        <!-- The tyre's contact patch: the only geom that collides (with the road, contype 1
             against the road's conaffinity 1). Frictionless (condim 1: the tread slides, it
             need not roll), and stiff enough to add no spring of its own: time constant two
             timesteps, 0.002 s at the default 1 ms (the least that refsafe allows;
             qc_mujoco.model.set_integrator sets it per run), impedance 0.999. The static
             penetration is then about 30 um under a 2.4-2.9 kN load, 0.17% of the 17-24 mm
             tyre deflection. MuJoCo's maximum impedance, 0.9999, would cut that tenfold,
             but its contact force then vanishes for a step whenever the surface falls away
             at a few mm/s (at every corner of a polyline road): spurious lift-offs.
             priority 1 makes these values win over the road's. -->
        <default class="tread">
          <geom type="sphere" mass="0.1" group="3" contype="1" condim="1" priority="1"
                solref="0.002 1" solimp="0.999 0.999 0.001" rgba="0.3 1 0.4 0.3"/>
        </default>
        <default class="tyre_visual">
          <geom type="cylinder" euler="90 0 0" group="1" mass="0" material="wheel"/>
        </default>
      </default>

      <!-- Springs [N/m] and dampers [N s/m]: springlength = geometric length + static load /
           stiffness, so that every joint at 0 is the static equilibrium under gravity 9.81. -->
      <!-- Kds 176,280 N/m, Cds 8372 N s/m (Table 2); rest length
           0.15 + 90 x 9.81 / 176280 = 0.155008509 m. -->
      <default class="seat_cushion">
        <tendon stiffness="176280" damping="8372" springlength="0.155008509" width="0.015" rgba="0.3 0.7 1 1"/>
      </default>
      <!-- Ks 44,070 N/m (Table 2; eqs 1-3 give 44,074), Cs 2969 N s/m (Table 2; eq 4 as
           printed would give sqrt(Ks Ms / 2), a misprint); rest length
           (0.65 - 0.29) + (90 + 110) x 9.81 / 44070 = 0.404520082 m. -->
      <default class="suspension">
        <tendon stiffness="44070" damping="2969" springlength="0.404520082" width="0.02" rgba="1 0.8 0.2 1"/>
      </default>
      <!-- Kt 125,000 N/m (Table 2), no tyre damping in the paper; rest length
           0.29 + (90 + 110 + 39.9) x 9.81 / 125000 = 0.308827352 m (the tread's own 0.1 kg
           rests on the road, not on the tyre spring). -->
      <default class="tyre">
        <tendon stiffness="125000" damping="0" springlength="0.308827352" width="0.015" rgba="0.3 1 0.4 1"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="seat" rgba="0.20 0.45 0.80 1"/>
    <material name="body" rgba="0.80 0.30 0.25 1"/>
    <material name="wheel" rgba="0.15 0.15 0.15 1"/>
    <material name="hub" rgba="0.70 0.70 0.72 1"/>
    <material name="carriage" rgba="0.55 0.55 0.55 0.35"/>
  </asset>

  <worldbody>
    <!-- The car starts with the tread 1 m before the scene's pothole (qc_mujoco.model.CARRIAGE_START). -->
    <body name="carriage" pos="-1 0 0" childclass="quarter_car">
      <joint name="carriage_x" axis="1 0 0"/>
      <!-- 1e6 kg: contact impulses at the pothole edges change the forward speed by well
           under 0.1%; the servo "drive" restores it. Its motion is orthogonal to the
           slide joints below, so it adds nothing to their dynamics. -->
      <inertial pos="0 0 0.6" mass="1e6" diaginertia="1 1 1"/>
      <geom name="carriage_rail" class="visual" type="box" size="0.02 0.3 0.6" pos="-0.45 0 0.6" material="carriage"/>

      <body name="seat">
        <joint name="seat_z"/>
        <geom name="seat_mass" class="seat" type="box" size="0.18 0.18 0.05" pos="0 0 1.05" material="seat"/>
        <site name="seat_bottom" class="spring_site" pos="0 -0.3 1.0"/>
        <site name="seat_imu" class="spring_site" pos="0 0 1.05"/>
      </body>

      <body name="body">
        <joint name="body_z"/>
        <geom name="body_mass" class="sprung" type="box" size="0.35 0.28 0.10" pos="0 0 0.75" material="body"/>
        <site name="body_top" class="spring_site" pos="0 -0.3 0.85"/>
        <site name="body_bottom" class="spring_site" pos="0 -0.3 0.65"/>
        <site name="body_imu" class="spring_site" pos="0 0 0.75"/>
      </body>

      <body name="wheel">
        <joint name="wheel_z"/>
        <geom name="wheel_mass" class="unsprung"/>
        <site name="wheel_hub" class="wheel"/>
      </body>

      <body name="tread">
        <joint name="tread_z"/>
        <geom name="tread" class="tread"/>
        <geom name="tyre_visual" class="tyre_visual"/>
        <site name="tread_patch" class="spring_site" pos="0 -0.3 0"/>
      </body>
    </body>
  </worldbody>

  <tendon>
    <spatial name="seat_spring" class="seat_cushion">
      <site site="body_top"/>
      <site site="seat_bottom"/>
    </spatial>
    <spatial name="suspension" class="suspension">
      <site site="wheel_hub"/>
      <site site="body_bottom"/>
    </spatial>
    <spatial name="tyre" class="tyre">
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
    <!-- Net force of all tread-road contacts, world frame. -->
    <contact name="tyre_contact" geom1="tread" data="found force" reduce="netforce"/>
  </sensor>
</mujoco>
