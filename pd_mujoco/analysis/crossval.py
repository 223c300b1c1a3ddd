"""MuJoCo against the reference ODE on a fixed scenario set (the validation suite).

Each scenario is run on both engines from the same start: an open-loop Section IV
excitation, or a free release (no input). MuJoCo is compared with the reference's
`"newtonian"` normal force; the `"paper"` variant is run too and its difference
reported, not asserted. A scenario passes when theta stays within `THETA_BOUND_RAD`, x
within `x_bound_m` of its range (a floor scaled with the rod), and MuJoCo's base keeps the floor (N > 0) at every step
where the reference's N is positive. The normal force is also checked against its closed
form on MuJoCo's own motion (`closed_form_normal_force`), reported, not asserted.

Scenario choices, and why:

- ``paper``: the Eq. 7 excitation at the paper's values (h = 1, omega = 1.7).
- ``stick_mu0.3``: mu = 0.3, where the base sticks most of the time.
- ``slip_mu0.001``: mu = 0.001, nearly frictionless.
- ``large_swing_h2``: h = 2 with M = 40 m. At the paper's M = 10 m the newtonian normal
  force reaches zero (the base would lift) for h above about 1.4, so h = 2 needs a heavier
  base to stay inside the model.
- ``low_omega0.8``: omega = 0.8.
- ``pdc_torque``: the PDC (k = c = 0) under the torque excitation (the motor-angle one does
  nothing without a joint), started at theta = -2 pi / 3: from the default -pi / 3 the
  unsprung pendulum falls over the bottom into a motion so sensitive that the two engines
  part by 0.1 rad within ten periods, which measures the dynamics, not the contact model.
- ``free_paper``, ``free_low_damping``, ``free_mu0.3``: released from -pi / 3 at rest, no
  input, for `FREE_RELEASE_S`: at the paper's values; at low joint damping (mu = 0.035,
  k = 0.37 N m/rad, c = 0.0016 N m s/rad), a long slip-heavy swing; at mu = 0.3, where the
  base never slips.

`symmetric_orbit_creep` measures what the scenarios cannot: the drift of a settled slip orbit
that the exact model makes mirror-symmetric over half a period, so that it progresses by
exactly zero (models/README.md: the contact's known limit).

`check_settings` builds every scenario's model before anything runs, so that contact
settings the model cannot compile or hold the robot with, a robot too fast for the step or
one whose start would press the floor too far (`engines.mujoco.time_scales`), or a run
shorter than two steps, are refused up front (`ValueError`). Where MuJoCo's base leaves the floor (which
the reference cannot follow) the summary's `liftoff_mujoco` lists the intervals.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .. import checks
from ..engines.exact import NegativeNormalForce, simulate_reference
from ..engines.mujoco.model import ContactSettings, build_model
from ..engines.mujoco.run import simulate_mujoco
from ..engines.mujoco.time_scales import MAX_FLOOR_GIVE_L, floor_give, resolving_contact
from ..engines.setup import RunSetup
from ..io import atomic_write
from ..params import Params
from ..targets.excitation import Excitation
from ..trajectory import Trajectory
from .energy import energy_audit

if TYPE_CHECKING:
    import mujoco

__all__ = [
    "Scenario",
    "SCENARIOS",
    "THETA_BOUND_RAD",
    "FREE_RELEASE_S",
    "LOW_DAMPING",
    "x_bound_m",
    "PAPER_L_M",
    "closed_form_normal_force",
    "CREEP_BOUND_L",
    "CREEP_ORBIT",
    "symmetric_orbit_creep",
    "check_settings",
    "run_scenario",
    "plot_crossval",
]

#: max |theta_mujoco - theta_reference| allowed [rad].
THETA_BOUND_RAD = 1e-3
#: Duration of the free-release scenarios [s].
FREE_RELEASE_S = 3.0
#: Low joint damping at the paper's masses: mu 0.035, k 0.37 N m/rad, c 0.0016 N m s/rad.
LOW_DAMPING = dict(mu=0.035, k=0.37, c=0.0016)


#: Bound on the default contact's creep [l per period]: its drift on slip orbits that the exact
#: model holds in place, which the step's resolution of slip reversals sets (models/README.md
#: measures it over the orbit, the steps per period and the sweep test's orbits).
CREEP_BOUND_L = 4e-4
#: (h, omega) of the symmetric slip orbit of `symmetric_orbit_creep` (paper's values otherwise):
#: the base slips all the time and reverses twice per period.
CREEP_ORBIT = (1.0, 2.4)


def symmetric_orbit_creep(
    contact: ContactSettings | None = None,
    h: float = CREEP_ORBIT[0],
    omega: float = CREEP_ORBIT[1],
    n_transient: int = 50,
    n_periods: int = 8,
) -> float:
    """MuJoCo's mean progression per period [l] on the Eq. 7 orbit at (h, omega), motor-angle
    reading, paper's values otherwise, from the paper's start (theta = -pi/3 at rest).

    The orbit is the sweep engine's (`pd_mujoco.analysis.run_mujoco`: whole, even steps per
    period): over `n_periods` after `n_transient`. The exact model's orbit is mirror-symmetric
    over half a period, so its progression is 0; MuJoCo's is the contact's creep.
    """
    from . import SweepOptions, make_case, run_mujoco

    case = make_case({"h": h, "omega": omega})
    sections = run_mujoco([case], SweepOptions(n_transient, n_periods), contact=contact).sections[0]
    return float((sections[-1, 2] - sections[0, 2]) / n_periods)


#: The paper's rod length [m], at which `x_bound_m`'s floor is 0.1 mm.
PAPER_L_M = 0.3


def x_bound_m(x_range_m: float, l_m: float = PAPER_L_M) -> float:
    """max |x_mujoco - x_reference| allowed [m]: max(0.1 mm l / 0.3 m, 0.5 % of the x range),
    for a rod of `l_m` [m] (default the paper's 0.3 m: a floor of 0.1 mm).

    The floor is l / 3000, a length of the robot's own scale: where the exact engine's base is
    stuck (or barely moves), MuJoCo's soft friction still lets it creep. That creep is the
    friction constraint's regularised slip, a velocity of about the tangential demand (of
    order m l w^2 / (M + m), w the motion's rate) times the contact time constant tc, kept
    over a period of about 1 / w: per period about (w tc) l, and `resolving_contact` holds
    w tc below 0.015 for every robot. So, like `CREEP_BOUND_L` (in l per period), it scales
    with l: a 0.1 mm floor fixed whatever the robot's size would be l / 40000 on a 4 m rod
    and l / 100 on a 1 cm one.
    """
    return max(1e-4 * l_m / PAPER_L_M, 0.005 * x_range_m)


def closed_form_normal_force(traj: Trajectory) -> np.ndarray:
    """(n,) N = (M + m) g - m l (sin(theta) theta'' + cos(theta) theta'^2) [N] on `traj`'s own
    motion, theta'' from central differences of its theta' (second order in the sample step)."""
    p = traj.params
    theta_dd = np.gradient(traj.theta_dot, traj.t)
    return (p.M + p.m) * p.g - p.m * p.l * (np.sin(traj.theta) * theta_dd + np.cos(traj.theta) * traj.theta_dot**2)


@dataclass(frozen=True)
class Scenario:
    """One comparison: parameters, excitation (None: a free release), system and start angle [rad].

    A free release lasts `FREE_RELEASE_S`; an excited scenario a number of its periods."""

    name: str
    params: Params
    excitation: Excitation | None
    system: str = "viscoelastic"
    theta0: float = -math.pi / 3
    note: str = ""

    def duration(self, periods: float) -> float:
        """`periods` excitation periods [s] (`FREE_RELEASE_S` for a free release)."""
        return FREE_RELEASE_S if self.excitation is None else periods * self.excitation.period(self.params)

    def inputs(self) -> Callable[[float], tuple] | None:
        """The open-loop inputs t -> (u, theta_m, theta_m') of the excitation, or None."""
        ex, p = self.excitation, self.params
        return None if ex is None else (lambda t: ex.inputs(t, p))


def _scenarios() -> tuple[Scenario, ...]:
    p = Params.paper()
    return (
        Scenario("paper", p, Excitation(1.0, 1.7), note="Eq. 7 excitation at the paper's values"),
        Scenario("stick_mu0.3", p.replace(mu=0.3), Excitation(1.0, 1.7), note="stick-dominated"),
        Scenario("slip_mu0.001", p.replace(mu=0.001), Excitation(1.0, 1.7), note="slip-dominated"),
        Scenario(
            "large_swing_h2", p.replace(lambda_=40.0), Excitation(2.0, 1.7), note="large swing; M = 40 m keeps N > 0"
        ),
        Scenario("low_omega0.8", p, Excitation(1.0, 0.8), note="low frequency"),
        Scenario(
            "pdc_torque",
            p,
            Excitation(1.0, 1.7, mode="torque"),
            system="pdc",
            theta0=-2 * math.pi / 3,
            note="PDC baseline, torque excitation, theta0 = -2 pi / 3",
        ),
        Scenario("free_paper", p, None, note="free release at the paper's values"),
        Scenario(
            "free_low_damping",
            p.replace(**LOW_DAMPING),
            None,
            note="free release, mu = 0.035, k = 0.37 N m/rad, c = 0.0016 N m s/rad",
        ),
        Scenario("free_mu0.3", p.replace(mu=0.3), None, note="free release, mu = 0.3 (the base sticks)"),
    )


SCENARIOS = _scenarios()


@dataclass
class ScenarioResult:
    """Both engines' records and the summary numbers (`summary`, JSON-ready)."""

    scenario: Scenario
    mujoco: Trajectory
    reference: Trajectory
    reference_paper: Trajectory | None
    summary: dict = field(default_factory=dict)


def _stick_fraction(traj: Trajectory) -> float:
    return float(np.mean(traj.stick))


def check_settings(
    periods: float, scenarios: Sequence[Scenario] = SCENARIOS, contact: ContactSettings | None = None
) -> dict:
    """Build each scenario's MuJoCo model under `contact`, and check the run length.

    Returns:
        {scenario name: compiled model}.

    With no `contact`, each scenario gets `ContactSettings()` unless its robot is faster than
    the default step and contact resolve, or its base lighter than the paper's robot's
    (`engines.mujoco.time_scales.resolving_contact`: then a shorter contact time constant,
    step and friction time, a larger impratio; a robot beyond `MIN_TIMESTEP` is refused), and
    a robot whose start loads the floor so that it gives more than `MAX_FLOOR_GIVE_L` of the
    rod (`floor_give`) is refused.

    Raises:
        ValueError: periods not a positive number; a model that does not compile, or
            whose floor cannot carry the robot, under these settings; a run shorter than
            two MuJoCo steps.
    """
    checks.positive(periods=periods)
    models = {}
    for sc in scenarios:
        chosen = contact
        if contact is None:  # the step and contact time constant the robot's time scales need
            rate = 0.0 if sc.excitation is None else sc.excitation.omega * sc.params.omega_n
            chosen = resolving_contact(sc.params, sc.system, rate, where=f"scenario {sc.name}")
            _check_floor_give(sc, chosen)
        try:
            model = build_model(sc.params, sc.system, contact=chosen)
        except (RuntimeError, ValueError) as err:
            raise ValueError(f"scenario {sc.name}: MuJoCo cannot run these contact settings: {err}") from None
        steps = sc.duration(periods) / model.opt.timestep
        if steps < 2:
            raise ValueError(
                f"scenario {sc.name}: {periods!r} periods ({sc.duration(periods):.4g} s) are fewer than "
                f"two MuJoCo steps of {model.opt.timestep!r} s"
            )
        models[sc.name] = model
    return models


def _check_floor_give(sc: Scenario, contact: ContactSettings) -> None:
    """Refuse `sc` where MuJoCo's floor gives more than `MAX_FLOOR_GIVE_L` of the rod under
    the start's load (`engines.mujoco.time_scales.floor_give`)."""
    inputs = sc.inputs()
    give = floor_give(sc.params, contact, sc.theta0, (0.0, 0.0, 0.0) if inputs is None else inputs(0.0), sc.system)
    if give > MAX_FLOOR_GIVE_L * sc.params.l:
        raise ValueError(
            f"scenario {sc.name}: under the start's load MuJoCo's floor gives {give / sc.params.l:.3g} of the "
            f"rod's length, beyond {MAX_FLOOR_GIVE_L:g}: its base moves the pivot and theta would miss the "
            "exact engine's by about 1 rad x that (a base far lighter than the ball, snapped by a stiff "
            "joint); run it on the exact engine"
        )


def run_scenario(
    sc: Scenario, periods: float = 10, contact: ContactSettings | None = None, model: mujoco.MjModel | None = None
) -> ScenarioResult:
    """Run `sc` for `periods` excitation periods (a free release: `FREE_RELEASE_S`) on MuJoCo and
    on the reference (both normal-force variants).

    `contact` replaces the model's default `ContactSettings` (to measure other choices);
    `model` is the scenario's model already built under them (by `check_settings`).

    Raises:
        ValueError: see `check_settings`; `pd_mujoco.engines.mujoco.run.SimulationDiverged` (a
            ValueError) if MuJoCo diverges, its message prefixed with the scenario.
    """
    if model is None:
        model = check_settings(periods, (sc,), contact)[sc.name]
    p, ex = sc.params, sc.excitation
    duration = sc.duration(periods)
    inputs = sc.inputs()
    try:
        mj = simulate_mujoco(
            RunSetup(p, duration=duration, system=sc.system, start=(sc.theta0, 0.0, 0.0, 0.0)),
            inputs=inputs,
            model=model,
        )
    except ValueError as err:
        raise ValueError(f"scenario {sc.name}: {err}") from None
    dt = float(mj.t[1] - mj.t[0])
    ref = simulate_reference(
        RunSetup(p, duration=duration, system=sc.system, start=(sc.theta0, 0.0, 0.0, 0.0)), inputs=inputs, sample_dt=dt
    )
    n = min(len(mj), len(ref))
    theta_err = float(np.max(np.abs(mj.theta[:n] - ref.theta[:n])))
    x_err = float(np.max(np.abs(mj.x[:n] - ref.x[:n])))
    x_range = float(np.ptp(ref.x))
    lost_floor = int(np.sum((mj.normal_force[:n] <= 0) & (ref.normal_force[:n] > 0)))
    n_err = np.abs(mj.normal_force - closed_form_normal_force(mj))[1:-1]  # one-sided differences at the ends
    e_mj, e_ref = energy_audit(mj), energy_audit(ref)
    summary = {
        "system": sc.system,
        "note": sc.note,
        "params": p.as_dict(),
        "excitation": None if ex is None else {"h": ex.h, "omega": ex.omega, "mode": ex.mode},
        "theta0_rad": sc.theta0,
        "duration_s": duration,
        "periods": periods,
        "max_abs_theta_err_rad": theta_err,
        "max_abs_x_err_m": x_err,
        "x_range_m": x_range,
        "x_err_bound_m": x_bound_m(x_range, p.l),
        "final_x_mujoco_m": float(mj.x[-1]),
        "final_x_reference_m": float(ref.x[-1]),
        "steps_off_floor_mujoco": lost_floor,
        "min_normal_force_mujoco_N": float(mj.normal_force.min()),
        "min_normal_force_reference_N": float(ref.normal_force.min()),
        "normal_force_err_closed_form_p99_N": float(np.percentile(n_err, 99)),
        "normal_force_err_closed_form_max_N": float(n_err.max()),
        "stick_fraction_mujoco": _stick_fraction(mj),
        "stick_fraction_reference": _stick_fraction(ref),
        "liftoff_mujoco": mj.liftoff_summary(),
        "reference_switches": int(ref.switch_times.size),
        "energy_residual_mujoco_J": e_mj.residual_J,
        "energy_residual_reference_J": e_ref.residual_J,
        "actuator_work_J": e_ref.actuator_work_J,
        "passed": bool(theta_err <= THETA_BOUND_RAD and x_err <= x_bound_m(x_range, p.l) and lost_floor == 0),
    }
    try:
        ref_paper = simulate_reference(
            RunSetup(
                p,
                duration=duration,
                system=sc.system,
                normal_force="paper",
                engine="exact",
                start=(sc.theta0, 0.0, 0.0, 0.0),
            ),
            inputs=inputs,
            sample_dt=dt,
        )
        summary["paper_variant"] = {
            "final_x_reference_m": float(ref_paper.x[-1]),
            "max_abs_theta_diff_rad": float(np.max(np.abs(ref_paper.theta - ref.theta))),
            "max_abs_x_diff_m": float(np.max(np.abs(ref_paper.x - ref.x))),
        }
    except NegativeNormalForce as exc:
        ref_paper = None
        summary["paper_variant"] = {"error": str(exc)}
    return ScenarioResult(sc, mj, ref, ref_paper, summary)


def plot_crossval(results: list[ScenarioResult], path: str | Path) -> None:
    """One row per scenario: theta and x of both engines overlaid, and their errors, each
    over its bound (theta: `THETA_BOUND_RAD`; x: `x_bound_m` of the reference's x range), so
    the dashed lines at +-1 are the pass/fail bounds (PNG)."""

    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(results), 3, figsize=(15, 2.6 * len(results)), squeeze=False)
    for row, res in zip(axes, results):
        mj, ref = res.mujoco, res.reference
        n = min(len(mj), len(ref))
        t = ref.t[:n]
        row[0].plot(t, ref.theta[:n], label="reference")
        row[0].plot(t, mj.theta[:n], "--", label="MuJoCo")
        row[0].set_ylabel(f"{res.scenario.name}\ntheta [rad]")
        row[1].plot(t, 1e3 * ref.x[:n], label="reference")
        row[1].plot(t, 1e3 * mj.x[:n], "--", label="MuJoCo")
        if res.reference_paper is not None:
            row[1].plot(t, 1e3 * res.reference_paper.x[:n], ":", label="reference, paper N")
        row[1].set_ylabel("x [mm]")
        x_bound = x_bound_m(float(np.ptp(ref.x)), ref.params.l)  # each error over its own bound: +-1 is the bound
        row[2].plot(t, (mj.theta[:n] - ref.theta[:n]) / THETA_BOUND_RAD, label=f"theta err / {THETA_BOUND_RAD:g} rad")
        row[2].plot(t, (mj.x[:n] - ref.x[:n]) / x_bound, label=f"x err / {1e3 * x_bound:.3g} mm")
        for bound in (1.0, -1.0):
            row[2].axhline(bound, color="k", lw=0.8, ls="--", label="the bound" if bound > 0 else None)
        row[2].set_ylim(-1.25, 1.25)
        row[2].set_ylabel("(MuJoCo - reference) / bound")
        for ax in row:
            ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=7)
    axes[0][1].legend(fontsize=7)
    axes[0][2].legend(fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    fig.tight_layout()
    atomic_write(path, lambda tmp: fig.savefig(tmp, format="png", dpi=90))
    plt.close(fig)
