"""Speed on command: a cycle-to-cycle controller over a speed family, and its runs in MuJoCo.

**The plant, cycle to cycle.** At the k-th cycle boundary the pendulum is at rest at
-theta0 (every member of a `SpeedFamily` starts and ends its cycle there) and the base
slides at v_k. Running member sigma_k for one cycle maps v_k to v_{k+1} = F(v_k, sigma_k)
(the Poincare map of the cycle, one-dimensional because theta(t) is prescribed) and covers
d_k = T(sigma_k) y_k, y_k the cycle's mean speed. About member sigma's fixed point
v*(sigma), with speed V(sigma) (the family's speed map), the map is linear:

    v_{k+1} - v*(sigma_k) = lambda(sigma_k) (v_k - v*(sigma_k))
    y_k = V(sigma_k) + beta (v_k - v*(sigma_k)) + w_k

with lambda the family's velocity multiplier (0 for the members whose base sticks during
the cycle: a stick erases the start velocity) and w_k what the nominal map does not know:
the floor's friction under the base, the payload (piecewise constant: over a tile, 2-5
cycles; for the whole run). To first order in the speed, y_k then follows its member's
V with the map's lag: y_k = lambda y_{k-1} + (1 - lambda) V(sigma_k) + w_k.

**The law** (`SpeedController`): the inverse speed map as feedforward, and integral action
on the measured cycle speed, which sees w:

    r_{k+1} = c_{k+1} + z_{k+1},   z_{k+1} = z_k + K (c_k - y~_k),   sigma_{k+1} = V^-1(r_{k+1})

c_k the command for cycle k, y~_k the encoder's displacement over cycle k (read at both
boundaries, each reading with Gaussian noise) over T(sigma_k). With lambda = 0 and w
constant, y_k = r_k + w, so the error e_k = c - y_k obeys e_{k+1} = (1 - K) e_k: K = 1 is
deadbeat (a new tile's offset is gone one cycle after the cycle that met it), a smaller K
trades that speed for less encoder noise in sigma (the noise reaches the speed with gain K).
With lambda > 0 the closed loop's poles are the roots of
z^2 - (1 + lambda - K (1 - lambda)) z + lambda, stable for 0 < K < 2 (1 + lambda) /
(1 - lambda). The floor also changes the map's slope: where the actual speed moves g
times as much with sigma as the nominal V, the memoryless loop's error obeys
e_{k+1} = (1 - K g) e_k, stable for 0 < K g < 2. On the tiles (mu x 0.5-1.5) and payloads
(x 0.8-1.2) of issue 29 g reaches about 2 (slow members stick more on a grippier floor), so
the default K = 0.5 (`DEFAULT_GAIN`) is deadbeat there and contracts by half on the nominal
floor; K = 0.8 overshot on such tiles. Anti-windup: r is clipped to the family's speed range and z set back to
r - c (a command a slippery tile cannot carry does not wind the integrator up). sigma is
only read at cycle boundaries, where every member is at rest at the same angle, so a change
of member keeps theta and theta' continuous (no torque spike); every member is inside the
bound on the nominal floor, and the tracking law clips u to the bound.

The open loop (`OpenLoop`) plays sigma = V^-1(c_k), the member for the command on the
nominal floor.

**A bound, not a controller** (`FloorOracle`): it knows what no robot's sensors tell it,
the payload and the friction of the tile under the base at each cycle boundary, and plays
the member whose settled speed on that floor and body is the command
(`SpeedFamily.member_on`, the exact evaluator's map). Its errors are what is left when the
floor under the base is known: the cycles that cross onto a new tile, a start velocity far
from the member's fixed point, and the difference between MuJoCo and the exact model; and a
command outside the family's reach on a tile (`SpeedFamily.speed_map_on`) stays missed.

**The run** (`run_course`): the MuJoCo model of the actual robot (payload: base mass x
`payload`) on a `TiledFloor` (`engines.mujoco.floor`), tracked by `TrackingLaw` of the
nominal robot (it knows neither the floor nor the payload), member by member: each cycle a
law for the chosen member, MuJoCo's clock set to 0 at the boundary (the member's t = 0).
It starts at member sigma_0 = V^-1(c_0) in its settled state (walking, the base at
v*(sigma_0)). Per cycle it records the command, the true and the measured speed, sigma, the
peak |u| and the least normal force (lift-off: N <= 0) and the tile's friction factor under
the base at the cycle's start.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import mujoco
import numpy as np

from .. import checks
from ..control import MujocoTracking, TrackingLaw
from ..engines.mujoco.floor import TiledFloor, build_tiled_model
from ..engines.mujoco.model import ContactSettings, Robot
from ..engines.setup import RunSetup
from ..params import Params
from ..targets.gait import design_system
from .speed_family import SpeedFamily

__all__ = [
    "SpeedCommand",
    "SpeedController",
    "OpenLoop",
    "Course",
    "CourseRun",
    "CourseStepper",
    "run_course",
    "drive",
    "FloorOracle",
    "DEFAULT_GAIN",
]

#: The integral gain K of `SpeedController` (module docstring).
DEFAULT_GAIN = 0.5


@dataclass(frozen=True)
class SpeedCommand:
    """A commanded speed per cycle: steps and ramps.

    Attributes:
        segments: ((start cycle, speed [m/s], ramp cycles), ...), start cycles increasing
            from 0: from its start cycle the command moves linearly from the previous
            segment's speed to its own over `ramp cycles` cycles (0: a step), then holds.
    """

    segments: tuple

    def __post_init__(self):
        segs = tuple((int(c), float(v), int(r)) for c, v, r in self.segments)
        if not segs or segs[0][0] != 0:
            raise ValueError(f"a speed command starts at cycle 0, got {self.segments!r}")
        for (c0, _, _), (c1, _, _) in zip(segs, segs[1:]):
            if c1 <= c0:
                raise ValueError(f"command segments must start at increasing cycles, got {c0} then {c1}")
        for c, v, r in segs:
            if not (math.isfinite(v) and v > 0) or r < 0:
                raise ValueError(f"a command segment needs a speed > 0 and ramp >= 0, got {v!r} m/s, ramp {r!r}")
        object.__setattr__(self, "segments", segs)

    def at(self, cycle: int) -> float:
        """The command [m/s] for cycle `cycle` (0-based)."""
        speed = self.segments[0][1]
        for k, (start, v, ramp) in enumerate(self.segments):
            if cycle < start:
                break
            before = self.segments[k - 1][1] if k else v
            speed = v if ramp == 0 else before + (v - before) * min(1.0, (cycle - start + 1) / (ramp + 1))
        return speed

    def segment_of(self, cycle: int) -> int:
        """The index of the segment cycle `cycle` lies in."""
        return max(k for k, s in enumerate(self.segments) if s[0] <= cycle)

    def to_dict(self) -> list:
        return [{"start_cycle": c, "speed_m_per_s": v, "ramp_cycles": r} for c, v, r in self.segments]


class SpeedController:
    """The cycle-to-cycle law of the module docstring over `family`, gain K = `gain` (> 0)."""

    def __init__(self, family: SpeedFamily, gain: float = DEFAULT_GAIN):
        self.family = family
        self.gain = checks.positive(gain=gain)
        self.integral = 0.0

    def reset(self) -> None:
        self.integral = 0.0

    def first(self, command: float) -> float:
        """sigma for the first cycle: V^-1(command)."""
        return self.family.member_for(command)

    def __call__(self, command_now: float, measured: float, command_next: float) -> float:
        """sigma for the next cycle from the command of the cycle just run, its measured
        speed [m/s] and the next cycle's command."""
        z = self.integral + self.gain * (command_now - measured)
        r = min(max(command_next + z, self.family.min_speed_m_per_s), self.family.max_speed_m_per_s)
        self.integral = r - command_next
        return self.family.member_for(r)


