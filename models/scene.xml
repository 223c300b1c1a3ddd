<!--
  Scene for pd_viscoelastic.xml: floor, the skid-floor contact pair, light, cameras. The
  contact settings here are the ones pd_mujoco.build_model() uses by default
  (ContactSettings(); models/README.md gives the measurements behind them): RK4 at 0.5 ms,
  elliptic cone, impratio 1e4, the exact constraint diagonal, and on the pair a critically
  damped spring (solref 1 ms, dampratio 1) at a constant impedance of 0.001, whose frictional
  rows have their own damping, 2000 1/s (solreffriction "0 -2": -b dmax). The other presets
  (ContactSettings.preset) rewrite these through MjSpec.
-->
<mujoco model="pd_viscoelastic scene">
  <include file="pd_viscoelastic.xml"/>

  <!-- ContactSettings (pd_mujoco/model.py) owns timestep, integrator, cone, impratio,
       noslip_iterations and the pair's solref / solimp / solreffriction: build_model writes
       them. The values here repeat ContactSettings(), so that this file alone (MuJoCo's viewer,
       pd_mujoco.model_path()) is the default model; tests/test_model.py checks that they
       agree. solver, iterations and the tolerances are set here only. -->
  <option timestep="0.0005" gravity="0 0 -9.81" integrator="RK4" cone="elliptic"
          impratio="10000" solver="Newton" iterations="50" tolerance="1e-12"
          noslip_iterations="0" noslip_tolerance="1e-12">
    <flag diagexact="enable"/>
  </option>

  <contact>
    <!-- The base-floor contact. friction: mu in both tangent directions (the paper's 0.01).
         solref/solimp: the normal row; solreffriction: the frictional rows' own damping
         (direct form, "0 -b dmax" with b = ContactSettings.friction_damping; "0 0" would
         give them the normal row's solref). -->
    <pair name="skid_floor" geom1="skid" geom2="floor" condim="3" friction="0.01 0.01 0 0 0"
          solref="0.001 1" solimp="0.001 0.001 0.001 0.5 2" solreffriction="0 -2"/>
  </contact>

  <visual>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.6 0.6 0.6" specular="0.1 0.1 0.1"/>
    <global offwidth="1920" offheight="1080" azimuth="90" elevation="-10"/>
    <quality shadowsize="4096"/>
  </visual>

  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.85 0.85 0.85" rgb2="0.7 0.7 0.7"
             width="512" height="512" mark="edge" markrgb="0.4 0.4 0.4"/>
    <material name="floor" texture="grid" texrepeat="1 1" texuniform="true" reflectance="0"/>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.95 0.97 1" rgb2="0.75 0.8 0.9"
             width="256" height="256"/>
  </asset>

  <worldbody>
    <light name="sun" pos="0 -2 3" dir="0 0.6 -0.8" directional="true" castshadow="true"/>
    <!-- The skid touches the floor only through the skid_floor pair below, whose
         friction is the contact's (the floor's own friction 0 enters nothing). -->
    <geom name="floor" type="plane" size="0 0 0.05" material="floor" friction="0 0 0"
          contype="1" conaffinity="1" condim="3"/>
    <!-- Side view from -y, fixed, framing about 1 m of travel. -->
    <camera name="side" pos="0.3 -1.6 0.25" xyaxes="1 0 0 0 0.15 1" fovy="35"/>
  </worldbody>
</mujoco>
