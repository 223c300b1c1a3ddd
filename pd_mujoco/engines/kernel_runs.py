"""Runs of the compiled kernel: batches of independent runs in parallel (numba prange) with
their stroboscopic section, least normal force and Benettin exponent, block-wise
continuation of runs, and a sampled history of one run.

Every compiled loop is interruptible: it runs (without the GIL) in a helper thread while
the calling thread waits for it, and checks a stop flag once per excitation period (a few
hundred steps; every `_STOP_CHECK_STEPS` steps in a history), so a Ctrl-C or SIGTERM in the
caller ends it within milliseconds and is raised there as KeyboardInterrupt."""

from __future__ import annotations

import contextlib
import math
import threading
from collections.abc import Callable, Iterator

import numba
import numpy as np
from numba import njit, prange
from numpy.typing import ArrayLike

from .benettin import SECTION_AXES, START_AXES, renormalise, start_twin
from .kernel import MODE_NMIN, MODE_STUCK, NMODE, PAR_OMEGA, _fix_twin_mode, _init_mode, _step

__all__ = ["run_batch", "run_blocks", "simulate_history", "set_threads"]


# The records of this module, by named field: a run's end yend (5,) = the state (4,) then
# YEND_NMIN, the smallest normal force; a block's info (3,) = INFO_LOG_SUM the sum of
# log(separation / d0), INFO_NMIN the smallest normal force, INFO_FIRST the first step off
# the floor, in periods (-1: none).
YEND_NMIN = 4
INFO_LOG_SUM, INFO_NMIN, INFO_FIRST = range(3)

#: Steps between two looks at the stop flag in a history (the runs look once per period).
_STOP_CHECK_STEPS = 4096


def _interruptible(kernel: Callable, *args) -> None:
    """Run `kernel(*args, stop)` in a helper thread and wait for it; a KeyboardInterrupt
    (Ctrl-C, or SIGTERM under `cli.exits.run_main`) while it runs sets `stop[0]`, which the kernel
    checks, waits for it to return and is raised again. Outside the main thread (where no
    signal arrives) the kernel runs in place."""
    stop = np.zeros(1, dtype=np.int64)
    if threading.current_thread() is not threading.main_thread():
        kernel(*args, stop)
        return
    failed: list[BaseException] = []

    def work():
        try:
            kernel(*args, stop)
        except BaseException as e:  # handed to the caller's thread
            failed.append(e)

    worker = threading.Thread(target=work, name="pd_mujoco-kernel", daemon=True)
    worker.start()
    try:
        while worker.is_alive():
            worker.join(0.05)
    except BaseException:
        stop[0] = 1
        worker.join()
        raise
    if failed:
        raise failed[0]


@njit(cache=True, nogil=True)
def _run_one(y0, p, spp, n_transient, n_sample, lyap_d0, sections, yend, stop):
    om = p[PAR_OMEGA]
    period = 2.0 * math.pi / om
    dt = period / spp
    y = y0.copy()
    tmp = np.empty(4)
    mode = np.empty(NMODE)
    _init_mode(y, 0.0, p, mode)
    k0 = n_transient * spp
    for j in range(n_transient):
        if stop[0]:
            return np.nan
        for i in range(spp):
            k = j * spp + i
            _step(y, k * dt, dt, mode, p, tmp)
    sections[0, :] = y
    twin = y.copy()
    tmode = mode.copy()
    do_lyap = lyap_d0 > 0.0
    if do_lyap:
        start_twin(y, twin, lyap_d0, START_AXES)
        _fix_twin_mode(twin, k0 * dt, p, tmode)
    logsum = 0.0
    for j in range(n_sample):
        if stop[0]:
            return np.nan
        for i in range(spp):
            k = k0 + j * spp + i
            _step(y, k * dt, dt, mode, p, tmp)
            if do_lyap:
                _step(twin, k * dt, dt, tmode, p, tmp)
        sections[j + 1, :] = y
        if do_lyap:
            logsum += renormalise(y, twin, lyap_d0, SECTION_AXES)
            _fix_twin_mode(twin, (k0 + (j + 1) * spp) * dt, p, tmode)
    yend[:4] = y
    yend[YEND_NMIN] = mode[MODE_NMIN]
    return logsum / (n_sample * period) if (do_lyap and n_sample > 0) else np.nan


