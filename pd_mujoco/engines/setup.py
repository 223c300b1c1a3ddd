"""What one run needs beside its target, in one frozen record built once at the edge.

`RunSetup` holds the robot (`params`, `system`), MuJoCo's contact and solver settings
(`contact`, whose `timestep` is the one timestep: MuJoCo's step, the exact engine's default
recording interval and its progress step), the torque bound `torque_limit_Nm` (written into
the model as the torque actuator's ctrlrange, and the bound the tracking law clips to), the
`motor` a closed loop applies, the start state, how long the run lasts (`duration` [s] or
`cycles` of the target), the normal-force variant and the engine. Each value is checked once,
here, with one message naming it. `setup.model()` builds the MuJoCo model once and hands the
same one to every later call.

    setup = RunSetup(Params.paper(), cycles=10, system="pdc", torque_limit_Nm=0.3)
    trajectory = run_cycles(setup, gait)          # pd_mujoco.control
    trajectory = simulate_mujoco(RunSetup(Params.paper(), duration=2.0), inputs=f)
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass, field

import mujoco

from .. import checks
from ..motor import Motor
from ..params import SYSTEMS, Params
from ..targets.target import Target
from .exact import NORMAL_FORCES
from .mujoco.model import ContactSettings, build_model

__all__ = ["RunSetup", "RUN_ENGINES", "REST_START"]

#: The engines a `RunSetup` can name: MuJoCo or the exact stick-slip ODE.
RUN_ENGINES = ("mujoco", "exact")
#: A run's start without a target: theta = -pi/3 [rad] at rest (theta', x, x' = 0).
REST_START = (-math.pi / 3, 0.0, 0.0, 0.0)


@dataclass(frozen=True)
class RunSetup:
    """One run's setup beside its target (module docstring).

    Attributes:
        params: the robot's parameters (SI); for system "pdc" k = c = 0 are used.
        duration: simulated time [s], >= 0 (`simulate_mujoco`, `simulate_reference`), or None
            when `cycles` gives it.
        cycles: periods of the target to run, >= 1 (`pd_mujoco.control.run_cycles`), or None
            when `duration` gives it. At most one of the two (neither: a setup that runs
            nothing itself, e.g. a `TrackingLaw`'s).
        system: "viscoelastic" or "pdc".
        contact: MuJoCo's contact and solver settings; `ContactSettings()` by default. Its
            timestep [s] is the run's timestep on either engine.
        torque_limit_Nm: bound on |motor torque u| [N m], > 0, or None for none: the torque
            actuator's ctrlrange in `model()`, and the bound `TrackingLaw` clips to.
        motor: the motor whose torque-speed line, slew limit and rotor a tracking law applies
            (`pd_mujoco.motor.Motor`), torque_limit_Nm being its stall torque; or None.
        start: (theta [rad], theta' [rad/s], x [m], x' [m/s]) at t = 0, or None: a target's
            curve start with the base at rest (`start_of`), else `REST_START`.
        normal_force: "newtonian" or, with the exact engine only, "paper" (SPEC's printed Eq. 4).
        engine: "mujoco" or "exact" (`RUN_ENGINES`).
    """

    params: Params
    duration: float | None = None
    cycles: int | None = None
    system: str = "viscoelastic"
    contact: ContactSettings = field(default_factory=ContactSettings)
    torque_limit_Nm: float | None = None
    motor: Motor | None = None
    start: tuple | None = None
    normal_force: str = "newtonian"
    engine: str = "mujoco"

    def __post_init__(self):
        checks.instance(Params, params=self.params)
        if self.duration is not None and self.cycles is not None:
            raise ValueError(
                f"a run lasts its duration [s] or its cycles, not both; got duration={self.duration!r}, "
                f"cycles={self.cycles!r}"
            )
        if self.duration is not None:
            object.__setattr__(self, "duration", checks.non_negative(duration=self.duration))
        if self.cycles is not None:
            checks.integer(cycles=self.cycles, minimum=1)
        checks.one_of(SYSTEMS, system=self.system)
        checks.instance(ContactSettings, contact=self.contact)
        if self.torque_limit_Nm is not None:
            object.__setattr__(self, "torque_limit_Nm", checks.positive(torque_limit_Nm=self.torque_limit_Nm))
        if self.motor is not None:
            checks.instance(Motor, motor=self.motor)
            if self.torque_limit_Nm is None:
                raise ValueError("a motor needs torque_limit_Nm, its stall torque")
        if self.start is not None:
            if not isinstance(self.start, (tuple, list)) or len(self.start) != 4:
                raise ValueError(f"start must be (theta, theta', x, x'), four numbers, got {self.start!r}")
            names = ("start theta", "start theta'", "start x", "start x'")
            object.__setattr__(self, "start", checks.finite(**dict(zip(names, self.start))))
        checks.one_of(NORMAL_FORCES, normal_force=self.normal_force)
        checks.one_of(RUN_ENGINES, engine=self.engine)
        if self.engine == "mujoco" and self.normal_force != "newtonian":
            raise ValueError(
                f"normal_force={self.normal_force!r} needs engine='exact': MuJoCo's contact computes the "
                "newtonian normal force"
            )

    @property
    def timestep(self) -> float:
        """The run's timestep [s]: the contact settings' (MuJoCo's step)."""
        return self.contact.timestep

    @property
    def system_params(self) -> Params:
        """`params` for `system` (k = c = 0 for the PDC)."""
        return self.params.for_system(self.system)

    def start_of(self, target: Target | None = None) -> tuple:
        """(theta, theta', x, x') at t = 0: `start`, else the target's curve start (angle and
        rate) with the base at rest, else `REST_START`."""
        if self.start is not None:
            return self.start
        if target is None:
            return REST_START
        theta, rate = target.reference(0.0)[:2]
        return (float(theta), float(rate), 0.0, 0.0)

    def duration_of(self, target: Target | None = None) -> float:
        """The run's simulated time [s]: `duration`, or `cycles` of the target (its start-up
        cycles first, for a `StartedGait`)."""
        if self.duration is not None:
            return self.duration
        if self.cycles is None:
            raise ValueError("the run's setup gives neither its duration [s] nor its cycles")
        if target is None:
            raise ValueError(f"a run of cycles={self.cycles} needs its target (the period); give duration instead")
        return float(target.duration(self.cycles)) if hasattr(target, "duration") else self.cycles * target.period

    def replace(self, **changes) -> RunSetup:
        """A copy with `changes` (checked again); its model is built afresh when asked for."""
        return dataclasses.replace(self, **changes)

    @functools.cached_property
    def _model(self) -> mujoco.MjModel:
        return build_model(self.params, self.system, contact=self.contact, torque_limit_Nm=self.torque_limit_Nm)

    def model(self) -> mujoco.MjModel:
        """The MuJoCo model of this setup, built on the first call and the same one after:
        `build_model(params, system, contact, torque_limit_Nm)` (the bound as the torque
        actuator's ctrlrange)."""
        return self._model