class OpenLoop:
    """sigma = V^-1(command): the member for the command on the nominal floor."""

    def __init__(self, family: SpeedFamily):
        self.family = family

    def reset(self) -> None:
        pass

    def first(self, command: float) -> float:
        return self.family.member_for(command)

    def __call__(self, command_now: float, measured: float, command_next: float) -> float:
        return self.family.member_for(command_next)


@dataclass(frozen=True)
class Course:
    """One run's task: the family, the command, its length and the world (module docstring).

    Attributes:
        family: the `SpeedFamily`.
        command: the `SpeedCommand`.
        cycles: cycles to run, >= 1.
        floor: the `TiledFloor`, or None (uniform, nominal mu).
        payload: base mass factor of the actual robot [-], > 0.
        noise_m: standard deviation of each encoder reading [m], >= 0.
        seed: seed of the encoder noise.
        contact: MuJoCo's contact settings.
    """

    family: SpeedFamily
    command: SpeedCommand
    cycles: int
    floor: TiledFloor | None = None
    payload: float = 1.0
    noise_m: float = 0.0
    seed: int = 0
    contact: ContactSettings = field(default_factory=ContactSettings)

    def __post_init__(self):
        checks.integer(cycles=self.cycles, minimum=1)
        checks.positive(payload=self.payload)
        checks.non_negative(noise_m=self.noise_m)
        top = self.family.max_speed_m_per_s
        for _, v, _ in self.command.segments:
            if v > top * (1 + 1e-9) or v < self.family.min_speed_m_per_s * (1 - 1e-9):
                raise ValueError(
                    f"commanded speed {100 * v:.4g} cm/s is outside the family's range "
                    f"{100 * self.family.min_speed_m_per_s:.4g}-{100 * top:.4g} cm/s"
                )


