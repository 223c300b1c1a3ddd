<!--
  pd_viscoelastic: a pendulum-driven locomotion robot with a viscoelastic joint.

  Model of: "On Periodically Pendulum-Driven Systems for Underactuated Locomotion: a
  Viscoelastic Jointed Model" (CITATION.cff). The physics, one consistent reading of the
  paper: docs/model.md (the equations, the conventions, where we depart from the paper).

  Values (paper, Section V; docs/model.md "The paper's values"):
    M = 0.5 kg (base), m = 0.05 kg (ball), l = 0.3 m (rod), mu = 0.01,
    k = rho m g l = 0.26487 N m/rad, c = nu m l^2 omega_n = 0.015440 N m s/rad,
    with rho = 1.8, nu = 0.6, omega_n = sqrt(g / l).
  pd_mujoco.build_model() rewrites M, m, l, mu, k, c, g and the contact settings through
  MjSpec; the numbers below are the paper's, so this file also loads on its own.

  Conventions (docs/model.md): theta = 0 is upright; the ball sits at (x - l sin(theta), l cos(theta))
  relative to the pivot, i.e. the hinge axis is 0 -1 0. The viscoelastic joint is the hinge's
  own stiffness k and damping c (springref 0) plus two actuators that carry the motor side:
  k * theta_m (motor_angle) and c * theta_m' (motor_rate), so that the joint torque is
  -k (theta - theta_m) - c (theta' - theta_m'). MuJoCo actuators cannot differentiate a
  control, hence the rate has its own control.

  Geometry that the paper leaves open (base size, pivot height) is cosmetic: the base cannot
  pitch, so only masses, l, mu and g enter the dynamics.
-->
<mujoco model="pd_viscoelastic">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="pd">
      <geom contype="0" conaffinity="0" group="1"/>
      <default class="base_visual">
        <geom type="box" size="0.06 0.04 0.03" rgba="0.25 0.35 0.55 1"/>
      </default>
      <default class="skid">
        <!-- The base's one contact point. It touches the floor only through the explicit
             skid_floor pair of scene.xml (contype 0: no automatic contact), which carries the
             friction mu and the contact's solver parameters. -->
        <geom type="sphere" size="0.01" contype="0" conaffinity="0" group="3" condim="3"
              rgba="0.6 0.6 0.6 1"/>
      </default>
      <default class="rod">
        <geom type="capsule" size="0.004" rgba="0.75 0.75 0.75 1" mass="0"/>
      </default>
      <default class="ball">
        <geom type="sphere" size="0.025" rgba="0.85 0.3 0.2 1" mass="0"/>
      </default>
      <default class="slide">
        <joint type="slide" damping="0" armature="0" frictionloss="0"/>
      </default>
      <default class="hinge">
        <joint type="hinge" axis="0 -1 0" stiffness="0.26487" damping="0.015440" springref="0"
               armature="0" frictionloss="0"/>
      </default>
    </default>
  </default>

  <worldbody>
    <!-- Base: slides in x, free in z (so that the floor makes a real normal force), no pitch.
         Its origin is the base's bottom; the skid touches the floor at qpos z = 0. -->
    <body name="base" pos="0 0 0" childclass="pd">
      <joint name="base_x" class="slide" axis="1 0 0"/>
      <joint name="base_z" class="slide" axis="0 0 1"/>
      <inertial pos="0 0 0.03" mass="0.5" diaginertia="1e-4 1e-4 1e-4"/>
      <geom name="base_box" class="base_visual" pos="0 0 0.03"/>
      <geom name="skid" class="skid" pos="0 0 0.01"/>
      <!-- Holds the skid's contact point, for the floor_normal touch sensor. -->
      <site name="skid_zone" pos="0 0 0.01" size="0.015" group="4"/>
      <!-- Keeps a fixed offset from the base (the base never rotates). -->
      <camera name="track" mode="track" pos="0 -1.1 0.22" xyaxes="1 0 0 0 0.1 1" fovy="35"/>
      <site name="pivot" pos="0 0 0.06" size="0.006" rgba="0.1 0.1 0.1 1" group="1"/>
      <!-- Pendulum: massless rod, point ball of mass m at its tip (negligible inertia). -->
      <body name="pendulum" pos="0 0 0.06">
        <joint name="hinge" class="hinge"/>
        <inertial pos="0 0 0.3" mass="0.05" diaginertia="1e-9 1e-9 1e-9"/>
        <geom name="rod" class="rod" fromto="0 0 0 0 0 0.3"/>
        <geom name="ball" class="ball" pos="0 0 0.3"/>
        <site name="ball_center" pos="0 0 0.3" size="0.004" group="4"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <!-- u: motor torque acting directly on the pendulum, N m. Unlimited here; the bound on
         |u| (torque_limit_Nm) lives in this actuator's ctrlrange, written by
         pd_mujoco.engines.mujoco.model.build_model(torque_limit_Nm=L). -->
    <motor name="torque" joint="hinge" gear="1" ctrllimited="false"/>
    <!-- theta_m: motor-side angle of the viscoelastic joint, rad; force = k * theta_m. -->
    <general name="motor_angle" joint="hinge" gainprm="0.26487" ctrllimited="false"/>
    <!-- theta_m': motor-side angular rate, rad/s; force = c * theta_m'. -->
    <general name="motor_rate" joint="hinge" gainprm="0.015440" ctrllimited="false"/>
  </actuator>

  <sensor>
    <jointpos name="theta" joint="hinge"/>
    <jointvel name="theta_dot" joint="hinge"/>
    <jointpos name="x" joint="base_x"/>
    <jointvel name="x_dot" joint="base_x"/>
    <!-- The floor's normal force on the base, N (what the sweep engine reads from rollouts). -->
    <touch name="floor_normal" site="skid_zone"/>
  </sensor>

  <keyframe>
    <!-- theta(0) = -pi/3 (paper Eq. 9), at rest; base_z = 0 is the skid touching the floor
         (build_model() settles it onto the floor's contact equilibrium). -->
    <key name="initial" qpos="0 0 -1.0471975511965976"/>
  </keyframe>
</mujoco>
