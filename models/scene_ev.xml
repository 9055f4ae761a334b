<!--
  The EV quarter car (ev.xml) on a road with the testbed's default pothole, for the viewer:
    python -m mujoco.viewer --mjcf=models/scene_ev.xml
  Runs do not use this file: qc_mujoco.model.build compiles ev.xml and adds the scenario's
  road (qc_mujoco.model.DEFAULT_ROAD is this one; tests/test_models.py checks they agree).
-->
<mujoco model="quarter_car_ev scene">
  <include file="ev.xml"/>

  <!-- The free camera looks at the car and the pothole, not at the whole 12.6 m road. -->
  <statistic center="-0.3 0 0.4" extent="2.2"/>

  <visual>
    <global azimuth="120" elevation="-15" offwidth="1280" offheight="720"/>
    <headlight ambient="0.4 0.4 0.4" diffuse="0.6 0.6 0.6"/>
  </visual>

  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.55 0.70 0.90" rgb2="0.10 0.12 0.15"
             width="512" height="3072"/>
    <texture name="grid" type="2d" builtin="checker" width="256" height="256"
             rgb1="0.30 0.30 0.32" rgb2="0.26 0.26 0.28"/>
    <material name="asphalt" texture="grid" texrepeat="4 4" texuniform="true"/>
  </asset>

  <default>
    <!-- The road collides only with the tread (contype 0, conaffinity 1). -->
    <default class="road">
      <geom type="box" contype="0" conaffinity="1" material="asphalt"/>
    </default>
  </default>

  <worldbody>
    <light name="sun" pos="0 -3 4" dir="0 0.6 -0.8" directional="true"/>
    <camera name="side" pos="-0.3 -3.2 0.7" xyaxes="1 0 0 0 0.2 1" mode="trackcom"/>

    <!-- The default pothole (terrain.pothole(): depth 0.1 m, opening 0.6 m, sharp edges)
         with its leading edge at x = 0, in road from x = -6 m to 6.6 m, 2 m wide
         (qc_mujoco.model.TERRAIN_WIDTH), boxes 0.5 m thick (TERRAIN_THICKNESS) whose top
         faces are the road surface. -->
    <geom name="terrain_0" class="road" size="3 1 0.25" pos="-3 0 -0.25"/>
    <geom name="terrain_1" class="road" size="0.3 1 0.25" pos="0.3 0 -0.35"/>
    <geom name="terrain_2" class="road" size="3 1 0.25" pos="3.6 0 -0.25"/>
  </worldbody>

  <!-- Static equilibrium on this road at the default 1 ms step: every slide joint sunk by the
       tread contact's static penetration, 39.2 um (computed by
       qc_mujoco.model.static_equilibrium; tests/test_models.py checks it and that the car
       stands within 1e-6 m for 1 s). qpos: carriage_x, seat_z, body_z, wheel_z, tread_z. -->
  <keyframe>
    <key name="home" qpos="0 -3.92400044e-05 -3.92400044e-05 -3.92400044e-05 -3.92400044e-05"/>
  </keyframe>
</mujoco>
