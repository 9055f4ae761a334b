<!--
  EV quarter car: the same car with an in-wheel switched-reluctance motor; the unsprung mass doubles.
  Numbers from Table 2 of Kulkarni, Ranjha, Kapoor (2017), Proc IMechE D,
  doi:10.1177/0954407017727165 (see shared paper notes); they must equal
  linear_ref.EV (tests/test_models.py checks it). Open with
    python -m mujoco.viewer --mjcf=models/ev.xml
-->
<mujoco model="quarter_car_ev">
  <default>
    <!-- Masses [kg]. -->
    <default class="seat_mass"><geom mass="90"/></default>           <!-- Mds, Table 2 -->
    <default class="body_mass"><geom mass="130"/></default>          <!-- Ms, Table 2 -->
    <!-- Mu = 80 kg (Table 2: 40 kg motor + 25 kg 17-inch wheel and tyre + 15 kg brake) = wheel body 79.9 kg + tread 0.1 kg. -->
    <default class="wheel_mass"><geom size="0.186 0.11" pos="0 0 0.31" mass="79.9"/></default>
    <!-- Wheel radius 0.31 m: an ASSUMPTION, the paper gives none (17-inch wheel, size not given; about 0.31 m loaded). -->
    <default class="tread"><geom size="0.31" pos="0 0 0.31" mass="0.1"/></default>
    <default class="tyre_visual"><geom size="0.31 0.1" pos="0 0 0.31" contype="0" conaffinity="0" group="1" mass="0"/></default>
    <default class="wheel_hub"><site size="0.012" group="3" pos="0 -0.3 0.31"/></default>

    <!-- Springs [N/m] and dampers [N s/m]. springlength = geometric length + static
         preload / stiffness, so that all joints at 0 is the static equilibrium. -->
    <!-- Kds 176,280 N/m, Cds 8372 N s/m (Table 2); rest length
         0.15 + 90 * 9.81 / 176280 = 0.155008509 m. -->
    <default class="seat_spring"><tendon stiffness="176280" damping="8372" springlength="0.155008509"/></default>
    <!-- Ks 44071 N/m (Table 2; eqs 1-3 give 44,074), Cs 2969 N s/m (Table 2; eq 4 as
         printed would give sqrt(Ks Ms / 2), a misprint); rest length
         (0.65 - 0.31) + (220) * 9.81 / 44071 = 0.388970979 m. -->
    <default class="suspension"><tendon stiffness="44071" damping="2969" springlength="0.388970979"/></default>
    <!-- Kt 125,000 N/m (Table 2), no tyre damping in the paper; rest length
         0.31 + 79.9+90+130 kg * 9.81 / 125000 = 0.333536152 m (the tread's own weight rests on the road). -->
    <default class="tyre"><tendon stiffness="125000" damping="0" springlength="0.333536152"/></default>
  </default>

  <include file="quarter_car.xml"/>

  <!-- Static equilibrium on the flat road at the default 1 ms step: every slide joint sunk by
       the tyre contact's static penetration, 39.2 um (computed by
       qc_mujoco.model.static_equilibrium; tests/test_models.py checks it). qpos: carriage_x,
       seat_z, body_z, wheel_z, tread_z. -->
  <keyframe>
    <key name="home" qpos="0 -3.92400044e-05 -3.92400044e-05 -3.92400044e-05 -3.92400044e-05"/>
  </keyframe>
</mujoco>
