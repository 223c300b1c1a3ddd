"""The fast gait evaluator: a gait run from rest into its periodic steady state, with exact
Coulomb stick-slip.

`evaluate(gait, params)` returns a `GaitResult` for one gait of one design
(`pd_mujoco.targets.gait`), with the newtonian normal force: the settled cycle's figures (distance
per cycle, speed, peak motor torque, energy, cost of transport, smallest normal force, ...,
its start state), the cycle-to-cycle map's multipliers there, and the run from rest that
reaches it (cycles to settle; peak torque, least N, largest |theta| and motor speed over
every cycle of it; the mean speed over its first `from_rest_cycles` cycles, the start-up
distance lost, and those cycles' distances and peak torques). The friction coefficient is
params.mu: `params.replace(mu=0.8 * params.mu)` evaluates on a more slippery floor.

**Prescribed theta(t) (pdc, viscoelastic).** The base's motion depends on theta(t) alone
(SPEC), and with theta(t) known in closed form it is itself closed form between the
stick-slip switches. The pendulum's drive on the base and the normal force are time
derivatives,

    D = m l (cos(theta) theta'' - sin(theta) theta'^2) = m l d/dt [cos(theta) theta']
    N = (M + m) g - m l d/dt [sin(theta) theta'],

so in slip (direction s) from an anchor (t_a, v_a, x_a), (M + m) x'' = D - mu s N
integrates to

    (M + m) (v - v_a) = m l [cos(theta) theta']_a^t - mu s ((M + m) g (t - t_a) - m l [sin(theta) theta']_a^t)
    (M + m) (x - x_a - v_a dt) = m l ([sin(theta)]_a^t - cos(theta_a) theta'_a dt)
                                 - mu s ((M + m) g dt^2 / 2 + m l [cos(theta)]_a^t + m l sin(theta_a) theta'_a dt)

with dt = t - t_a. In stick x'' = 0 while |D| <= mu N (SPEC Eq. 1). The switches (slip
velocity reaching zero, |D| reaching mu N) are bracketed on a grid of about `grid` points
per cycle, split at the curve's piece boundaries (where the eq8 acceleration jumps), and
found by Illinois regula falsi on these closed forms to ~1e-13 s. The motor torque is
Eq. 3 solved for u: u = m l^2 theta'' - m l cos(theta) x'' - m g l sin(theta)
(+ k theta + c theta' for the parallel joint), evaluated at every grid point and on both
sides of every switch (x'' jumps there); energy and positive work are trapezoidal over
those points. A cycle's end velocity is the next cycle's start: cycles repeat from rest
until the base's velocity at the cycle start repeats to `velocity_tol` (1e-9 m/s), which
for an eq8 gait that ends at rest is after one cycle. The cycle map v0 -> v_end is one-
dimensional, and its derivative is carried along exactly: 1 through a slip (x'' does not
depend on v), times a_after / a_before at every stop that slips on (the stop time moves),
0 once the base sticks (its later motion is fixed by theta(t) alone).

**Series-elastic (theta_m(t) prescribed).** theta(t) follows the dynamics, so the Eq. 7
system is integrated by the analysis kernel's RK4 step with the switches located inside
the step (`pd_mujoco.engines.kernel.step_forced`) driven by the gait's schedule, cycle
after cycle from rest until the state at the cycle start (theta, theta', x') repeats to the
same tolerances (1e-9 in rad, rad/s and m/s), or `max_cycles` is reached (then `converged`
is False). The step grid is fixed per evaluation and the same every cycle: each smooth
piece of the schedule split evenly (`schedule_grid`: no step straddles a jump of
theta_m'', at least `SERIES_MIN_PER_PIECE` steps per piece), about `steps` per cycle and
at most `SERIES_MAX_DTAU` apart; the schedule is sampled on it once. Peaks of |torque|,
|theta| and |theta_m'| are the maxima of cubic Hermite interpolants (samples and slopes),
the least N that of a parabola through three samples. Error control: from the settled
start state one cycle is run on the grid of half the steps; if its distance or peak
torque differs from the settled cycle's by more than `SERIES_STEP_TOL` (of the base's
travel, or of the peak), the steps double and the run is repeated. That half-step cycle and
three more from perturbed start states give the cycle map's Jacobian (forward
differences), whose largest |eigenvalue| is the dominant multiplier. The motor torque is
the joint's, k (theta_m - theta) + c (theta_m' - theta'), the motor speed theta_m'.

Held to the exact reference (`simulate_reference`) by tests/design/test_gait_eval.py: the settled
cycle from the settled start state on random gaits of every design and family (0.1 % in
distance and peak torque, and it returns to that start state), the first cycles from
rest of gaits with a start-up transient (0.1 % per cycle), and at another friction; the
multipliers against finite differences of the cycle map and the settling rate."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from ..motor import Motor
from ..params import Params
from ..targets.curves import TABLE_PERIOD, curve_point
from ..targets.gait import Gait, design_params
from . import cycles as C
from .cycles import (
    _NF,
    _NR,
    HIST_DIST,
    HIST_PEAK_U,
    MAX_CYCLES,
    MECH_C,
    MECH_G,
    MECH_INV_W0,
    MECH_JR,
    MECH_K,
    MECH_MGL,
    MECH_ML,
    MECH_ML2,
    MECH_MTOT,
    MECH_MU,
    MECH_WEIGHT,
    NMECH,
    VELOCITY_TOL,
    prescribed_run,
)
from .series_eval import series_run

__all__ = [
    "GaitResult",
    "evaluate",
    "evaluate_table",
    "observed_contraction",
    "cycles_to_settle",
    "DEFAULT_GRID",
    "DEFAULT_STEPS",
    "FROM_REST_CYCLES",
    "OBSERVED_FLOOR",
    "SETTLED_SHARE",
    "mechanics",
]


#: Grid points per cycle of the prescribed-theta evaluator (switches are located between them).
DEFAULT_GRID = 512


#: RK4 steps per cycle the series evaluator starts from (at most SERIES_MAX_DTAU apart).
DEFAULT_STEPS = 192


#: Cycles from rest of the from-rest figures.
FROM_REST_CYCLES = 10


#: The run from rest stops, and the observed contraction ignores it, once it is within this
#: share of its start distance from the fixed point (the cycles after it lie between the
#: last one run and the settled one, within 1 %).
OBSERVED_FLOOR = 1e-2


#: "Settled" for `cycles_to_settle`: every later cycle's distance within this share of the
#: settled distance per cycle.
SETTLED_SHARE = 0.01


def observed_contraction(errors: np.ndarray) -> float:
    """The contraction observed on an approach: errors (n + 1,) = |s_j - s*| at cycle starts
    j = 0..n (s_0 the start from rest; series: the Euclidean norm of (theta, theta', X') in
    Eq. 7's units) -> max over j >= 1 of ((e_j - f)+ / e_0)^(1/j), with f = `OBSERVED_FLOOR`
    e_0: the least c with e_j <= c^j e_0 on the approach above the floor. Continuous in the
    errors (a term fades out as it nears the floor); 0 for e_0 = 0."""
    e = np.asarray(errors, dtype=float)
    if e.size < 2 or not e[0] > 0:
        return 0.0
    above = np.maximum(e[1:] - OBSERVED_FLOOR * e[0], 0.0) / e[0]
    return float(np.max(above ** (1.0 / np.arange(1, e.size))))


def cycles_to_settle(distances: np.ndarray, settled: float, share: float = SETTLED_SHARE) -> int:
    """The first cycle (1-based) from which every cycle's distance [m] is within `share` of
    the settled distance per cycle: len(distances) + 1 if the last one is not."""
    d = np.asarray(distances, dtype=float)
    off = np.nonzero(np.abs(d - settled) > share * abs(settled))[0]
    return 1 if off.size == 0 else int(off[-1]) + 2


def mechanics(params: Params, design: str, motor: Motor | None = None) -> np.ndarray:
    """(NMECH,) the `cycles.MECH_*` record [M + m, m l, m l^2, m g l, mu, g, k, c, (M + m) g,
    1 / w0, J_r] of a design (SI); mu is params.mu (so `params.replace(mu=...)` evaluates on
    another floor); 1 / w0 the motor's inverse no-load speed and J_r its reflected rotor
    inertia (0 both without a motor)."""
    p = design_params(params, design)
    Mt = p.M + p.m
    mech = np.empty(NMECH)
    mech[MECH_MTOT], mech[MECH_ML], mech[MECH_ML2], mech[MECH_MGL] = Mt, p.m * p.l, p.m * p.l**2, p.m * p.g * p.l
    mech[MECH_MU], mech[MECH_G], mech[MECH_K], mech[MECH_C], mech[MECH_WEIGHT] = p.mu, p.g, p.k, p.c, Mt * p.g
    mech[MECH_INV_W0] = 0.0 if motor is None else motor.inverse_no_load_speed
    mech[MECH_JR] = 0.0 if motor is None else motor.rotor_inertia_kg_m2
    return mech


@dataclass(frozen=True)
class GaitResult:
    """One gait run from rest into its periodic steady state (SI units).

    The settled cycle (the last one run):
        speed_m_per_s: mean speed, distance per cycle / period.
        distance_per_cycle_m: distance per cycle [m].
        period_s: the gait's period [s].
        peak_torque_Nm: max |motor torque| (u, or the series joint's torque).
        energy_per_cycle_J: integral |motor torque x motor speed| dt.
        positive_work_J: integral max(motor torque x motor speed, 0) dt.
        cost_of_transport: energy / ((M + m) g distance) [-]; inf if distance <= 0.
        min_normal_force_N: smallest N (< 0: the base would leave the floor).
        max_abs_theta_rad: largest |theta|.
        peak_motor_speed_rad_per_s: max |theta'| (pdc, viscoelastic) or |theta_m'| (series).
        backward_slide_m: distance slid backwards within the cycle (>= 0).
        min_base_velocity_m_per_s: smallest base velocity (< 0: it slid back).
        stick_fraction: share of the cycle the base sticks.
        switches: stick-slip switches in the cycle.
        start_state: the settled start state (theta [rad], theta' [rad/s], x' [m/s]) at the
            settled cycle's start (t = 0 of the gait's curve).
        velocity_multiplier: d x'_{n+1} / d x'_n, the cycle-to-cycle map's derivative for the
            base velocity at the settled cycle [-] (signed; 0 when the base sticks in the cycle).
        dominant_multiplier: the spectral radius of the cycle map's Jacobian at its fixed
            point [-]: of the map x' -> x' (= |velocity_multiplier|) for pdc / viscoelastic,
            of the map (theta, theta', x') for series. < 1: the settled cycle attracts
            locally (a stick in the cycle makes it 0, however slowly the map contracts
            farther away).
        observed_contraction: the contraction seen on the approach from rest
            (`observed_contraction`): the least c with |s_j - s*| <= c^j |s_0 - s*| [-].
        stability: the larger of the two, what feasibility decides on [-].
    The run from rest (t = 0 at rest at the curve's start angle; cycles past those run
    repeat the settled cycle):
        converged: whether the fixed point of the cycle map was found (to
            `cycles.FIXED_POINT_TOL`; series: the start state repeats to the tolerances).
        cycles: cycles run from rest before the start state stopped changing (to 1e-9) or
            the cap was reached: a figure, not a rule.
        cycles_to_99: the first cycle from which every cycle's distance is within 1 % of the
            settled distance per cycle (`cycles_to_settle`).
        from_rest_peak_torque_Nm: max |motor torque| over every cycle from rest through the
            settled cycle; from_rest_min_normal_force_N [N], from_rest_max_abs_theta_rad
            [rad], from_rest_peak_motor_speed_rad_per_s [rad/s]: the same for N, |theta| and
            the motor speed.
        from_rest_stall_torque_Nm: the stall torque a motor on its torque-speed line needs
            for every point of the run (max |u| / (1 - |w| / w0); = the peak torque without
            a motor) [N m].
        from_rest_peak_torque_rate_Nm_per_s: max |du/dt| over the run's smooth stretches
            (between a curve's acceleration jumps and the stick-slip switches) [N m/s].
        from_rest_cycles: K, the cycles of the from-rest figures below.
        from_rest_speed_m_per_s: distance covered in the first K cycles from rest / (K period).
        startup_loss_m: K x distance_per_cycle_m - the distance covered in those K cycles [m].
        cycle_distances_m: (K,) distance of each of the first K cycles from rest [m].
        cycle_peak_torques_Nm: (K,) peak |motor torque| of each of them [N m].
        steps_per_cycle: RK4 steps per cycle the series error control settled on (the grid
            for pdc / viscoelastic).
    """

    speed_m_per_s: float
    distance_per_cycle_m: float
    period_s: float
    peak_torque_Nm: float
    energy_per_cycle_J: float
    positive_work_J: float
    cost_of_transport: float
    min_normal_force_N: float
    max_abs_theta_rad: float
    peak_motor_speed_rad_per_s: float
    backward_slide_m: float
    min_base_velocity_m_per_s: float
    stick_fraction: float
    switches: int
    converged: bool
    cycles: int
    start_state: tuple
    velocity_multiplier: float
    dominant_multiplier: float
    observed_contraction: float
    stability: float
    cycles_to_99: int
    from_rest_peak_torque_Nm: float
    from_rest_min_normal_force_N: float
    from_rest_max_abs_theta_rad: float
    from_rest_peak_motor_speed_rad_per_s: float
    from_rest_stall_torque_Nm: float
    from_rest_peak_torque_rate_Nm_per_s: float
    from_rest_cycles: int
    from_rest_speed_m_per_s: float
    startup_loss_m: float
    cycle_distances_m: tuple
    cycle_peak_torques_Nm: tuple
    steps_per_cycle: int

    def as_dict(self) -> dict:
        """Strict-JSON dict: tuples become lists; a non-finite number (an infinite cost of
        transport, the figures of a run that blew up) becomes None."""

        def clean(v):
            if isinstance(v, (list, tuple)):
                return [clean(w) for w in v]
            return None if isinstance(v, float) and not math.isfinite(v) else v

        return {k: clean(v) for k, v in asdict(self).items()}


def _result(res, ext, hist, period, start, run, weight, multipliers, errors, from_rest_cycles, steps) -> GaitResult:
    """A GaitResult from the SI figures: res (`_NR`,) of the settled cycle, ext (`_NF`,) over
    the run, hist (>= cycles run, 2) of its cycles, run = (cycles run, fixed point found),
    errors (cycles run + 1, c) the approach's distances from the fixed point."""
    cycles, converged = run
    d = float(res[C._R_DIST])
    e = float(res[C._R_ENERGY])
    k = int(from_rest_cycles)
    ran = min(int(cycles), k)
    dist = [float(v) for v in hist[:ran, HIST_DIST]] + [d] * (k - ran)
    peaks = [float(v) for v in hist[:ran, HIST_PEAK_U]] + [float(res[C._R_PEAK_U])] * (k - ran)
    covered = math.fsum(dist)
    contraction = observed_contraction(errors) if converged else math.inf
    spectral = float(multipliers[1])
    return GaitResult(
        speed_m_per_s=d / period,
        distance_per_cycle_m=d,
        period_s=period,
        peak_torque_Nm=float(res[C._R_PEAK_U]),
        energy_per_cycle_J=e,
        positive_work_J=float(res[C._R_POSWORK]),
        cost_of_transport=e / (weight * d) if d > 0 else math.inf,
        min_normal_force_N=float(res[C._R_MIN_N]),
        max_abs_theta_rad=float(res[C._R_MAX_TH]),
        peak_motor_speed_rad_per_s=float(res[C._R_PEAK_SPEED]),
        backward_slide_m=float(res[C._R_BACK]),
        min_base_velocity_m_per_s=float(res[C._R_MIN_V]),
        stick_fraction=float(res[C._R_STICK]) / period,
        switches=int(res[C._R_SWITCHES]),
        converged=bool(converged),
        cycles=int(cycles),
        start_state=tuple(float(v) for v in start),
        velocity_multiplier=float(multipliers[0]),
        dominant_multiplier=spectral,
        observed_contraction=contraction,
        stability=max(spectral, contraction) if math.isfinite(spectral) else math.inf,
        cycles_to_99=cycles_to_settle(hist[: int(cycles), HIST_DIST], d),
        from_rest_peak_torque_Nm=float(ext[C._F_PEAK_U]),
        from_rest_min_normal_force_N=float(ext[C._F_MIN_N]),
        from_rest_max_abs_theta_rad=float(ext[C._F_MAX_TH]),
        from_rest_peak_motor_speed_rad_per_s=float(ext[C._F_PEAK_SPEED]),
        from_rest_stall_torque_Nm=float(ext[C._F_STALL]),
        from_rest_peak_torque_rate_Nm_per_s=float(ext[C._F_SLEW]),
        from_rest_cycles=k,
        from_rest_speed_m_per_s=covered / (k * period),
        startup_loss_m=k * d - covered,
        cycle_distances_m=tuple(dist),
        cycle_peak_torques_Nm=tuple(peaks),
        steps_per_cycle=int(steps),
    )


def _check_cycles(max_cycles, from_rest_cycles):
    for name, v in (("max_cycles", max_cycles), ("from_rest_cycles", from_rest_cycles)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
            raise ValueError(f"{name} must be a positive integer, got {v!r}")


def evaluate_table(
    table: np.ndarray,
    design: str,
    params: Params,
    *,
    motor: Motor | None = None,
    grid: int = DEFAULT_GRID,
    steps: int = DEFAULT_STEPS,
    max_cycles: int = MAX_CYCLES,
    from_rest_cycles: int = FROM_REST_CYCLES,
) -> GaitResult:
    """`evaluate` on a compiled curve table (`Gait.table`), skipping the Gait object."""
    _check_cycles(max_cycles, from_rest_cycles)
    res = np.empty(_NR)
    ext = np.empty(_NF)
    hist = np.zeros((max(max_cycles, from_rest_cycles), 2))
    period = float(table[TABLE_PERIOD])
    if design != "series":
        mech = mechanics(params, design, motor)
        starts = np.zeros(max_cycles + 1)
        n, v0, ok = prescribed_run(
            table,
            mech,
            grid,
            VELOCITY_TOL,
            OBSERVED_FLOOR,
            min(from_rest_cycles, max_cycles),
            max_cycles,
            res,
            ext,
            hist,
            starts,
        )
        th, w, _ = curve_point(table, 0.0)
        sens = float(res[C._R_SENS])
        return _result(
            res,
            ext,
            hist,
            period,
            (th, w, v0),
            (n, ok),
            mech[MECH_WEIGHT],
            (sens, abs(sens)),
            np.abs(starts[: n + 1] - v0),
            from_rest_cycles,
            grid,
        )
    run = series_run(table, params, motor, steps, max_cycles, res, ext, hist)
    return _result(
        res,
        ext,
        hist,
        period,
        run.start,
        (run.cycles, run.converged),
        run.weight,
        run.multipliers,
        run.errors,
        from_rest_cycles,
        run.steps,
    )


def evaluate(gait: Gait, params: Params, **kwargs) -> GaitResult:
    """`gait` at `params`, run from rest into its periodic steady state (module docstring).

    Args:
        gait: the gait (its design picks the model: k = c = 0 for pdc).
        params: the robot's parameters (SI); `params.replace(mu=...)` for another floor.
        motor: the motor (`pd_mujoco.motor.Motor`) whose torque-speed line the stall-torque
            figure is taken on, or None (that figure is then the peak torque).
        grid: points per cycle of the prescribed-theta evaluator.
        steps: RK4 steps per cycle the series evaluator starts from (its error control
            doubles them as needed).
        max_cycles: cycles run at most while waiting for the steady state.
        from_rest_cycles: K, the cycles from rest of the from-rest speed, start-up loss and
            per-cycle figures.
    """
    if not isinstance(gait, Gait):
        raise ValueError(f"gait must be a pd_mujoco.targets.gait.Gait, got {type(gait).__name__}")
    if not isinstance(params, Params):
        raise ValueError(f"params must be a pd_mujoco.Params, got {type(params).__name__}")
    return evaluate_table(gait.table, gait.design, params, **kwargs)