@njit(cache=True, parallel=True, nogil=True)
def _run_batch_parallel(y0, par, spp, n_transient, n_sample, lyap_d0, sections, yend, lyap, stop):
    for b in prange(par.shape[0]):
        lyap[b] = _run_one(y0[b], par[b], spp, n_transient, n_sample, lyap_d0, sections[b], yend[b], stop)


def run_batch(
    y0: np.ndarray, par: np.ndarray, steps_per_period: int, n_transient: int, n_sample: int, lyap_d0: float = 0.0
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Integrate a batch of independent runs and sample them once per excitation period.

    Args:
        y0: (B, 4) initial states (theta, theta', X, X') at tau = 0.
        par: (B, NPAR) parameters, columns `PAR_*`.
        steps_per_period: RK4 steps per excitation period (>= 8).
        n_transient: periods discarded before the first section.
        n_sample: periods sampled after it.
        lyap_d0: if > 0, also run a twin at this separation and return the largest
            Lyapunov exponent (Benettin, renormalised once per period) [1/tau].

    Returns:
        sections (B, n_sample + 1, 4): states at tau = (n_transient + j) T, j = 0..n_sample
            (phase 0: theta_T = -h); the last one is where the run ends;
        n_min (B,): the smallest normal force n = N / (m g) seen (< 0: the base left the floor);
        lyap (B,): the exponent [1/tau], NaN if not asked.
    """
    y0 = np.ascontiguousarray(y0, dtype=float)
    par = np.ascontiguousarray(par, dtype=float)
    nb = par.shape[0]
    sections = np.empty((nb, n_sample + 1, 4))
    yend = np.empty((nb, YEND_NMIN + 1))
    lyap = np.empty(nb)
    _interruptible(
        _run_batch_parallel,
        y0,
        par,
        int(steps_per_period),
        int(n_transient),
        int(n_sample),
        float(lyap_d0),
        sections,
        yend,
        lyap,
    )
    return sections, yend[:, YEND_NMIN].copy(), lyap


@njit(cache=True, nogil=True)
def _run_block_one(y0, twin0, p, spp, n_sample, lyap_d0, sections, twin_end, info, stop):
    """One block of `n_sample` periods from the section state y0 (phase 0), the Benettin twin
    continued from twin0 (a fresh one at lyap_d0 if twin0[0] is NaN). Writes the sections,
    the twin's end state and info = [log-sum of the separation ratios, smallest n, first
    step at which n < 0, in periods from y0 (-1: none)]."""
    om = p[PAR_OMEGA]
    dt = 2.0 * math.pi / om / spp
    y = y0.copy()
    tmp = np.empty(4)
    mode = np.empty(NMODE)
    _init_mode(y, 0.0, p, mode)
    sections[0, :] = y
    do_lyap = lyap_d0 > 0.0
    twin = y.copy()
    tmode = mode.copy()
    if do_lyap:
        if math.isnan(twin0[0]):
            start_twin(y, twin, lyap_d0, START_AXES)
        else:
            for i in range(4):
                twin[i] = twin0[i]
        _fix_twin_mode(twin, 0.0, p, tmode)
    logsum = 0.0
    first = -1.0
    for j in range(n_sample):
        if stop[0]:
            break
        for i in range(spp):
            k = j * spp + i
            _step(y, k * dt, dt, mode, p, tmp)
            if first < 0.0 and mode[MODE_NMIN] < 0.0:
                first = (k + 1.0) / spp
            if do_lyap:
                _step(twin, k * dt, dt, tmode, p, tmp)
        sections[j + 1, :] = y
        if not (math.isfinite(y[0]) and math.isfinite(y[1]) and math.isfinite(y[3])):
            for r in range(j + 2, n_sample + 1):
                sections[r, :] = np.nan
            break
        if do_lyap:
            logsum += renormalise(y, twin, lyap_d0, SECTION_AXES)
            _fix_twin_mode(twin, (j + 1) * spp * dt, p, tmode)
    twin_end[:] = twin
    info[INFO_LOG_SUM] = logsum
    info[INFO_NMIN] = mode[MODE_NMIN]
    info[INFO_FIRST] = first


@njit(cache=True, parallel=True, nogil=True)
def _run_blocks_parallel(y0, twin0, par, spp, n_sample, lyap_d0, sections, twin_end, info, stop):
    for b in prange(par.shape[0]):
        _run_block_one(y0[b], twin0[b], par[b], spp, n_sample, lyap_d0, sections[b], twin_end[b], info[b], stop)


def run_blocks(
    y0: np.ndarray,
    par: np.ndarray,
    steps_per_period: int,
    n_periods: int,
    lyap_d0: float = 0.0,
    twin0: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Continue a batch of runs by one block of `n_periods` excitation periods from section
    states (phase 0, where the forcing repeats), with the Benettin twin carried over from
    the previous block, so that consecutive blocks make one run.

    Args:
        y0: (B, 4) section states (theta, theta', X, X').
        par: (B, NPAR) parameters, columns `PAR_*`.
        steps_per_period: RK4 steps per excitation period (>= 8).
        n_periods: periods in the block (>= 1).
        lyap_d0: if > 0, advance a twin and renormalise it to this separation once per
            period (Benettin), as `run_batch` does.
        twin0: (B, 4) the twins' states at y0 (the previous block's `twin_end`); None or a
            NaN row starts a fresh twin at lyap_d0 along (theta, theta').

    Returns:
        sections (B, n_periods + 1, 4): the states at the block's sections (row 0 is y0;
            NaN after a state stopped being finite);
        twin_end (B, 4): the twins at the last section;
        log_sum (B,): sum over the block's periods of log(separation / lyap_d0) (0 if no twin);
        n_min (B,): the smallest normal force n = N / (m g) over the block;
        first_liftoff (B,): periods from the block's start to the first step with n < 0, NaN if none.
    """
    y0 = np.ascontiguousarray(y0, dtype=float)
    par = np.ascontiguousarray(par, dtype=float)
    nb = par.shape[0]
    tw = np.full((nb, 4), np.nan) if twin0 is None else np.ascontiguousarray(twin0, dtype=float)
    sections = np.empty((nb, int(n_periods) + 1, 4))
    twin_end = np.empty((nb, 4))
    info = np.empty((nb, INFO_FIRST + 1))
    _interruptible(
        _run_blocks_parallel,
        y0,
        tw,
        par,
        int(steps_per_period),
        int(n_periods),
        float(lyap_d0),
        sections,
        twin_end,
        info,
    )
    first = np.where(info[:, INFO_FIRST] < 0, np.nan, info[:, INFO_FIRST])
    return sections, twin_end, info[:, INFO_LOG_SUM].copy(), info[:, INFO_NMIN].copy(), first


