"""The series-elastic path of the gait evaluator (`pd_mujoco.design.gait_eval`, module
docstring): the gait's motor-angle schedule in the kernel's time tau, the run from rest
into the settled cycle with its error control (`series_cycles.series_evaluate`), and its
figures back in SI.

`series_run` fills the evaluator's records (res, ext, hist: `cycles._R_*`, `cycles._F_*`,
`cycles.HIST_*`) in SI and returns what `gait_eval` needs besides them (`SeriesRun`)."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from ..engines import kernel as K
from ..motor import Motor
from ..params import Params
from ..targets.curves import TABLE_PERIOD, time_scaled
from .cycles import (
    _F_MIN_N,
    _F_PEAK_SPEED,
    _F_PEAK_U,
    _F_SLEW,
    _F_STALL,
    _R_BACK,
    _R_DIST,
    _R_ENERGY,
    _R_MIN_N,
    _R_MIN_V,
    _R_PEAK_SPEED,
    _R_PEAK_U,
    _R_POSWORK,
    _R_STICK,
    HIST_DIST,
    HIST_PEAK_U,
    VELOCITY_TOL,
)
from .series_cycles import SERIES_DISTANCE_FLOOR, SERIES_MAX_DTAU, series_evaluate

__all__ = ["SeriesRun", "series_run", "motor_record"]


def motor_record(params: Params, motor: Motor | None) -> np.ndarray:
    """(2,) the series kernels' motor record (`series_cycles.MOT_*`): 1 / w0 in tau per rad
    and J_r / (m l^2) (zeros without a motor)."""
    if motor is None:
        return np.zeros(2)
    nd = params.nondimensional()
    return np.array([nd.rate_to_si(motor.inverse_no_load_speed), motor.rotor_inertia_kg_m2 / (params.m * params.l**2)])


class SeriesRun(NamedTuple):
    """What a series run gives besides its records (SI): the settled start state (theta
    [rad], theta' [rad/s], x' [m/s]), the cycles run from rest and whether the start state
    repeated, the weight (M + m) g [N], the multipliers (the cycle map's d x'_{n+1} / d x'_n
    and its spectral radius), the approach's distances from the fixed point (cycles + 1,)
    (Euclidean in Eq. 7's units), and the RK4 steps per cycle the error control settled on."""

    start: tuple[float, float, float]
    cycles: int
    converged: bool
    weight: float
    multipliers: tuple[float, float]
    errors: np.ndarray
    steps: int


def series_run(
    table: np.ndarray,
    params: Params,
    motor: Motor | None,
    steps: int,
    max_cycles: int,
    res: np.ndarray,
    ext: np.ndarray,
    hist: np.ndarray,
) -> SeriesRun:
    """The series gait of curve table `table` at `params` run from rest (module docstring),
    starting from `steps` RK4 steps per cycle, at most `max_cycles` cycles: fills res
    (`_NR`,), ext (`_NF`,) and hist (>= max_cycles, 2) in SI."""
    nd = params.nondimensional()
    table_tau = time_scaled(table, nd.omega_n)
    p = K.schedule_params(nd, table_tau)
    tol = np.array([VELOCITY_TOL, nd.rate_to_tau(VELOCITY_TOL), nd.velocity_to_tau(VELOCITY_TOL)])
    ystart = np.empty(4)
    J = np.empty((3, 3))
    starts = np.zeros((max_cycles + 1, 3))
    mot = motor_record(params, motor)
    n = max(int(steps), 2 * math.ceil(table_tau[TABLE_PERIOD] / (2 * SERIES_MAX_DTAU)))
    cycles, ok, m = series_evaluate(
        p,
        n + n % 2,
        tol,
        max_cycles,
        nd.length_to_tau(SERIES_DISTANCE_FLOOR),
        res,
        ext,
        hist,
        ystart,
        J,
        starts,
        mot,
    )
    # back to SI: each figure times its scale (`Nondimensional`)
    l, torque, force, wn = nd.length_m, nd.torque_Nm, nd.force_N, nd.omega_n
    for a, i, f in (
        (res, _R_DIST, l),
        (res, _R_PEAK_U, torque),
        (res, _R_ENERGY, torque),
        (res, _R_POSWORK, torque),
        (res, _R_MIN_N, force),
        (res, _R_PEAK_SPEED, wn),
        (res, _R_BACK, l),
        (res, _R_MIN_V, nd.speed_m_per_s),
        (res, _R_STICK, nd.time_s),
        (ext, _F_PEAK_U, torque),
        (ext, _F_MIN_N, force),
        (ext, _F_PEAK_SPEED, wn),
        (ext, _F_STALL, torque),
        (ext, _F_SLEW, torque * wn),
    ):
        a[i] *= f
    hist[:, HIST_DIST] *= l
    hist[:, HIST_PEAK_U] *= torque
    errors = np.empty(cycles + 1)
    radius = _approach(J, starts, ystart, errors)
    theta, theta_dot, _, x_dot = nd.state_to_si(*ystart)
    return SeriesRun(
        start=(theta, theta_dot, x_dot),
        cycles=int(cycles),
        converged=bool(ok),
        weight=(params.M + params.m) * params.g,
        multipliers=(float(J[2, 2]), radius),
        errors=errors,
        steps=int(m),
    )


@njit(cache=True)
def _approach(J, starts, ystart, errors):
    """The spectral radius of the cycle map's Jacobian J (3, 3) (NaN if J is not finite), and
    errors (cycles + 1,) the Euclidean distances of the start states `starts` from the fixed
    point ystart (theta, theta', X' of (4,)), filled in place (in numba: numpy's linalg
    costs more than the rest of a short evaluation's Python)."""
    for k in range(errors.shape[0]):
        d0 = starts[k, 0] - ystart[0]
        d1 = starts[k, 1] - ystart[1]
        d2 = starts[k, 2] - ystart[3]
        errors[k] = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
    if not np.all(np.isfinite(J)):
        return math.nan
    return np.max(np.abs(np.linalg.eigvals(J.astype(np.complex128))))
