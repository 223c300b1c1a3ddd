"""Settle, then decide: classify a periodically forced orbit only once its stroboscopic
section has settled, running it on in blocks until the evidence is in.

A run is advanced by `n_transient` periods, then by blocks of `block` periods. After each
block it is decided, in this order, with `SettleRules`:

- **diverged**: a section state not finite, or beyond `diverged_limit` in any classified
  coordinate;
- **left-floor**: the base left the floor during the block (n = N / (m g) < 0): the settled
  orbit leaves the floor (a lift-off during the transient only is recorded, not a class);
- **periodic** (period-k): the block's sections pass the period test (`classify.detect_period`:
  the smallest k with max_j |P_{j+k} - P_j| <= `tol`) and have stopped settling: for every
  proper divisor m of k the m-residual max_j |P_{j+m} - P_j| of the block's second half is
  not below `shrink` times that of its first half (a spiral settling on a period-m orbit
  passes the period-k test early, its m-residual still shrinking geometrically);
- with at least `min_blocks` blocks of exponents, the interval mean +- t s / sqrt(b) of the
  last b <= `window` block estimates of the largest Lyapunov exponent (Student t at
  `confidence`; s their standard deviation; the Benettin twin runs on across blocks; the
  window drops the early blocks, which may still be transient):

  - **chaotic**: the interval's lower end above 0 and its mean above `lyapunov_tol`;
  - **quasi-periodic** (a torus): the interval contains 0 and lies inside
    (-lyapunov_zero, lyapunov_zero) -- it excludes the contraction of a settling orbit --
    and the section does not close in: over the last `min_blocks` blocks, the largest
    distance to the last section point in the second half of the window is at least
    `spread` times that in the first half (a torus's points fill a closed curve at every
    time, ratio about 1; a spiral's close in geometrically);
- otherwise the run goes on, up to `max_periods` after the transient; a run still undecided
  there is **unsettled** ("aperiodic" when no exponent is computed), never periodic or
  quasi-periodic.

The driver `settle` works for any system through an `advance` callable (the robot's
engines: `pd_mujoco.engines.sweeps.block_advance`), so the rules are checked on systems
with known answers (tests/analysis/test_settle.py: a torus of a forced linear oscillator, a damped
spiral).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import cast

import numpy as np
from numpy.typing import ArrayLike

from ..engines.sweeps import Block  # noqa: F401 (re-exported)
from . import classify as C

__all__ = [
    "SettleRules",
    "Block",
    "Settled",
    "settle",
    "decide",
    "exponent_interval",
    "spread_ratio",
    "DEFAULT_TRANSIENT",
    "DEFAULT_BLOCK",
    "DEFAULT_MAX_PERIODS",
    "MIN_BLOCK",
]

DEFAULT_TRANSIENT = 200
DEFAULT_BLOCK = 100
DEFAULT_MAX_PERIODS = 3000
#: The fewest periods in a block (the period test needs room for period-k orbits).
MIN_BLOCK = 8


@dataclass(frozen=True)
class SettleRules:
    """The decision's settings (see the module docstring).

    Attributes:
        block: periods per block (>= 8).
        max_periods: the cap on periods after the transient (rounded up to whole blocks).
        tol: the period test's max-norm tolerance over the classified coordinates.
        max_period: the largest k the period test tries.
        shrink: a divisor's residual shrinking below this factor (second half / first half of
            a block) means still settling.
        spread: a torus's section spread keeps at least this factor (`spread_ratio`).
        window: the exponent's interval is over at most this many last blocks.
        lyapunov_tol: a chaotic exponent's mean is above this [1/tau].
        lyapunov_zero: a torus's exponent interval lies inside +- this [1/tau].
        min_blocks: blocks of exponents before chaos or a torus is decided.
        confidence: of the exponent interval (two-sided).
        diverged_limit: |state| beyond this (non-dimensional) is a blown-up run.
    """

    block: int = DEFAULT_BLOCK
    max_periods: int = DEFAULT_MAX_PERIODS
    tol: float = C.DEFAULT_TOL
    max_period: int = C.DEFAULT_MAX_PERIOD
    shrink: float = 0.9
    spread: float = 0.9
    window: int = 8
    lyapunov_tol: float = C.DEFAULT_LYAPUNOV_TOL
    lyapunov_zero: float = 0.005
    min_blocks: int = 4
    confidence: float = 0.95
    diverged_limit: float = 1e4

    def __post_init__(self):
        for name, lo in (("block", MIN_BLOCK), ("max_periods", 1), ("max_period", 1), ("min_blocks", 2), ("window", 2)):
            v = getattr(self, name)
            if isinstance(v, bool) or int(v) != v or v < lo:
                raise ValueError(f"{name} must be an integer >= {lo}, got {v!r}")
        for name in ("tol", "lyapunov_zero", "diverged_limit"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a positive number, got {v!r}")
        for name in ("shrink", "spread", "confidence"):
            if not 0 < getattr(self, name) < 1:
                raise ValueError(f"{name} must lie in (0, 1), got {getattr(self, name)!r}")
        if self.window < self.min_blocks:
            raise ValueError(f"window ({self.window}) must be at least min_blocks ({self.min_blocks})")

    @property
    def max_blocks(self) -> int:
        return -(-int(self.max_periods) // int(self.block))


@dataclass
class Settled:
    """One run's decision.

    Attributes:
        cls: a `classify.CLASSES` label ('periodic', 'quasi-periodic', 'chaotic', 'aperiodic',
            'left-floor', 'diverged', 'unsettled').
        period: k of a period-k orbit, else None.
        periods_used: periods run in all, the transient included.
        lyapunov, lyapunov_lo, lyapunov_hi: the exponent's mean over the last `window`
            blocks and its interval [1/tau] (NaN without a twin; lo, hi NaN with 1 block).
        first_liftoff: periods from the start to the first n < 0, NaN if the base never left
            the floor.
        min_normal_force: the smallest n over the last block (the settled orbit's).
        start: (d,) the state after the transient (the first classified section).
        last: (block + 1, d) the last block's sections.
    """

    cls: str
    period: int | None
    periods_used: int
    lyapunov: float
    lyapunov_lo: float
    lyapunov_hi: float
    first_liftoff: float
    min_normal_force: float
    start: np.ndarray
    last: np.ndarray


def exponent_interval(estimates: Sequence[float], confidence: float = 0.95) -> tuple[float, float, float]:
    """(mean, lower, upper) of block estimates: mean +- t_{(1+c)/2, b-1} s / sqrt(b); NaNs
    if fewer than 2. The half-width is at least 1e-12 (the estimates' rounding)."""
    x = np.asarray(estimates, dtype=float)
    if len(x) < 2 or not np.all(np.isfinite(x)):
        return math.nan, math.nan, math.nan
    from scipy.stats import t

    mean = float(np.mean(x))
    half = max(float(t.ppf(0.5 + confidence / 2, len(x) - 1) * np.std(x, ddof=1) / math.sqrt(len(x))), 1e-12)
    return mean, mean - half, mean + half


def spread_ratio(points: np.ndarray) -> float:
    """D2 / D1, D1 and D2 the largest distance (max-norm) to the last point over the first
    and over the second half of the other points: about 1 for a torus, exp(rate x half the
    window's time) for a spiral closing in at that rate (1 where all points coincide)."""
    p = np.asarray(points, dtype=float)
    d = np.max(np.abs(p[:-1] - p[-1]), axis=1)
    half = len(d) // 2
    d1, d2 = float(np.max(d[:half])), float(np.max(d[half:]))
    return 1.0 if d1 <= 0 else d2 / d1


def _still_settling(points, k: int, shrink: float) -> bool:
    """Does some proper divisor m of k have its residual shrinking over the block?"""
    half = len(points) // 2
    for m in range(1, k):
        if k % m:
            continue
        r = np.max(np.abs(points[m:] - points[:-m]), axis=1)
        r1, r2 = float(np.max(r[: half - m])), float(np.max(r[half:]))
        if r2 < shrink * r1:
            return True
    return False


def decide(
    last: np.ndarray, window: np.ndarray, estimates: Sequence[float], rules: SettleRules, *, lyapunov: bool, final: bool
) -> tuple[str, int | None] | None:
    """(class, period) of a run from its last block, or None to go on.

    Args:
        last: (block + 1, d) the last block's sections over the classified coordinates.
        window: (n, d) the sections of the last `min_blocks` blocks (the spread test).
        estimates: the block estimates of the exponent so far [1/tau] (the last
            `rules.window` are used).
        final: this is the cap: decide ('unsettled' or 'aperiodic' if nothing else).
    """
    last = np.asarray(last, dtype=float)
    if not np.all(np.isfinite(last)) or np.max(np.abs(last)) > rules.diverged_limit:
        return "diverged", None
    k = C.detect_period(last, rules.tol, rules.max_period)
    if k is not None and not _still_settling(last, k, rules.shrink):
        return "periodic", k
    if lyapunov and len(estimates) >= rules.min_blocks:
        mean, lo, hi = exponent_interval(estimates[-rules.window :], rules.confidence)
        if lo > 0 and mean > rules.lyapunov_tol:
            return "chaotic", None
        z = rules.lyapunov_zero
        if lo <= 0 <= hi and -z < lo and hi < z and k is None and spread_ratio(window) >= rules.spread:
            return "quasi-periodic", None
    if final:
        return ("unsettled" if lyapunov else "aperiodic"), None
    return None


def settle(
    advance: Callable,
    y0: np.ndarray,
    n_transient: int,
    period_tau: ArrayLike,
    rules: SettleRules,
    *,
    lyapunov: bool = True,
    coords: ArrayLike | None = None,
) -> list[Settled]:
    """Run and decide a batch of runs (rules: the module docstring).

    Args:
        advance: (index (a,) int, states (a, d), twins (a, d) or None, n_periods, lyapunov)
            -> `Block`: advance those runs by n_periods from the section states (twins None:
            start fresh twins; lyapunov False: no twins).
        y0: (R, d) initial states.
        n_transient: periods run before the first block (>= 0).
        period_tau: (R,) or scalar: the excitation period [tau] of each run.
        coords: indices of the coordinates classified (all if None; the robot: theta,
            theta', X', not the drifting X).

    Returns one `Settled` per run.
    """
    y0 = np.asarray(y0, dtype=float)
    nr, d = y0.shape
    cols = np.arange(d) if coords is None else np.asarray(coords)
    period_tau = np.broadcast_to(np.asarray(period_tau, dtype=float), (nr,))
    block = int(rules.block)
    first = np.full(nr, np.nan)
    everyone = np.arange(nr)
    if n_transient > 0:
        tr = advance(everyone, y0, None, int(n_transient), False)
        state = tr.sections[:, -1].copy()
        first = np.asarray(tr.first_liftoff, dtype=float).copy()
    else:
        state = y0.copy()
    start = state.copy()
    twins = np.full((nr, d), np.nan)
    estimates: list[list[float]] = [[] for _ in range(nr)]
    recent: list[list[np.ndarray]] = [[] for _ in range(nr)]
    out: list[Settled | None] = [None] * nr
    active = everyone
    for b in range(1, rules.max_blocks + 1):
        blk = advance(active, state[active], None if b == 1 else twins[active], block, lyapunov)
        final = b == rules.max_blocks
        keep: list[np.signedinteger] = []
        for j, i in enumerate(active):
            sec = blk.sections[j]
            state[i] = sec[-1]
            twins[i] = blk.twin_end[j]
            if math.isnan(first[i]) and not math.isnan(blk.first_liftoff[j]):
                first[i] = n_transient + (b - 1) * block + float(blk.first_liftoff[j])
            if lyapunov:
                estimates[i].append(float(blk.log_sum[j]) / (block * period_tau[i]))
            recent[i] = (recent[i] + [sec[1:, cols] if recent[i] else sec[:, cols]])[-rules.min_blocks :]
            verdict: tuple[str, int | None] | None
            if not np.all(np.isfinite(sec[:, cols])):
                verdict = ("diverged", None)
            elif not math.isnan(blk.first_liftoff[j]):
                verdict = ("left-floor", None)
            else:
                verdict = decide(
                    sec[:, cols], np.concatenate(recent[i]), estimates[i], rules, lyapunov=lyapunov, final=final
                )
            if verdict is None:
                keep.append(i)
                continue
            mean, lo, hi = (
                exponent_interval(estimates[i][-rules.window :], rules.confidence) if lyapunov else (math.nan,) * 3
            )
            if verdict[0] == "diverged" or not math.isfinite(mean):
                mean = lo = hi = math.nan
            if len(estimates[i]) == 1 and verdict[0] != "diverged":
                mean = estimates[i][0]
            out[i] = Settled(
                verdict[0],
                verdict[1],
                int(n_transient + b * block),
                mean,
                lo,
                hi,
                float(first[i]),
                float(blk.n_min[j]),
                start[i].copy(),
                sec.copy(),
            )
        active = np.asarray(keep, dtype=int)
        if not len(active):
            break
    return cast("list[Settled]", out)  # the last block decides every run still going
