"""Build the MuJoCo model of the robot (or its PDC baseline) from `Params`, and read it.

`build_model` loads `models/scene.xml` into a `mujoco.MjSpec`, writes the parameters into
the spec's elements (masses, rod length, joint spring and damper, actuator gains, friction,
gravity, contact and solver settings) and compiles it. `Robot` is the accessor layer: the
only place that knows which qpos/qvel/ctrl index is which.

Contact settings (the defaults of `build_model`) and why:
    cone="elliptic", impratio=10, solver="Newton", noslip_iterations=10, integrator "RK4",
    timestep=0.5 ms, contact solref=(0.006 s, dampratio 15): a heavily over-damped contact.
Measured on the Eq. 7 excitation at the paper's values (3 s, mu = 0.01 and mu = 0.3), with
the normal force compared to the closed form (M + m) g - m l (sin(theta) theta'' +
cos(theta) theta'^2) evaluated on MuJoCo's own motion:
- MuJoCo's default contact (0.02 s, dampratio 1) lags the load (|N error| up to 0.05 N at
  mu = 0.01) and at mu = 0.3 the base hops: contact lost for 8 steps, N error 3.5 N.
- Stiffer critically damped contacts (time constant 1-10 ms, dampratio <= 3) are worse, not
  better: a sliding contact in MuJoCo's convex model pushes the base up slightly (the cone
  projection adds normal force), and a stiff contact lets it leave the floor (hundreds of
  steps without contact, N errors of 4-7 N), whatever the timestep (checked down to 0.1
  ms) and solimp.
- Over-damping absorbs the push. At (5 ms, 10) the paper's case keeps the floor (N error
  99th percentile 0.027 N), but at omega = 1.1, where the exact N never drops below 1.4 N,
  the base still left the floor for 180 steps (`tests/test_crossval.py` checks this case).
  (6 ms, 15) keeps the floor there and in every case tried (h up to 1.4, omega 0.5-1.7, mu
  up to 0.3), with N errors of 0.024 N (mu = 0.01) and 0.15 N (mu = 0.3) at the 99th
  percentile. The price is depth: the base rests 2.8 mm into the floor, harmless since it
  cannot pitch.
- RK4 rather than the semi-implicit Euler family: with mu = 0 the horizontal centre of mass
  drifts 4.7e-4 m in 3 s under implicitfast at 0.5 ms (momentum is not conserved to
  O(dt)), and 1e-13 m under RK4, for 3x the cost per step.

Against the exact reference (`scripts/crossval.py --contact NAME=VALUE` reruns these; ten
periods, six scenarios, worst case over them, bounds 0.01 rad and >= 1 mm):
- these defaults: theta 4.3e-3 rad, x 0.64 mm, and a smooth normal force;
- MuJoCo's own contact (solref 0.02 s, dampratio 1): theta 4.2e-3 rad, x 1.89 mm (the PDC
  scenario fails its 1.28 mm bound);
- implicitfast instead of RK4: theta up to 8.1e-3 rad. A timestep of 0.25 ms, or
  noslip_iterations 0, changes nothing visible.
- pyramidal cone: theta 6.6e-4 rad, x 0.56 mm (1.1e-4 rad and 0.08 mm at solref 1 ms).
  The motion is 5-30x more accurate, but the normal force chatters: the base hops on a
  10-micron-deep contact and N is zero in 4-17 % of the steps, with errors of 3-7 N against
  the closed form. This holds at any dampratio up to 40; a softer solimp stops the
  chatter but brings back the sinking and the theta error. The elliptic default is kept
  because N, the stick flag and the lift-off check are outputs too. The theta error that
  remains comes from the over-damped contact's slow vertical give: the pivot moves by a
  few tenths of a millimetre.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import mujoco
import numpy as np

from .assets import model_path, models_dir
from .params import SYSTEMS, Params

__all__ = [
    "State",
    "MODELS_DIR",
    "SCENE_XML",
    "SYSTEMS",
    "CONTROLS",
    "ContactSettings",
    "build_model",
    "build_spec",
    "Robot",
    "initial_state",
]

MODELS_DIR = models_dir()  # models/ in a checkout, pd_mujoco/models/ when installed
SCENE_XML = model_path()
#: Actuator names, in ctrl order: motor torque u [N m], motor-side angle theta_m [rad],
#: motor-side rate theta_m' [rad/s].
CONTROLS = ("torque", "motor_angle", "motor_rate")

#: Where the pendulum is hinged on the base, above the base origin [m] (cosmetic).
_PIVOT_HEIGHT = 0.06


class State(NamedTuple):
    """The robot's state at one instant, engine-independent (what a control law reads).

    Fields: t [s], theta [rad], theta_dot [rad/s], x [m], x_dot [m/s], stick (bool: the
    base is in static friction).
    """

    t: float
    theta: float
    theta_dot: float
    x: float
    x_dot: float
    stick: bool


@dataclass(frozen=True)
class ContactSettings:
    """Contact and solver settings of the base-floor contact (see the module docstring).

    Attributes:
        timestep: integration step [s].
        solref_timeconst: contact time constant [s]; MuJoCo needs >= 2 * timestep.
        solref_dampratio: contact damping ratio [-].
        impratio: ratio of frictional to normal constraint impedance (elliptic cones).
        noslip_iterations: post-solve iterations that remove residual slip while sticking.
        cone: "elliptic" or "pyramidal".
        integrator: "implicitfast", "Euler", "implicit" or "RK4".
    """

    timestep: float = 0.0005
    solref_timeconst: float = 0.006
    solref_dampratio: float = 15.0
    impratio: float = 10.0
    noslip_iterations: int = 10
    cone: str = "elliptic"
    integrator: str = "RK4"

    def __post_init__(self):
        if not (math.isfinite(self.timestep) and self.timestep > 0):
            raise ValueError(f"timestep must be a positive number of seconds, got {self.timestep!r}")
        if not (math.isfinite(self.solref_timeconst) and self.solref_timeconst >= 2 * self.timestep):
            raise ValueError(
                f"solref_timeconst must be >= 2 * timestep = {2 * self.timestep!r} s, got {self.solref_timeconst!r}"
            )
        if self.cone not in ("elliptic", "pyramidal"):
            raise ValueError(f"cone must be 'elliptic' or 'pyramidal', got {self.cone!r}")
        if self.integrator not in ("implicitfast", "Euler", "implicit", "RK4"):
            raise ValueError(f"unknown integrator {self.integrator!r}")
        if self.noslip_iterations < 0 or self.impratio < 1:
            raise ValueError(
                f"need noslip_iterations >= 0 and impratio >= 1, got {self.noslip_iterations!r}, {self.impratio!r}"
            )


def build_spec(params: Params, system: str = "viscoelastic", contact: ContactSettings | None = None) -> mujoco.MjSpec:
    """The scene's `MjSpec` with `params` written in (not compiled).

    Args:
        params: physical parameters (SI).
        system: "viscoelastic" or "pdc" (the same robot with k = c = 0).
        contact: contact and solver settings; `ContactSettings()` if None.
    """
    if not isinstance(params, Params):
        raise ValueError(f"params must be a pd_mujoco.Params, got {type(params).__name__}")
    p = params.for_system(system)
    contact = ContactSettings() if contact is None else contact
    spec = mujoco.MjSpec.from_file(str(SCENE_XML))
    spec.modelname = f"pd_{system}"

    opt = spec.option
    opt.timestep = contact.timestep
    opt.gravity = [0.0, 0.0, -p.g]
    opt.impratio = contact.impratio
    opt.noslip_iterations = contact.noslip_iterations
    opt.cone = {"elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC, "pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL}[contact.cone]
    opt.integrator = {
        "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
        "Euler": mujoco.mjtIntegrator.mjINT_EULER,
        "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
        "RK4": mujoco.mjtIntegrator.mjINT_RK4,
    }[contact.integrator]

    base = spec.body("base")
    base.mass = p.M
    pendulum = spec.body("pendulum")
    pendulum.mass = p.m
    pendulum.ipos = [0.0, 0.0, p.l]
    spec.geom("rod").fromto = [0.0, 0.0, 0.0, 0.0, 0.0, p.l]
    spec.geom("ball").pos = [0.0, 0.0, p.l]
    spec.site("ball_center").pos = [0.0, 0.0, p.l]

    hinge = spec.joint("hinge")
    hinge.stiffness = [p.k, 0.0, 0.0]  # MuJoCo 4: polynomial spring, linear term first
    hinge.damping = [p.c, 0.0, 0.0]
    hinge.springref = 0.0

    spec.actuator("motor_angle").gainprm[0] = p.k
    spec.actuator("motor_rate").gainprm[0] = p.c

    skid = spec.geom("skid")
    if 0 < p.mu < mujoco.mjMINMU:
        raise ValueError(
            f"mu = {p.mu!r} is below MuJoCo's smallest friction coefficient {mujoco.mjMINMU}; use 0 or more"
        )
    skid.friction = [p.mu, 0.0, 0.0]
    if p.mu == 0:
        skid.condim = 1  # frictionless: condim 3 would clamp mu up to mjMINMU
    skid.solref = [contact.solref_timeconst, contact.solref_dampratio]
    return spec


def build_model(
    params: Params | None = None,
    system: str = "viscoelastic",
    timestep: float | None = None,
    contact: ContactSettings | None = None,
) -> mujoco.MjModel:
    """Compile the robot (or the PDC) at `params`, with the keyframe `initial` settled.

    Args:
        params: physical parameters; `Params.paper()` if None.
        system: "viscoelastic" or "pdc" (k = c = 0).
        timestep: integration step [s]; overrides `contact.timestep` when given.
        contact: contact and solver settings; `ContactSettings()` if None.

    Returns:
        The compiled model. Its keyframe `initial` is theta = -pi/3 at rest, with the base
        resting at the floor contact's equilibrium depth (so a run starts without a bounce).
    """
    params = Params.paper() if params is None else params
    contact = ContactSettings() if contact is None else contact
    if timestep is not None:
        contact = ContactSettings(**{**contact.__dict__, "timestep": float(timestep),
                                     "solref_timeconst": max(contact.solref_timeconst, 2 * float(timestep))})
    model = build_spec(params, system, contact).compile()
    key = model.key("initial").id
    model.key_qpos[key] = initial_state(model, theta=float(model.key_qpos[key][Robot.QPOS_THETA]))[:3]
    return model


def initial_state(model: mujoco.MjModel, theta: float = -math.pi / 3, x: float = 0.0) -> np.ndarray:
    """qpos (3,) = [x, z, theta] at rest, z being the floor contact's equilibrium depth [m].

    The soft contact holds the resting base slightly below z = 0; the depth depends on the
    contact settings and the masses, so it is solved for: the z at which the floor carries
    the robot's weight (M + m) g with everything at rest (bisection on `mj_forward`). It is
    solved with the pendulum upright, where it is in equilibrium unheld; a pendulum held
    at rest at any other angle loads the floor the same.
    """
    data = mujoco.MjData(model)
    weight = float(model.body_subtreemass[model.body("base").id] * -model.opt.gravity[2])

    def excess_support(z: float) -> float:
        data.qpos[:] = [x, z, 0.0]
        data.qvel[:] = 0.0
        data.ctrl[:] = 0.0
        mujoco.mj_forward(model, data)
        return float(data.qfrc_constraint[Robot.QVEL_Z]) - weight

    lo, hi = -1e-3, 0.0  # deep enough to push too hard (deepened below) .. touching (carries nothing)
    while excess_support(lo) <= 0:
        if lo < -1.0:
            raise RuntimeError("the floor contact cannot carry the robot's weight within 1 m of penetration")
        lo *= 4
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        if excess_support(mid) > 0:
            lo = mid
        else:
            hi = mid
    return np.array([x, 0.5 * (lo + hi), theta])


class Robot:
    """Named access to a robot's state and forces in a (model, data) pair.

    In the spirit of dm_control's `Physics`: every qpos/qvel/ctrl index lives here.
    Quantities (SI): theta [rad] (0 upright, positive swings the ball towards -x),
    theta_dot [rad/s], x [m] (base forward position), x_dot [m/s], normal_force [N]
    (floor on base, up), friction_force [N] (floor on base, along +x), sticks (bool).

    The forces are the constraint forces of the last `mj_forward`/`mj_step2`, i.e. those at
    the state the last step started from.
    """

    QPOS_X, QPOS_Z, QPOS_THETA = 0, 1, 2
    QVEL_X, QVEL_Z, QVEL_THETA = 0, 1, 2
    CTRL_TORQUE, CTRL_MOTOR_ANGLE, CTRL_MOTOR_RATE = 0, 1, 2
    #: |friction| below this fraction of mu N counts as sticking (slip saturates the cone).
    STICK_RATIO = 0.999

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData | None = None):
        self.model = model
        self.data = mujoco.MjData(model) if data is None else data
        self.mu = float(model.geom("skid").friction[0])

    # --- state -------------------------------------------------------------------------
    @property
    def theta(self) -> float:
        return float(self.data.qpos[self.QPOS_THETA])

    @property
    def theta_dot(self) -> float:
        return float(self.data.qvel[self.QVEL_THETA])

    @property
    def x(self) -> float:
        return float(self.data.qpos[self.QPOS_X])

    @property
    def x_dot(self) -> float:
        return float(self.data.qvel[self.QVEL_X])

    @property
    def time(self) -> float:
        return float(self.data.time)

    # --- forces ------------------------------------------------------------------------
    @property
    def normal_force(self) -> float:
        """Floor's vertical force on the base [N] (the only constraint on the z slide)."""
        return float(self.data.qfrc_constraint[self.QVEL_Z])

    @property
    def friction_force(self) -> float:
        """Floor's horizontal force on the base along +x [N]."""
        return float(self.data.qfrc_constraint[self.QVEL_X])

    @property
    def sticks(self) -> bool:
        """Whether the contact is inside its friction cone (static friction)."""
        n = self.normal_force
        return n > 0 and self.mu > 0 and abs(self.friction_force) < self.STICK_RATIO * self.mu * n

    def state(self) -> State:
        """The current `State` (stick from the last forward pass's contact forces)."""
        return State(self.time, self.theta, self.theta_dot, self.x, self.x_dot, self.sticks)

    # --- inputs ------------------------------------------------------------------------
    def set_controls(self, torque: float = 0.0, motor_angle: float = 0.0, motor_rate: float = 0.0) -> None:
        """Motor torque u [N m], motor-side angle theta_m [rad] and its rate [rad/s]."""
        ctrl = self.data.ctrl
        ctrl[self.CTRL_TORQUE] = torque
        ctrl[self.CTRL_MOTOR_ANGLE] = motor_angle
        ctrl[self.CTRL_MOTOR_RATE] = motor_rate

    def reset(self, theta: float | None = None, theta_dot: float = 0.0, x: float = 0.0, x_dot: float = 0.0) -> None:
        """Reset to the `initial` keyframe (theta = -pi/3 at rest), optionally overriding it."""
        mujoco.mj_resetDataKeyframe(self.model, self.data, self.model.key("initial").id)
        if theta is not None:
            self.data.qpos[self.QPOS_THETA] = theta
        self.data.qpos[self.QPOS_X] = x
        self.data.qvel[self.QVEL_THETA] = theta_dot
        self.data.qvel[self.QVEL_X] = x_dot
        mujoco.mj_forward(self.model, self.data)
