"""Classify a stroboscopic orbit: period-k, quasi-periodic or chaotic; drifting or in place.

Rules (the tolerances are arguments, stated in every summary):

- period-k: the smallest k <= `max_period` with max_j |P_{j+k} - P_j| <= `tol` over the
  sampled points, |.| the max-norm over the classified coordinates (for the robot:
  theta [rad], theta' and X' [per unit tau]);
- otherwise chaotic if the largest Lyapunov exponent is > `lyapunov_tol`, quasi-periodic if
  it is <= `lyapunov_tol` (and "aperiodic" when no exponent was computed);
- drifting if |mean progression per period| > `drift_tol` (units of l), else in place.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

__all__ = [
    "detect_period",
    "classify_orbit",
    "CLASSES",
    "DEFAULT_TOL",
    "DEFAULT_MAX_PERIOD",
    "DEFAULT_LYAPUNOV_TOL",
    "DEFAULT_DRIFT_TOL",
]

#: Every label an orbit can get: the rules above, the base leaving the floor, a blown-up run
#: (not finite, or absurdly large), and (`settle`) a run still undecided at its cap.
CLASSES = ("periodic", "quasi-periodic", "chaotic", "aperiodic", "left-floor", "diverged", "unsettled")
DEFAULT_TOL = 1e-4
DEFAULT_MAX_PERIOD = 16
DEFAULT_LYAPUNOV_TOL = 0.01
DEFAULT_DRIFT_TOL = 1e-3


def detect_period(points: ArrayLike, tol: float = DEFAULT_TOL, max_period: int = DEFAULT_MAX_PERIOD) -> int | None:
    """Smallest k in 1..max_period with max_j ||P[j+k] - P[j]||_inf <= tol, or None.

    Args:
        points: (n,) or (n, d) section points; needs n > k to test k.
    """
    p = np.asarray(points, dtype=float)
    p = p.reshape(len(p), -1)
    if not np.all(np.isfinite(p)):
        return None
    for k in range(1, min(max_period, len(p) - 1) + 1):
        if np.max(np.abs(p[k:] - p[:-k])) <= tol:
            return k
    return None


def classify_orbit(
    points: ArrayLike,
    mean_progression: float,
    lyapunov: float = math.nan,
    *,
    tol: float = DEFAULT_TOL,
    max_period: int = DEFAULT_MAX_PERIOD,
    lyapunov_tol: float = DEFAULT_LYAPUNOV_TOL,
    drift_tol: float = DEFAULT_DRIFT_TOL,
) -> dict:
    """{'class', 'period' (int or None), 'drifting' (bool)} of one orbit (rules: module docstring)."""
    period = detect_period(points, tol, max_period)
    if period is not None:
        cls = "periodic"
    elif math.isnan(lyapunov):
        cls = "aperiodic"
    else:
        cls = "chaotic" if lyapunov > lyapunov_tol else "quasi-periodic"
    return {"class": cls, "period": period, "drifting": bool(abs(mean_progression) > drift_tol)}