@njit(cache=True, nogil=True)
def _history(y0, p, dt, nsteps, out, stick, n_min, stop):
    y = y0.copy()
    tmp = np.empty(4)
    mode = np.empty(NMODE)
    _init_mode(y, 0.0, p, mode)
    out[0, :] = y
    stick[0] = mode[MODE_STUCK] != 0.0
    for k in range(nsteps):
        if k % _STOP_CHECK_STEPS == 0 and stop[0]:
            break
        _step(y, k * dt, dt, mode, p, tmp)
        out[k + 1, :] = y
        stick[k + 1] = mode[MODE_STUCK] != 0.0
    n_min[0] = mode[MODE_NMIN]


def simulate_history(
    y0: ArrayLike, par: np.ndarray, steps_per_period: int, n_periods: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """One run recorded at every step: (tau (n,), states (n, 4), stick (n,) bool, n_min).

    n = n_periods * steps_per_period + 1; see `run_batch` for the arguments.
    """
    par = np.ascontiguousarray(par, dtype=float)
    dt = 2.0 * math.pi / par[PAR_OMEGA] / steps_per_period
    nsteps = int(n_periods * steps_per_period)
    out = np.empty((nsteps + 1, 4))
    stick = np.empty(nsteps + 1, dtype=np.bool_)
    n_min = np.empty(1)
    _interruptible(_history, np.asarray(y0, dtype=float), par, dt, nsteps, out, stick, n_min)
    return np.arange(nsteps + 1) * dt, out, stick, float(n_min[0])


def set_threads(n: int | None) -> None:
    """Use n numba threads for `run_batch` (None: all cores)."""
    most = numba.config.NUMBA_NUM_THREADS  # type: ignore[attr-defined]
    numba.set_num_threads(most if n is None else max(1, min(int(n), most)))


@contextlib.contextmanager
def threads(n: int | None) -> Iterator[None]:
    """Within the block, `run_batch` uses n numba threads (None: all cores); the count in
    force before is restored after it, whatever happens inside."""
    before = numba.get_num_threads()
    set_threads(n)
    try:
        yield
    finally:
        numba.set_num_threads(before)