@dataclass(frozen=True)
class CourseRun:
    """Per-cycle record of one run (arrays (cycles,), SI): command, speed (true: the base's
    displacement over the cycle / its period), measured (the encoder's), sigma, period,
    peak_torque (max |u| [N m]), min_normal_force [N], floor_scale (the tile's friction
    factor under the base at the cycle's start)."""

    command: np.ndarray
    speed: np.ndarray
    measured: np.ndarray
    sigma: np.ndarray
    period: np.ndarray
    peak_torque: np.ndarray
    min_normal_force: np.ndarray
    floor_scale: np.ndarray

    @property
    def distance_m(self) -> float:
        return float(np.sum(self.speed * self.period))

    @property
    def commanded_distance_m(self) -> float:
        return float(np.sum(self.command * self.period))

    def rms_error(self) -> float:
        """Per-cycle RMS of speed - command [m/s]."""
        return float(np.sqrt(np.mean((self.speed - self.command) ** 2)))

    def segment_means(self, command: SpeedCommand, skip: int = 2) -> list[dict]:
        """Per command segment: its command [m/s] and the mean speed (distance / time) over
        its cycles from its (skip + 1)-th on [m/s]; a segment shorter than that has None."""
        out = []
        segs = command.segments
        for k, (start, v, ramp) in enumerate(segs):
            stop = segs[k + 1][0] if k + 1 < len(segs) else self.command.size
            lo, hi = start + skip + ramp, min(stop, self.command.size)
            mean = None
            if hi > lo:
                mean = float(np.sum(self.speed[lo:hi] * self.period[lo:hi]) / np.sum(self.period[lo:hi]))
            out.append({"command_m_per_s": v, "mean_m_per_s": mean, "from_cycle": lo, "to_cycle": hi})
        return out

    def to_dict(self) -> dict:
        return {k: [float(v) for v in getattr(self, k)] for k in self.__dataclass_fields__}


