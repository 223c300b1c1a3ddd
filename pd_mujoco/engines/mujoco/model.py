"""Build the MuJoCo model of the robot (or its PDC baseline) from `Params`, and read it.

`build_model` loads `models/scene.xml` into a `mujoco.MjSpec`, writes the parameters into
the spec's elements (masses, rod length, joint spring and damper, actuator gains, friction,
gravity, contact and solver settings) and compiles it. `Robot` is the accessor layer: the
only place that knows which qpos/qvel/ctrl index is which.

Contact. The base touches the floor through one explicit contact pair, `skid_floor`
(models/scene.xml), so that its normal and frictional rows can get their own solver
parameters (`ContactSettings`). `benchmarks/bench_contact.py` measures every setting
against the exact reference; models/README.md holds its table (failures included), the
choice of the default and its known limit.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from typing import Any, overload

import mujoco
import numpy as np

from ... import checks
from ...assets import model_path, models_dir
from ...params import SYSTEMS, Params
from ...trajectory import State  # noqa: F401 (re-exported)

__all__ = [
    "State",
    "MODELS_DIR",
    "SCENE_XML",
    "SYSTEMS",
    "CONTROLS",
    "ContactSettings",
    "CONTACT_PRESETS",
    "CONTACT_PAIR",
    "build_model",
    "torque_limit_of",
    "without_torque_limit",
    "build_spec",
    "Robot",
    "initial_state",
]

MODELS_DIR = models_dir()  # models/ in a checkout, pd_mujoco/models/ when installed
SCENE_XML = model_path()
#: The one contact of the scene: the base's skid on the floor (an explicit contact pair).
CONTACT_PAIR = "skid_floor"
#: Actuator names, in ctrl order: motor torque u [N m], motor-side angle theta_m [rad],
#: motor-side rate theta_m' [rad/s].
CONTROLS = ("torque", "motor_angle", "motor_rate")

#: Where the pendulum is hinged on the base, above the base origin [m] (cosmetic).
_PIVOT_HEIGHT = 0.06
#: The point ball's own moment of inertia as a share of m l^2 [-]: the pendulum's inertia
#: about the pivot is m l^2 (1 + 1e-7) for every rod and ball in `checks.RANGES`, and at
#: least 1e-14 kg m^2 (m = 1 g, l = 1 cm), above MuJoCo's mjMINVAL.
BALL_INERTIA_SHARE = 1e-7


#: Largest friction damping times the timestep that the step resolves (see `ContactSettings`).
FRICTION_DAMPING_STEPS = 1.0
_INTEGRATORS = {
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "Euler": mujoco.mjtIntegrator.mjINT_EULER,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "RK4": mujoco.mjtIntegrator.mjINT_RK4,
    "discrete": mujoco.mjtIntegrator.mjINT_DISCRETE,
}


@dataclass(frozen=True)
class ContactSettings:
    """Contact and solver settings of the base-floor contact (models/README.md: what each
    setting measured, and why the default is what it is).

    The default is a stiff spring-damper normal row (a constant impedance, solimp dmin =
    dmax, with the exact constraint diagonal) and frictional rows with their own damping;
    `preset` names the others. The contact is the `skid_floor` pair of models/scene.xml;
    solref, solimp and the friction damping are written onto it.

    Attributes:
        timestep: integration step [s].
        solref_timeconst, solref_dampratio: the normal row's solref. Positive: time
            constant [s] (>= 2 * timestep) and damping ratio [-]; with a constant impedance
            (solimp dmin = dmax) that is a spring-damper of stiffness 1 / timeconst^2
            [1/s^2] and damping 2 / timeconst [1/s] per unit mass, over-damped by dampratio.
            Both negative: MuJoCo's direct form, -stiffness [1/s^2] and -damping [1/s].
        solimp: the pair's impedance (dmin, dmax, width [m], midpoint, power), as MJCF.
        friction_damping: damping b [1/s] of the frictional rows' reference acceleration
            -b v_t (elliptic cone only; written as solreffriction = (0, -b dmax)); it sets
            the velocity band |v| < mu g / b over which Coulomb friction is smoothed, and
            the friction turns one time constant 1 / b early at a slip reversal. Capped at
            `FRICTION_DAMPING_STEPS` / timestep: towards b dt = 2 the step turns unstable.
            0: the frictional rows take the normal row's solref (MuJoCo's default).
        impratio: ratio of frictional to normal constraint impedance (elliptic cones).
        noslip_iterations: post-solve iterations that remove residual slip while sticking.
        cone: "elliptic" or "pyramidal".
        integrator: "RK4", "implicitfast", "Euler", "implicit" or "discrete".
        diagexact: MuJoCo's `diagexact` flag: the impedance uses the exact diagonal of
            J M^-1 J^T rather than a body-based estimate frozen at qpos0, so that the
            constant-impedance normal row is exactly the spring-damper of solref.
    """

    timestep: float = 0.0005
    solref_timeconst: float = 0.001
    solref_dampratio: float = 1.0
    solimp: tuple = (0.001, 0.001, 0.001, 0.5, 2.0)
    friction_damping: float = 2000.0
    impratio: float = 1e4
    noslip_iterations: int = 0
    cone: str = "elliptic"
    integrator: str = "RK4"
    diagexact: bool = True

    def __post_init__(self):
        checks.positive(timestep=self.timestep)
        tc, dr = self.solref_timeconst, self.solref_dampratio
        checks.finite(solref_timeconst=tc, solref_dampratio=dr)
        if tc > 0 and dr > 0:
            if tc < 2 * self.timestep:
                raise ValueError(f"solref_timeconst must be >= 2 * timestep = {2 * self.timestep!r} s, got {tc!r}")
        elif not (tc < 0 and dr < 0):
            raise ValueError(
                f"solref_timeconst and solref_dampratio must be both positive (time constant, damping "
                f"ratio) or both negative (-stiffness, -damping), got {tc!r}, {dr!r}"
            )
        if not isinstance(self.solimp, (tuple, list)) or len(self.solimp) != 5:
            raise ValueError(f"solimp must be 5 numbers (dmin, dmax, width, midpoint, power), got {self.solimp!r}")
        solimp = checks.finite(
            **{f"solimp {name}": v for name, v in zip(("dmin", "dmax", "width", "midpoint", "power"), self.solimp)}
        )
        dmin, dmax, width, mid, power = solimp
        if not (
            mujoco.mjMINIMP <= dmin <= mujoco.mjMAXIMP
            and mujoco.mjMINIMP <= dmax <= mujoco.mjMAXIMP
            and width > 0
            and 0 < mid < 1
            and power >= 1
        ):
            raise ValueError(
                f"solimp {solimp!r} out of range: need {mujoco.mjMINIMP} <= dmin, dmax <= "
                f"{mujoco.mjMAXIMP}, width > 0, 0 < midpoint < 1, power >= 1"
            )
        object.__setattr__(self, "solimp", solimp)
        checks.non_negative(friction_damping=self.friction_damping)
        checks.one_of(("elliptic", "pyramidal"), cone=self.cone)
        checks.one_of((True, False), diagexact=self.diagexact)
        if self.integrator not in _INTEGRATORS:
            raise ValueError(f"unknown integrator {self.integrator!r}; known: {', '.join(_INTEGRATORS)}")
        checks.integer(noslip_iterations=self.noslip_iterations, minimum=0)
        if checks.finite(impratio=self.impratio) < 1:
            raise ValueError(f"impratio must be >= 1, got {self.impratio!r}")

    @classmethod
    def precise(cls) -> ContactSettings:
        """The default at half the timestep (normal row 0.5 ms) with friction damping 1500 1/s:
        less creep at most step counts, at about half the speed (models/README.md)."""
        return cls(timestep=0.00025, solref_timeconst=0.0005, friction_damping=1500.0)

    @classmethod
    def overdamped(cls) -> ContactSettings:
        """The earlier default: MuJoCo's usual impedance with a heavily over-damped solref
        (6 ms, dampratio 15) that its frictional rows share, impratio 10, 10 noslip
        iterations (kept as the baseline of `benchmarks/bench_contact.py`)."""
        return cls(
            solref_timeconst=0.006,
            solref_dampratio=15.0,
            solimp=(0.9, 0.95, 0.001, 0.5, 2.0),
            friction_damping=0.0,
            impratio=10.0,
            noslip_iterations=10,
            diagexact=False,
        )

    @classmethod
    def preset(cls, name: str) -> ContactSettings:
        """A named setting: "default" (`ContactSettings()`), "precise" or "overdamped"."""
        if name not in CONTACT_PRESETS:
            raise ValueError(f"unknown contact preset {name!r}; known: {', '.join(CONTACT_PRESETS)}")
        return cls() if name == "default" else getattr(cls, name)()

    def effective_friction_damping(self) -> float:
        """The frictional rows' damping actually used [1/s]: `friction_damping`, capped at
        `FRICTION_DAMPING_STEPS` / timestep (0: the normal row's solref applies)."""
        return min(self.friction_damping, FRICTION_DAMPING_STEPS / self.timestep)


#: Names `ContactSettings.preset` knows.
CONTACT_PRESETS = ("default", "precise", "overdamped")


def build_spec(params: Params, system: str = "viscoelastic", contact: ContactSettings | None = None) -> mujoco.MjSpec:
    """The scene's `MjSpec` with `params` written in (not compiled).

    Args:
        params: physical parameters (SI).
        system: "viscoelastic" or "pdc" (the same robot with k = c = 0).
        contact: contact and solver settings; `ContactSettings()` if None.
    """
    checks.instance(Params, params=params)
    p = params.for_system(system)
    contact = ContactSettings() if contact is None else checks.instance(ContactSettings, contact=contact)
    spec = mujoco.MjSpec.from_file(str(SCENE_XML))
    spec.modelname = f"pd_{system}"

    opt = spec.option
    opt.timestep = contact.timestep
    opt.gravity = [0.0, 0.0, -p.g]
    opt.impratio = contact.impratio
    opt.noslip_iterations = contact.noslip_iterations
    opt.cone = {"elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC, "pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL}[contact.cone]
    opt.integrator = _INTEGRATORS[contact.integrator]
    diagexact = int(mujoco.mjtEnableBit.mjENBL_DIAGEXACT)
    opt.enableflags = (opt.enableflags | diagexact) if contact.diagexact else (opt.enableflags & ~diagexact)

    base = spec.body("base")
    base.mass = p.M
    pendulum = spec.body("pendulum")
    pendulum.mass = p.m
    pendulum.ipos = [0.0, 0.0, p.l]
    # The point ball's own inertia, a fixed share of m l^2 (MuJoCo needs it positive; a fixed
    # 1e-9 kg m^2 was 1.4e-3 of m l^2 on a 2.4 cm rod with a 1.3 g ball: theta drifted 1 mrad).
    pendulum.inertia = [BALL_INERTIA_SHARE * p.m * p.l**2] * 3
    spec.geom("rod").fromto = [0.0, 0.0, 0.0, 0.0, 0.0, p.l]
    spec.geom("ball").pos = [0.0, 0.0, p.l]
    spec.site("ball_center").pos = [0.0, 0.0, p.l]

    hinge = spec.joint("hinge")
    hinge.stiffness = [p.k, 0.0, 0.0]  # MuJoCo 4: polynomial spring, linear term first
    hinge.damping = [p.c, 0.0, 0.0]
    hinge.springref = 0.0

    spec.actuator("motor_angle").gainprm[0] = p.k
    spec.actuator("motor_rate").gainprm[0] = p.c

    if 0 < p.mu < mujoco.mjMINMU:
        raise ValueError(
            f"mu = {p.mu!r} is below MuJoCo's smallest friction coefficient {mujoco.mjMINMU}; use 0 or more"
        )
    pair = spec.pair(CONTACT_PAIR)
    pair.friction = [p.mu, p.mu, 0.0, 0.0, 0.0]
    if p.mu == 0:
        pair.condim = 1  # frictionless: condim 3 would clamp mu up to mjMINMU
    pair.solref = [contact.solref_timeconst, contact.solref_dampratio]
    pair.solimp = list(contact.solimp)
    damping = contact.effective_friction_damping()
    # Direct form, damping only (a frictional row has no position term): b = -solreffriction[1] / dmax.
    pair.solreffriction = [0.0, -damping * contact.solimp[1]] if damping > 0 else [0.0, 0.0]
    return spec


def build_model(
    params: Params | None = None,
    system: str = "viscoelastic",
    contact: ContactSettings | None = None,
    torque_limit_Nm: float | None = None,
) -> mujoco.MjModel:
    """Compile the robot (or the PDC) at `params`, with the keyframe `initial` settled.

    Args:
        params: physical parameters; `Params.paper()` if None.
        system: "viscoelastic" or "pdc" (k = c = 0).
        contact: contact and solver settings, its timestep the model's; `ContactSettings()`
            if None.
        torque_limit_Nm: bound on the motor torque u [N m], written into the model as the
            torque actuator's ctrlrange [-torque_limit_Nm, torque_limit_Nm] (MuJoCo saturates
            u there; `torque_limit_of` reads it back, the suite and Gymnasium take their action
            bounds from it); None: unlimited (ctrllimited false, as models/pd_viscoelastic.xml).

    Returns:
        The compiled model. Its keyframe `initial` is theta = -pi/3 at rest, with the base
        resting at the floor contact's equilibrium depth (so a run starts without a bounce).
    """
    params = Params.paper() if params is None else params
    spec = build_spec(params, system, contact)
    if torque_limit_Nm is not None:
        limit = checks.positive(torque_limit_Nm=torque_limit_Nm)
        motor = spec.actuator("torque")
        motor.ctrlrange = [-limit, limit]
        motor.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
    model = spec.compile()
    key = model.key("initial").id
    model.key_qpos[key] = initial_state(model, theta=float(model.key_qpos[key][Robot.QPOS_THETA]))[:3]
    return model


def torque_limit_of(model: mujoco.MjModel) -> float | None:
    """The bound on |motor torque u| [N m] the model's torque actuator enforces (its
    ctrlrange, written by `build_model(torque_limit_Nm=...)`), or None if it has none."""
    i = model.actuator("torque").id
    if not model.actuator_ctrllimited[i]:
        return None
    return float(model.actuator_ctrlrange[i][1])


def without_torque_limit(model: mujoco.MjModel) -> mujoco.MjModel:
    """A copy of `model` whose torque actuator is unlimited (the same model otherwise: a
    bounded and an unbounded run of one compiled robot)."""
    free = copy.copy(model)
    free.actuator_ctrllimited[free.actuator("torque").id] = 0
    return free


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

    # deep enough to push too hard (deepened below) .. the contact's reach, z = margin (carries nothing)
    lo, hi = -1e-3, float(model.pair_margin.max(initial=0.0))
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


class _Reading:
    """A `Robot` attribute that reads one entry of the robot's `MjData` (its array `array`,
    e.g. "qpos", at `index`) as a float; `doc` says what it is and in which unit."""

    def __init__(self, array: str, index: int, doc: str):
        self.array, self.index, self.__doc__ = array, index, doc

    @overload
    def __get__(self, robot: None, owner: Any = None) -> _Reading: ...
    @overload
    def __get__(self, robot: Robot, owner: Any = None) -> float: ...
    def __get__(self, robot: Robot | None, owner: Any = None) -> _Reading | float:
        return self if robot is None else float(getattr(robot.data, self.array)[self.index])


class Robot:
    """Named access to a robot's state and forces in a (model, data) pair.

    In the spirit of dm_control's `Physics`: every qpos/qvel/ctrl index lives here.
    Quantities (SI): theta [rad] (0 upright, positive swings the ball towards -x),
    theta_dot [rad/s], x [m] (base forward position), x_dot [m/s], normal_force [N]
    (floor on base, up), friction_force [N] (floor on base, along +x), sticks (bool); the
    controls torque u [N m], motor_angle theta_m [rad] and motor_rate theta_m' [rad/s].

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
        self.mu = float(model.pair(CONTACT_PAIR).friction[0])

    # --- state, forces and controls ------------------------------------------------------
    theta = _Reading("qpos", QPOS_THETA, "Pendulum angle theta [rad], 0 upright.")
    theta_dot = _Reading("qvel", QVEL_THETA, "Pendulum angular velocity theta' [rad/s].")
    x = _Reading("qpos", QPOS_X, "Base forward position x [m].")
    x_dot = _Reading("qvel", QVEL_X, "Base forward velocity x' [m/s].")
    normal_force = _Reading(
        "qfrc_constraint", QVEL_Z, "Floor's vertical force on the base [N] (the only constraint on the z slide)."
    )
    friction_force = _Reading("qfrc_constraint", QVEL_X, "Floor's horizontal force on the base along +x [N].")
    torque = _Reading("ctrl", CTRL_TORQUE, "The motor torque control u [N m].")
    motor_angle = _Reading("ctrl", CTRL_MOTOR_ANGLE, "The motor-side angle control theta_m [rad].")
    motor_rate = _Reading("ctrl", CTRL_MOTOR_RATE, "The motor-side rate control theta_m' [rad/s].")

    @property
    def time(self) -> float:
        return float(self.data.time)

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
