"""The two sweep engines behind `orbit_diagram`: the compiled kernel ("kernel") and MuJoCo ("mujoco").

Both take a list of `Case`s (one per parameter value) and a `SweepOptions` (the periods
and what every sweep may ask, whichever engine runs it), and return a `SweepRun`: the
non-dimensional state (theta [rad], theta' [1/tau], X = x / l, X' [1/tau]) at every section
tau = (n_transient + j) T, T = 2 pi / omega, j = 0..n_periods (phase 0: theta_T = -h), the
largest Lyapunov exponent when asked, and whether the base left the floor.

- `run_kernel`: `kernel_runs.run_batch` (numba, RK4 with located stick-slip switches), all
  cases in parallel over `workers` threads; with `continuation`, one case after the other,
  each from the previous case's last section state.
- `run_mujoco`: `mujoco.rollout` over a list of models (one per case, same size
  signature), `workers` threads (one MjData each), open-loop controls precomputed from
  `Excitation.controls`, in chunks of `chunk_steps` steps (so memory stays bounded).
  Each model's timestep is shortened to an even number of steps per period, so the
  sections fall on steps and the sampled forcing keeps the half-period mirror symmetry
  (with an odd count the symmetric orbit crept by 2e-5 l per period). The exponent uses a
  twin rollout per case, renormalised at chunk ends, which then fall on whole periods.
  Only the "newtonian" normal force exists in MuJoCo. `contact` picks other
  `ContactSettings` (integrator, timestep, cone ...). A case has left the floor when the
  `floor_normal` touch sensor reads zero at some step (where the exact model's N < 0;
  both engines flag h >= 1.43 at omega = 1.7) or the skid rises above the floor. A case
  whose state MuJoCo finds NaN, infinite or huge (it would reset the state and run on)
  stops the sweep with a `ValueError` naming the case and the time; MuJoCo's warnings
  are caught, not printed.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import mujoco
import mujoco.rollout
import numpy as np
from numpy.typing import ArrayLike

from ..params import Params
from ..targets.excitation import Excitation
from . import benettin as B
from . import kernel as K
from . import kernel_runs as KR
from .exact import NORMAL_FORCES
from .mujoco import rollouts as R
from .mujoco.model import ContactSettings, Robot, build_model

__all__ = [
    "Case",
    "SweepOptions",
    "SweepRun",
    "run_kernel",
    "run_mujoco",
    "SWEEP_ENGINES",
    "sweep_engine",
    "NORMAL_FORCES",
    "kernel_params",
    "block_advance",
    "Block",
]

#: The engines a sweep runs on: the numba kernel of Eq. 7 and MuJoCo (batched rollouts).
SWEEP_ENGINES = ("kernel", "mujoco")


class Block(NamedTuple):
    """What `advance` returns for the a runs it advanced by n periods."""

    sections: np.ndarray  # (a, n + 1, d) states at the sections, row 0 the start
    twin_end: np.ndarray  # (a, d) the Benettin twins at the last section (anything if no twin)
    log_sum: np.ndarray  # (a,) sum over the periods of log(separation / d0) (0 without a twin)
    n_min: np.ndarray  # (a,) smallest normal force N / (m g) over the block (inf: no floor)
    first_liftoff: np.ndarray  # (a,) periods from the block's start to the first n < 0, NaN if none


@dataclass(frozen=True)
class Case:
    """One run: physical parameters, excitation, normal-force variant and system.

    `physical` is the parameters the system runs with (`Params.for_system`), resolved once
    here; the engines take it from the case."""

    params: Params
    excitation: Excitation
    normal_force: str = "newtonian"
    system: str = "viscoelastic"
    physical: Params = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        if self.normal_force not in NORMAL_FORCES:
            raise ValueError(f"normal_force must be one of {NORMAL_FORCES}, got {self.normal_force!r}")
        object.__setattr__(self, "physical", self.params.for_system(self.system))  # refuses an unknown system


@dataclass(frozen=True, eq=False)
class SweepOptions:
    """What a sweep runs, on either engine (`run_kernel`, `run_mujoco`).

    n_transient: excitation periods run before the first section; n_periods: the periods
    sampled after it (sections j = 0..n_periods); continuation: one case after the other,
    each from the previous case's last section state; lyapunov: measure the largest
    Lyapunov exponent [1/tau] (a Benettin twin per case); theta0: the start angle at rest
    [rad]; workers: threads (None: the engine's default); progress(k): called as k more
    cases finish; initial_states: (V, 4) start states (theta, theta', X, X') per case
    instead of rest at theta0 (not with continuation)."""

    n_transient: int
    n_periods: int
    continuation: bool = False
    lyapunov: bool = False
    theta0: float = -math.pi / 3
    workers: int | None = None
    progress: Callable[[int], None] | None = None
    initial_states: ArrayLike | None = None

    def __post_init__(self):
        if self.continuation and self.initial_states is not None:
            raise ValueError("initial_states and continuation exclude each other")

    def starts(self, nv: int) -> np.ndarray | None:
        """`initial_states` checked for nv cases: None, or a finite (nv, 4) float array."""
        if self.initial_states is None:
            return None
        y0 = np.asarray(self.initial_states, dtype=float)
        if y0.shape != (nv, 4) or not np.all(np.isfinite(y0)):
            raise ValueError(f"initial_states must be a finite ({nv}, 4) array, got shape {y0.shape}")
        return y0


@dataclass
class SweepRun:
    """Per-case results: sections (V, n_periods + 1, 4), lyapunov (V,) [1/tau], left_floor (V,),
    min_normal_force (V,): the smallest normal force over the whole run, N / (m g) with m the
    ball's mass (at rest it is lambda_ + 1; <= 0: the base left the floor); first_liftoff
    (V,) (MuJoCo): periods from the start to the first step off the floor, NaN if none;
    last_full_state (V, nstate) (MuJoCo): the FULLPHYSICS state at the last section."""

    sections: np.ndarray
    lyapunov: np.ndarray
    left_floor: np.ndarray
    min_normal_force: np.ndarray | None = None
    first_liftoff: np.ndarray | None = None
    last_full_state: np.ndarray | None = None


def kernel_params(case: Case) -> np.ndarray:
    """The kernel's parameter row (NPAR,) of a case (`kernel.kernel_row`)."""
    exc = case.excitation
    return K.kernel_row(
        case.physical.nondimensional(),
        h=exc.h,
        omega=exc.omega,
        forcing=K.FORCING_TORQUE if exc.mode == "torque" else K.FORCING_MOTOR_ANGLE,
        paper_normal=case.normal_force == "paper",
    )


def sweep_engine(engine: str) -> str:
    """`engine` checked against `SWEEP_ENGINES`."""
    if engine not in SWEEP_ENGINES:
        raise ValueError(f"engine must be one of {SWEEP_ENGINES}, got {engine!r}")
    return engine


def run_kernel(cases: Sequence[Case], options: SweepOptions, *, steps_per_period: int = 256) -> SweepRun:
    """Run `cases` with `options` on the compiled kernel (see the module docstring);
    steps_per_period: RK4 steps per excitation period."""
    o = options
    par = np.stack([kernel_params(c) for c in cases])
    nv = len(cases)
    with KR.threads(o.workers):
        d0 = B.LYAPUNOV_D0 if o.lyapunov else 0.0
        sections = np.empty((nv, o.n_periods + 1, 4))
        lyap = np.full(nv, np.nan)
        n_min = np.empty(nv)
        y = np.array([o.theta0, 0.0, 0.0, 0.0])
        starts = o.starts(nv)
        chunk = 1 if o.continuation else max(1, 4 * (o.workers or 2))
        for start in range(0, nv, chunk):
            sl = slice(start, min(nv, start + chunk))
            y0 = np.repeat(y[None], sl.stop - sl.start, axis=0) if starts is None else starts[sl]
            s, n, l = KR.run_batch(y0, par[sl], steps_per_period, o.n_transient, o.n_periods, d0)
            sections[sl], n_min[sl], lyap[sl] = s, n, l
            if o.continuation:
                y = s[0, -1].copy()
                y[2] = 0.0
            if o.progress is not None:
                o.progress(sl.stop - sl.start)
        return SweepRun(sections, lyap, n_min < 0, n_min)


def block_advance(
    cases: Sequence[Case],
    engine: str = "kernel",
    *,
    steps_per_period: int = 256,
    workers: int | None = 1,
    contact: ContactSettings | None = None,
) -> Callable:
    """The `settle.settle` advance of `cases` on an engine: (index, states, twins, n, lyapunov)
    -> `settle.Block` for the cases `index`, from non-dimensional section states.

    On the kernel (`kernel.run_blocks`) consecutive blocks continue one run exactly, the
    Benettin twin included. On MuJoCo each block continues from the full MuJoCo state at the
    previous block's end (contact included; `run_mujoco`'s initial_full_states), with a fresh
    twin per block.
    """

    engine = sweep_engine(engine)
    if engine == "kernel":
        par = np.stack([kernel_params(c) for c in cases])

        def advance(index, states, twins, n, lyapunov):
            with KR.threads(workers):
                s, tw, log_sum, n_min, first = KR.run_blocks(
                    states, par[index], steps_per_period, n, B.LYAPUNOV_D0 if lyapunov else 0.0, twins
                )
            return Block(s, tw, log_sum, n_min, first)

        return advance

    full: dict[int, np.ndarray] = {}  # case index -> its MuJoCo state at the end of its last block

    def advance(index, states, twins, n, lyapunov):  # type: ignore[no-redef]
        sub = [cases[i] for i in index]
        resumed = all(i in full for i in index)
        options = SweepOptions(0, n, lyapunov=lyapunov, workers=workers, initial_states=None if resumed else states)
        run = run_mujoco(
            sub, options, contact=contact, initial_full_states=[full[i] for i in index] if resumed else None
        )
        for i, state in zip(index, run.last_full_state):
            full[i] = state
        span = np.array([n * 2 * math.pi / c.excitation.omega for c in sub])
        log_sum = np.where(np.isfinite(run.lyapunov), run.lyapunov * span, 0.0)
        return Block(run.sections, run.sections[:, -1].copy(), log_sum, run.min_normal_force, run.first_liftoff)

    return advance


def run_mujoco(
    cases: Sequence[Case],
    options: SweepOptions,
    *,
    chunk_steps: int = 2000,
    contact: ContactSettings | None = None,
    initial_full_states: Sequence[np.ndarray] | np.ndarray | None = None,
) -> SweepRun:
    """Run `cases` with `options` on MuJoCo through `mujoco.rollout` (see the module docstring).

    contact: the models' contact and solver settings (`ContactSettings()` if None);
    initial_full_states: (V, nstate) MuJoCo FULLPHYSICS states to start from instead of
    `options`' (a previous run's `last_full_state`, so that the contact continues where it
    was), not with continuation.
    """
    for c in cases:
        if c.normal_force != "newtonian":
            raise ValueError(f"the MuJoCo engine has only the 'newtonian' normal force, got {c.normal_force!r}")
    o = options
    nthread = max(1, int(o.workers or 1))
    starts = o.starts(len(cases))
    models = [build_model(c.params, c.system, contact=contact) for c in cases]
    # Each model steps a whole number of times per period (its timestep shortened to fit), so
    # the forcing is exactly periodic in steps and every section falls on a step.
    periods = [c.excitation.period(c.physical) for c in cases]
    spp = [R.mujoco_steps_per_period(T, m.opt.timestep) for T, m in zip(periods, models)]
    for T, m, n in zip(periods, models, spp):
        m.opt.timestep = T / n
    if o.continuation:
        groups = [[i] for i in range(len(cases))]
    elif o.lyapunov:  # the twins are measured at chunk ends: one period length per group
        groups = [[i for i in range(len(cases)) if spp[i] == n] for n in dict.fromkeys(spp)]
    else:
        groups = [list(range(len(cases)))]
    sections = np.empty((len(cases), o.n_periods + 1, 4))
    lyap = np.full(len(cases), np.nan)
    left = np.zeros(len(cases), dtype=bool)
    n_min = np.empty(len(cases))
    first = np.full(len(cases), np.nan)
    last_full: list[Any] = [None] * len(cases)
    start_state = None
    with mujoco.rollout.Rollout(nthread=nthread) as pool:
        for group in groups:
            gm = [models[i] for i in group]
            init = np.stack(
                [
                    R.initial_state(m, o.theta0)
                    if starts is None
                    else R.initial_state(m, o.theta0, starts[i], cases[i].physical)
                    for m, i in zip(gm, group)
                ]
            )
            if initial_full_states is not None:
                init = np.array([initial_full_states[i] for i in group], dtype=float)
                init[:, 0] = 0.0  # the controls start at t = 0
            if o.continuation and start_state is not None:
                init[0, 1:] = start_state[1:]
                init[0, 0] = 0.0
                init[0, R.QPOS + Robot.QPOS_X] = 0.0
            res = R.rollout_group(
                pool, gm, [cases[i] for i in group], init, o.n_transient, o.n_periods, o.lyapunov, nthread, chunk_steps
            )
            for k, i in enumerate(group):
                sections[i], lyap[i], left[i] = res.sections[k], res.lyapunov[k], res.left_floor[k]
                p = cases[i].physical
                n_min[i] = res.min_normal_force[k] / (p.m * p.g)
                first[i] = res.first_liftoff_step[k] / spp[i] if res.first_liftoff_step[k] >= 0 else np.nan
                last_full[i] = res.last_state[k]
            start_state = res.last_state[0]
            if o.progress is not None:
                o.progress(len(group))
    return SweepRun(sections, lyap, left, n_min, first, np.stack(last_full))