class CourseStepper:
    """`course` in MuJoCo one cycle at a time (module docstring): `start(sigma_0)` puts the
    robot in member sigma_0's settled state, `cycle(sigma)` runs one cycle of member sigma
    and returns its row (command, speed, measured, sigma, period, peak |u|, least N, floor
    factor); `on_step(cycle, model, data)` is called after each step."""

    def __init__(self, course: Course, on_step: Callable[[int, mujoco.MjModel, mujoco.MjData], None] | None = None):
        self.course = course
        self.on_step = on_step
        family = course.family
        self.nominal = Params.paper()
        actual = self.nominal.replace(M=self.nominal.M * course.payload)
        system = design_system(family.design)
        bound = family.torque_limit_Nm
        reach = 1.2 * course.cycles * family.max_speed_m_per_s * family.period_s(family.sigma_range[1]) + 0.5
        self.model = build_tiled_model(
            actual, system, course.floor, contact=course.contact, torque_limit_Nm=bound, until_m=reach
        )
        self.setup = RunSetup(self.nominal, system=system, contact=course.contact, torque_limit_Nm=bound)
        self.robot = Robot(self.model)
        self.k = 0
        self.reading = 0.0
        self.rng = np.random.default_rng(course.seed)

    def command(self, k: int) -> float:
        """The command [m/s] of cycle k."""
        return self.course.command.at(k)

    def start(self, sigma: float) -> None:
        family = self.course.family
        theta0, rate0 = family.base.start
        v0 = float(np.interp(sigma, family.sigma, family.start_velocity_m_per_s))
        self.robot.reset(theta=theta0, theta_dot=rate0, x=0.0, x_dot=v0)
        self.k = 0
        self.rng = np.random.default_rng(self.course.seed)
        self.reading = float(self.robot.data.qpos[Robot.QPOS_X]) + self.rng.normal(0.0, self.course.noise_m)

    def cycle(self, sigma: float) -> tuple:
        course, model, data = self.course, self.model, self.robot.data
        gait = course.family.member(sigma)
        control = MujocoTracking(TrackingLaw(self.setup, gait, hold=model.opt.timestep))
        steps = int(round(gait.period / model.opt.timestep))
        x_start = float(data.qpos[Robot.QPOS_X])
        scale = course.floor.scale_at(x_start) if course.floor is not None else 1.0
        peak, least = 0.0, math.inf
        data.time = 0.0  # the member's t = 0
        for _ in range(steps):
            if course.floor is not None:
                course.floor.apply(model, data, self.nominal.mu)
            control(model, data)
            mujoco.mj_step(model, data)
            peak = max(peak, abs(float(data.actuator_force[Robot.CTRL_TORQUE])))
            least = min(least, float(data.qfrc_constraint[Robot.QVEL_Z]))
            if self.on_step is not None:
                self.on_step(self.k, model, data)
        x_end = float(data.qpos[Robot.QPOS_X])
        if not math.isfinite(x_end):
            raise RuntimeError(f"the MuJoCo run diverged in cycle {self.k + 1}")
        period = steps * model.opt.timestep
        reading = x_end + self.rng.normal(0.0, course.noise_m)  # the encoder at the boundary
        measured = (reading - self.reading) / period
        self.reading = reading
        row = (self.command(self.k), (x_end - x_start) / period, measured, sigma, period, peak, least, scale)
        self.k += 1
        return row

    @property
    def pendulum(self) -> tuple[float, float]:
        """(theta [rad], theta' [rad/s]) now."""
        return self.robot.theta, self.robot.theta_dot


class FloorOracle:
    """The bound of the module docstring on `stepper`'s course: sigma = the member whose
    settled speed on the tile under the base now, under the course's payload, is the
    command (a uniform floor: its nominal mu)."""

    def __init__(self, stepper: CourseStepper):
        self.stepper = stepper
        self.family = stepper.course.family

    def reset(self) -> None:
        pass

    def _member(self, command: float) -> float:
        course = self.stepper.course
        x = float(self.stepper.robot.data.qpos[Robot.QPOS_X])
        scale = course.floor.scale_at(x) if course.floor is not None else 1.0
        return self.family.member_on(command, scale, course.payload)

    def first(self, command: float) -> float:
        return self._member(command)

    def __call__(self, command_now: float, measured: float, command_next: float) -> float:
        return self._member(command_next)


def run_course(
    course: Course,
    policy: SpeedController | OpenLoop,
    *,
    on_step: Callable[[int, mujoco.MjModel, mujoco.MjData], None] | None = None,
) -> CourseRun:
    """Run `course` in MuJoCo under `policy` (module docstring); `on_step(cycle, model,
    data)` after each step (e.g. to render frames)."""
    return drive(CourseStepper(course, on_step), policy)


def drive(stepper: CourseStepper, policy: SpeedController | OpenLoop | FloorOracle) -> CourseRun:
    """`stepper`'s course under `policy`, from the settled state of the first cycle's
    member (`run_course`; a `FloorOracle` needs its stepper before the run)."""
    course = stepper.course
    policy.reset()
    sigma = policy.first(stepper.command(0))
    stepper.start(sigma)
    rows = []
    for k in range(course.cycles):
        row = stepper.cycle(sigma)
        rows.append(row)
        sigma = policy(row[0], row[2], stepper.command(k + 1))
    return CourseRun(*np.array(rows).T)
