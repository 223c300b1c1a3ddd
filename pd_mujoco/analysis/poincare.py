"""Stroboscopic sampling: the Poincare section of a periodically forced system.

The section is taken once per excitation period T at a fixed phase, after a transient:
at t_j = t_start + (n_transient + j) T + phase T, j = 0, 1, ... while t_j <= t[-1]. Samples
between recorded instants are linearly interpolated (exact when a sample time falls on a
record).

Deprecated (it goes in the next release): nothing in the package samples a recorded signal;
the engines take their sections on their own steps (`kernel_runs.run_batch`,
`sweeps.run_mujoco`), which tests/analysis/test_analysis_core.py holds to the recorded runs.
"""

from __future__ import annotations

import warnings

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["stroboscopic"]


def stroboscopic(
    t: ArrayLike, states: ArrayLike, period: float, *, n_transient: int = 0, phase: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """Sample `states` once per `period`.

    Args:
        t: (n,) increasing record times (any unit, the same as `period`).
        states: (n, d) or (n,) recorded states.
        period: sampling period (> 0).
        n_transient: whole periods skipped from t[0] before the first sample (>= 0).
        phase: the section's phase, a fraction of the period in [0, 1).

    Returns:
        (t_section (k,), states_section (k, d) or (k,)).
    """
    warnings.warn(
        "pd_mujoco.analysis.poincare.stroboscopic is deprecated and goes in the next release (the "
        "engines take their own sections)",
        DeprecationWarning,
        stacklevel=2,
    )
    t = np.asarray(t, dtype=float)
    y = np.asarray(states, dtype=float)
    if t.ndim != 1 or len(t) < 2 or y.shape[0] != len(t):
        raise ValueError(f"need t of shape (n,), n >= 2, and states with n rows; got {t.shape} and {y.shape}")
    if np.any(np.diff(t) <= 0):
        raise ValueError("t must be strictly increasing")
    if not (np.isfinite(period) and period > 0):
        raise ValueError(f"period must be positive, got {period!r}")
    if not (0.0 <= phase < 1.0):
        raise ValueError(f"phase must be in [0, 1), got {phase!r}")
    if int(n_transient) != n_transient or n_transient < 0:
        raise ValueError(f"n_transient must be a non-negative integer, got {n_transient!r}")
    first = t[0] + (n_transient + phase) * period
    count = int(np.floor((t[-1] - first) / period * (1 + 1e-12) + 1e-9)) + 1 if t[-1] >= first - 1e-9 * period else 0
    ts = first + period * np.arange(max(count, 0))
    flat = y.reshape(len(t), -1)
    i = np.clip(np.searchsorted(t, ts, side="right") - 1, 0, len(t) - 2)
    w = ((ts - t[i]) / (t[i + 1] - t[i]))[:, None]
    out = flat[i] * (1 - w) + flat[i + 1] * w
    return ts, out.reshape((len(ts),) + y.shape[1:])
