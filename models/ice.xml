<!--
  ICE quarter car: Holden Barina Spark, kerb weight 960 kg, about 240 kg per wheel.
  Numbers from Table 2 of Kulkarni, Ranjha, Kapoor (2017), Proc IMechE D,
  doi:10.1177/0954407017727165 (see shared paper notes); they must equal
  linear_ref.ICE (tests/test_models.py checks it). Open with
    python -m mujoco.viewer --mjcf=models/ice.xml
-->
<mujoco model="quarter_car_ice">
  <default>
    <!-- Masses [kg]. -->
    <default class="seat_mass"><geom mass="90"/></default>           <!-- Mds, Table 2 -->
    <default class="body_mass"><geom mass="110"/></default>          <!-- Ms, Table 2 -->
    <!-- Mu = 40 kg (Table 2) = wheel body 39.9 kg + tread 0.1 kg. -->
    <default class="wheel_mass"><geom size="0.174 0.11" pos="0 0 0.29" mass="39.9"/></default>
    <!-- Wheel radius 0.29 m: an ASSUMPTION, the paper gives none (155/70 R14, about 0.29 m loaded). -->
    <default class="tread"><geom size="0.29" pos="0 0 0.29" mass="0.1"/></default>
    <default class="tyre_visual"><geom size="0.29 0.1" pos="0 0 0.29" contype="0" conaffinity="0" group="1" mass="0"/></default>
    <default class="wheel_hub"><site size="0.012" group="3" pos="0 -0.3 0.29"/></default>

    <!-- Springs [N/m] and dampers [N s/m]. springlength = geometric length + static
         preload / stiffness, so that all joints at 0 is the static equilibrium. -->
    <!-- Kds 176,280 N/m, Cds 8372 N s/m (Table 2); rest length
         0.15 + 90 * 9.81 / 176280 = 0.155008509 m. -->
    <default class="seat_spring"><tendon stiffness="176280" damping="8372" springlength="0.155008509"/></default>
    <!-- Ks 44070 N/m (Table 2; eqs 1-3 give 44,074), Cs 2969 N s/m (Table 2; eq 4 as
         printed would give sqrt(Ks Ms / 2), a misprint); rest length
         (0.65 - 0.29) + (200) * 9.81 / 44070 = 0.404520082 m. -->
    <default class="suspension"><tendon stiffness="44070" damping="2969" springlength="0.404520082"/></default>
    <!-- Kt 125,000 N/m (Table 2), no tyre damping in the paper; rest length
         0.29 + 39.9+90+110 kg * 9.81 / 125000 = 0.308827352 m (the tread's own weight rests on the road). -->
    <default class="tyre"><tendon stiffness="125000" damping="0" springlength="0.308827352"/></default>
  </default>

  <include file="quarter_car.xml"/>

  <!-- Static equilibrium on the flat road at the default 1 ms step: every slide joint sunk by
       the tyre contact's static penetration, 31.4 um (computed by
       qc_mujoco.model.static_equilibrium; tests/test_models.py checks it). qpos: carriage_x,
       seat_z, body_z, wheel_z, tread_z. -->
  <keyframe>
    <key name="home" qpos="0 -3.13920058e-05 -3.13920058e-05 -3.13920058e-05 -3.13920058e-05"/>
  </keyframe>
</mujoco>
