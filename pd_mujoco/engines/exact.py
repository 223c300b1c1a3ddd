"""The reference ODE: SPEC.md's equations with exact Coulomb stick-slip, integrated by scipy.

The robot is integrated piecewise, one contact mode per segment:

- **slip** (direction s = +1 or -1): Eq. 3 and Eq. 4 with F = -mu N s, a 2 x 2 linear
  system in (theta'', x'') (N depends on theta'' and so does the friction);
- **stick**: x'' = 0, theta'' from Eq. 3 alone, F = -D with the drive
  D = m l (cos(theta) theta'' - sin(theta) theta'^2).

A segment ends at a located event (`scipy.integrate.solve_ivp`, DOP853, root-found by
Brent's method to a few ulp): in slip, the base velocity reaching zero; in stick, the
drive reaching +-mu N; in either, the normal force reaching zero. At a slip end the new
mode is decided from the stick accelerations: the base sticks if |D| <= mu N, else it slips
on in the direction of D (through zero velocity, e.g. a reversal). A slip that ends and
restarts in one instant is therefore one decision, not a loop; a run of more than
`_MAX_INSTANT_SWITCHES` zero-length segments in a row (which consistent Coulomb friction
cannot produce) raises `RuntimeError` rather than spin. `sgn` is never smoothed. With
mu = 0 there is no friction and no mode to switch. An integration DOP853 cannot carry on (its
step shrank below the floating-point spacing of t: inputs or a robot that change faster than
any step resolves) raises `IntegrationFailed`, a `ValueError` naming the time and the reason.

Normal force, SPEC "Friction": `"newtonian"` (default, what MuJoCo computes) or `"paper"`
(Eq. 4/7 as printed: minus sin(theta) [k (theta - theta_m) + c (theta' - theta_m')] / l).
A normal force that reaches zero (the base would leave the floor) raises
`NegativeNormalForce`, a `ValueError` whose message gives the time.

Non-dimensional form (Eq. 7) from the same source: Eq. 7 *is* Eq. 3-4 with m = l = g = 1,
M = lambda, k = rho, c = nu (divide Eq. 3 by m g l and Eq. 4 by m g, tau = omega_n t,
X = x / l). `simulate_reference_nondimensional` therefore runs the one right-hand side on
those unit parameters, in tau, X and u / (m g l); `dimensionalize` maps its record back.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
from scipy.integrate import solve_ivp

from .. import checks
from ..params import SYSTEMS, Nondimensional, Params
from ..trajectory import State, Trajectory
from .stick_slip import SLIP, STICK, Equations, make_inputs

if TYPE_CHECKING:
    from .setup import RunSetup

__all__ = [
    "simulate_reference",
    "simulate_reference_nondimensional",
    "dimensionalize",
    "unit_params",
    "NegativeNormalForce",
    "IntegrationFailed",
    "NORMAL_FORCES",
]

NORMAL_FORCES = ("newtonian", "paper")
#: Zero-length segments in a row tolerated before the run is declared inconsistent.
_MAX_INSTANT_SWITCHES = 6
#: Relative length of a final sliver of the run that is not integrated (a few ulp).
_END_SLIVER = 1e-14


class NegativeNormalForce(ValueError):
    """The floor would have to pull the base down (N < 0): the model no longer applies.

    Attributes:
        time: the instant N reached zero [s] (or [tau] in a non-dimensional run).
    """

    def __init__(self, time: float, unit: str = "s"):
        self.time = time
        super().__init__(f"normal force reached zero at t = {time:.12g} {unit}: the base leaves the floor")


class IntegrationFailed(ValueError):
    """DOP853 could not carry the run on (e.g. "Required step size is less than spacing
    between numbers."): the inputs or the robot change faster than any step can resolve.

    Attributes:
        time: the instant the integrator stopped [s] (or [tau] in a non-dimensional run).
    """

    def __init__(self, time: float, unit: str, reason: str):
        self.time = time
        super().__init__(
            f"the exact engine cannot integrate past t = {time:.12g} {unit}: {reason.rstrip('.')} "
            "(the inputs or the robot change faster than any step resolves; smooth the inputs "
            "or bring the parameters nearer the paper's)"
        )


# --- the integration -----------------------------------------------------------------------


def _check_common(params, duration, system, normal_force, sample_dt, rtol, atol, state0):
    if not isinstance(params, Params):
        raise ValueError(f"params must be a pd_mujoco.Params, got {type(params).__name__}")
    if system not in SYSTEMS:
        raise ValueError(f"system must be one of {SYSTEMS}, got {system!r}")
    if normal_force not in NORMAL_FORCES:
        raise ValueError(f"normal_force must be one of {NORMAL_FORCES}, got {normal_force!r}")
    duration = checks.non_negative(duration=duration)
    sample_dt, _, _ = checks.positive(sample_dt=sample_dt, rtol=rtol, atol=atol)
    state0 = checks.finite(**dict(zip(("theta0", "theta_dot0", "x0", "x_dot0"), state0)))
    return duration, sample_dt, state0


def _sample_row(t, y, r, mode) -> tuple:
    """One row of the sampled record: t, the state y (4,), the evaluation r's u, theta_m,
    theta_m', N and friction, and whether the base sticks."""
    return (t, y[0], y[1], y[2], y[3], r.u, r.theta_m, r.theta_m_dot, r.normal, r.friction, mode == STICK)


def _integrate(eq: Equations, duration, sample_dt, y0, rtol, atol, unit: str):
    """Integrate mode by mode; returns (t (n,), rows (n, 11), switch_times (k,), events): events
    is a list of (t, kind, mode, s, *y) tuples, one per located event (kind "stop" or "break")."""
    n_samples = int(round(duration / sample_dt))
    # t_grid and rows (12 floats a row), and the Trajectory's bool stick column
    checks.check_memory(
        (n_samples + 1) * (12 * 8 + 1),
        f"a {duration:g} {unit} reference run recording {n_samples + 1:.4g} rows ({sample_dt:g} {unit} apart)",
        "shorten it or raise sample_dt",
    )
    t_grid = np.arange(n_samples + 1) * sample_dt
    t_end = max(duration, float(t_grid[-1]))
    y = np.array(y0, dtype=float)
    t = 0.0
    if y[3] != 0.0:
        mode, s = SLIP, math.copysign(1.0, y[3])
    else:
        mode, s = eq.mode_at_rest(t, y)
    if mode == STICK:
        y[3] = 0.0
    rows = np.zeros((t_grid.size, 11))
    switches: list[float] = []
    events: list[tuple] = []
    filled = 0
    instant = 0
    max_step = max(10 * sample_dt, 1e-3 * max(t_end, 1.0))
    while True:
        if eq.evaluate(t, y, mode, s).normal <= 0:
            raise NegativeNormalForce(t, unit)
        # A zero duration, or an event at (or within rounding of) the end: nothing can move
        # in the remaining sliver, and resolving a switch there (e.g. at a jump of the
        # inputs exactly at t_end) would only chatter.
        if t >= t_end - _END_SLIVER * max(1.0, t_end):
            r = eq.evaluate(t, y, mode, s)  # nothing moves in the sliver: one evaluation serves every sample
            for i in range(filled, t_grid.size):
                rows[i] = _sample_row(t_grid[i], y, r, mode)
            break
        evs = eq.events(mode, s, t, y)
        sol = solve_ivp(
            eq.rhs(mode, s),
            (t, t_end),
            y,
            method="DOP853",
            rtol=rtol,
            atol=atol,
            events=[fn for fn, _ in evs],
            dense_output=True,
            max_step=max_step,
        )
        if sol.status == -1:
            raise IntegrationFailed(float(sol.t[-1]), unit, sol.message)
        t_stop = float(sol.t[-1])
        # Samples in [t, t_stop) belong to this segment (the last one also takes t_end).
        last = t_stop >= t_end
        upto = int(np.searchsorted(t_grid, t_stop, side="right" if last else "left"))
        for i in range(filled, upto):
            ti = float(t_grid[i])
            yi = sol.sol(ti) if ti != t else y
            if mode == STICK:
                yi = np.array([yi[0], yi[1], y[2], 0.0])
            rows[i] = _sample_row(ti, yi, eq.evaluate(ti, yi, mode, s), mode)
        filled = max(filled, upto)
        if last and sol.status == 0:
            break
        kind = next(k for (fn, k), te in zip(evs, sol.t_events) if te.size)
        y = np.array(sol.y_events[[te.size > 0 for te in sol.t_events].index(True)][0], dtype=float)
        if kind == "normal":
            raise NegativeNormalForce(t_stop, unit)
        instant = instant + 1 if t_stop == t else 0
        if instant > _MAX_INSTANT_SWITCHES:
            raise RuntimeError(
                f"stick-slip switching does not settle at t = {t_stop!r} {unit} "
                f"({instant} zero-length segments in a row)"
            )
        t = t_stop
        events.append((t, kind, mode, s, *y))
        if kind == "stop":
            y[3] = 0.0
            new_mode, new_s = eq.mode_at_rest(t, y)
        else:  # stick -> slip, along the drive at the break
            drive = eq.evaluate(t, y, STICK, 0.0).drive
            new_mode, new_s = SLIP, (1.0 if drive >= 0 else -1.0)
        if new_mode != mode or new_s != s:
            switches.append(t)
        mode, s = new_mode, new_s
        if mode == STICK:
            y[3] = 0.0
    return t_grid, rows, np.array(switches), events


def simulate_reference(
    setup: RunSetup,
    *,
    inputs: Callable[[float], tuple] | None = None,
    torque_law: Callable[[State], float] | None = None,
    sample_dt: float | None = None,
    rtol: float = 1e-10,
    atol: float = 1e-12,
) -> Trajectory:
    """Integrate SPEC's Eq. 3-4 with exact Coulomb stick-slip and record a `Trajectory`.

    Args:
        setup: the run's `pd_mujoco.engines.setup.RunSetup`: params (SI; for system "pdc"
            k and c are taken as 0), system, start state (default: theta = -pi/3 at rest),
            duration [s], normal_force ("newtonian" or "paper", see the module docstring).
        inputs: open-loop inputs: a callable t [s] -> (u [N m], theta_m [rad],
            theta_m_dot [rad/s]), or a pair (t_samples (n,) [s], values (n, 3)) interpolated
            linearly (the samples must cover [0, duration]); zero if None.
        torque_law: closed-loop torque State -> u [N m], evaluated continuously along the
            ODE and added to the inputs' u; `State.stick` is the current contact mode (the
            stick-to-slip test uses the torque of the stick mode).
        sample_dt: recording interval [s]; rows at t = i * sample_dt. None: the setup's
            timestep (MuJoCo's step, so that the two records share their rows).
        rtol, atol: DOP853 tolerances.

    Returns:
        `Trajectory` (engine "exact") with round(duration / sample_dt) + 1 rows; u and
        theta_m columns are the inputs actually applied (incl. the law's torque);
        `switch_times` are the stick/slip switch instants [s]; info["normal_force"] names
        the variant; info["events"] lists every located event as (t [s], kind ("stop": the
        base velocity reached zero in slip, "break": the drive reached mu N in stick), the
        mode and slip direction before it, theta, theta', x, x' at the event, x' before it
        was zeroed).

    Raises:
        ValueError: a bad argument, naming it; `NegativeNormalForce` if the base would lift;
            `IntegrationFailed` if DOP853 cannot carry the run on.
        RuntimeError: the switching did not settle.
    """
    dt = setup.timestep if sample_dt is None else sample_dt
    common = (setup.params, setup.duration_of(), setup.system, setup.normal_force, dt, rtol, atol, setup.start_of())
    duration, sample_dt, state0 = _check_common(*common)
    p = setup.system_params
    eq = Equations(p, setup.normal_force, make_inputs(inputs, duration), torque_law)
    t, rows, switches, events = _integrate(eq, duration, sample_dt, state0, rtol, atol, "s")
    return _record(rows, p, setup.system, switches, {"normal_force": setup.normal_force, "events": events})


def unit_params(nd: Nondimensional) -> Params:
    """The Eq. 7 system as a `Params`: m = l = g = 1, M = lambda, k = rho, c = nu, mu."""
    return Params(M=nd.lambda_, m=1.0, l=1.0, g=1.0, mu=nd.mu, k=nd.rho, c=nd.nu)


def simulate_reference_nondimensional(
    nd: Nondimensional,
    duration_tau: float,
    *,
    system: str = "viscoelastic",
    inputs: Callable[[float], tuple] | None = None,
    theta0: float = -math.pi / 3,
    theta_tau0: float = 0.0,
    X0: float = 0.0,
    X_tau0: float = 0.0,
    normal_force: str = "newtonian",
    sample_dtau: float = 5e-3,
    rtol: float = 1e-10,
    atol: float = 1e-12,
) -> Trajectory:
    """Integrate Eq. 7 (non-dimensional) with the same equations, in tau, X = x / l.

    Args:
        nd: the Eq. 6 groups (`Params.nondimensional()`); only lambda_, rho, nu, mu are used.
        duration_tau: non-dimensional duration tau = omega_n t, >= 0.
        inputs: tau -> (u / (m g l), theta_m [rad], d theta_m / d tau), or sampled in tau.
        theta0, theta_tau0, X0, X_tau0: initial state in non-dimensional units.
        normal_force, rtol, atol: as `simulate_reference`.
        sample_dtau: recording interval in tau.

    Returns:
        A `Trajectory` in non-dimensional units (t is tau, x is X, u is u / (m g l), forces
        are over m g), params = `unit_params(nd)`, info["units"] = "nondimensional".
    """
    if not isinstance(nd, Nondimensional):
        raise ValueError(f"nd must be a pd_mujoco.params.Nondimensional, got {type(nd).__name__}")
    p = unit_params(nd)
    duration, sample_dt, state0 = _check_common(
        p, duration_tau, system, normal_force, sample_dtau, rtol, atol, (theta0, theta_tau0, X0, X_tau0)
    )
    p = p.for_system(system)
    eq = Equations(p, normal_force, make_inputs(inputs, duration), None)
    t, rows, switches, events = _integrate(eq, duration, sample_dt, state0, rtol, atol, "tau")
    return _record(
        rows, p, system, switches, {"normal_force": normal_force, "units": "nondimensional", "events": events}
    )


def dimensionalize(traj: Trajectory, params: Params) -> Trajectory:
    """Map a non-dimensional record back to SI at `params` (t = tau / omega_n, x = X l, ...)."""
    nd = params.nondimensional()
    tq, fN = nd.torque_Nm, nd.force_N
    p = params.for_system(traj.system)
    info = {k: v for k, v in traj.info.items() if k not in ("units", "events")}
    theta, theta_dot, x, x_dot = nd.state_to_si(traj.theta, traj.theta_dot, traj.x, traj.x_dot)
    return Trajectory(
        t=nd.time_to_si(traj.t),
        theta=theta,
        theta_dot=theta_dot,
        x=x,
        x_dot=x_dot,
        u=traj.u * tq,
        theta_m=traj.theta_m,
        theta_m_dot=nd.rate_to_si(traj.theta_m_dot),
        normal_force=traj.normal_force * fN,
        friction=traj.friction * fN,
        stick=traj.stick,
        params=p,
        system=traj.system,
        engine=traj.engine,
        switch_times=nd.time_to_si(traj.switch_times),
        info=info,
    )


def _record(rows, p, system, switches, info) -> Trajectory:
    return Trajectory.from_array(rows, p, system=system, engine="exact", switch_times=switches, info=info)
