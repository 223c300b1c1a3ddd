"""Computing atlas points: one chunk of grid points on the compiled kernel, attractors, labels,
and the check of the kernel against the exact engine."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from ..analysis import settle as S
from ..analysis.bifurcation import make_case
from ..engines.mujoco.model import ContactSettings
from ..engines.setup import RunSetup
from ..engines.sweeps import block_advance, kernel_params
from .spec import AXES, DEFAULTS, LABELS, NUMERIC_AXES, SECTION_SAMPLES, AtlasSpec

__all__ = ["compute_chunk", "engine_check", "warm_kernel"]


def warm_kernel() -> None:
    """Load (or compile, the first time on a machine) the numba kernel in this process: a Dask
    worker runs it once as it starts (`executor.warm_up`). It runs the atlas's default point
    (the paper's robot, h = 1, omega = 1.7) for two periods on one thread; the thread count
    in force before is restored (the points themselves run on one thread through
    `block_advance`)."""
    from ..engines import kernel_runs as KR

    y0 = np.array([[-math.pi / 3, 0.0, 0.0, 0.0]])
    par = kernel_params(make_case({}))[None]  # Params.paper(), h = 1, omega = 1.7
    with KR.threads(1):
        KR.run_batch(y0, par, 8, 1, 2, 1e-8)


def _chunk_points(spec: AtlasSpec, index: int) -> list[dict]:
    """The parameter dicts of chunk `index`'s points, in C order over the chunk's block."""
    region = spec.chunk_region(index)
    ranges = [range(s.start, s.stop) for s in region.values()]
    base = {n: spec.fixed.get(n, DEFAULTS[n]) for n in AXES}
    out = []
    for idx in np.ndindex(*[len(r) for r in ranges]):
        p = dict(base)
        for (name, values), r, i in zip(spec.axes, ranges, idx):
            p[name] = values[r[i]]
        out.append(p)
    return out


def _same_attractor(a: np.ndarray, b: np.ndarray, tol: float) -> bool:
    """Does b's last section point lie within tol (max-norm) of some section point of a, or
    a's of b? a, b: (n, 3) sections over (theta, theta', X')."""
    return bool(np.min(np.max(np.abs(a - b[-1]), axis=1)) <= tol or np.min(np.max(np.abs(b - a[-1]), axis=1)) <= tol)


def _attractors(runs, tol: float) -> tuple[int, float]:
    """(distinct attractors, share of starts on start 0's) of one point's K runs.

    runs: K section arrays (n, 3), or None where the start left the floor (all such starts
    are one outcome)."""
    reps: list[np.ndarray] = []
    labels: list[int] = []
    for sec in runs:
        if sec is None:
            labels.append(-1)
            continue
        for i, r in enumerate(reps):
            if _same_attractor(r, sec, tol):
                labels.append(i)
                break
        else:
            reps.append(sec)
            labels.append(len(reps) - 1)
    return len(set(labels)), labels.count(labels[0]) / len(labels)


def _settle_runs(spec: AtlasSpec, cases, y0) -> list:
    """`settle.settle` of `cases` from the states y0 (one per case) on the atlas's engine."""
    advance = block_advance(cases, spec.engine, steps_per_period=spec.steps_per_period, workers=1)
    period_tau = [2 * math.pi / c.excitation.omega for c in cases]
    return S.settle(advance, y0, int(spec.n_transient), period_tau, spec.rules(), lyapunov=spec.lyapunov, coords=_COLS)


_COLS = [0, 1, 3]  # the classified coordinates: theta, theta', X' (X drifts)


def compute_chunk(spec: AtlasSpec, index: int) -> dict:
    """Compute chunk `index` of `spec` in this process (one thread). Returns {variable:
    array of the chunk's block shape (+ (SECTION_SAMPLES,) for theta_section)}."""
    return _assemble(spec, index, [compute_part(spec, index)])


def compute_part(spec: AtlasSpec, index: int, part: int = 0, parts: int = 1) -> dict:
    """Compute the points part, part + parts, part + 2 parts, ... (C order over the block)
    of chunk `index` in this process (one thread): one Dask task's share of a chunk. A point's
    values do not depend on the others computed with it. Returns {variable: array (n,)
    (+ (SECTION_SAMPLES,) for theta_section)} over those n points, in that order."""
    points = _chunk_points(spec, index)[part::parts]
    cases = [
        make_case({n: p[n] for n in NUMERIC_AXES}, excitation_mode=p["excitation"], normal_force=p["normal_force"])
        for p in points
    ]
    y0 = spec.start_states()
    main = _settle_runs(spec, cases, np.repeat(y0[:1], len(cases), 0))
    ns = min(SECTION_SAMPLES, int(spec.n_periods) + 1)
    theta = np.full((len(cases), SECTION_SAMPLES), np.nan)
    prog = np.full(len(cases), np.nan)
    for i, r in enumerate(main):
        if r.cls != "diverged":
            theta[i, :ns] = r.last[-ns:, 0]
            prog[i] = (r.last[-1, 2] - r.start[2]) / (r.periods_used - spec.n_transient)
    diverged = np.array([r.cls == "diverged" for r in main])
    out = {
        "class": np.array([LABELS.index(r.cls) for r in main], dtype=np.int8),
        "period": np.array([r.period or 0 for r in main], dtype=np.int16),
        "progression": prog,
        "lyapunov": np.array([r.lyapunov for r in main], dtype=float),
        "theta_section": theta,
        "min_normal_force": np.where(diverged, np.nan, [r.min_normal_force for r in main]),
        # the settle-then-decide variables (SETTLE_VARIABLES)
        "periods_used": np.array([r.periods_used for r in main], dtype=np.int32),
        "lyapunov_lo": np.array([r.lyapunov_lo for r in main], dtype=float),
        "lyapunov_hi": np.array([r.lyapunov_hi for r in main], dtype=float),
        "first_liftoff": np.array([r.first_liftoff for r in main], dtype=float),
    }
    if spec.starts > 1:
        k = spec.starts - 1
        extra = _settle_runs(spec, cases * k, np.repeat(y0[1:], len(cases), 0))
        attractors = np.empty(len(cases), dtype=np.int16)
        basin = np.empty(len(cases))
        off = ("left-floor", "diverged")
        for i in range(len(cases)):
            runs = [None if main[i].cls in off else main[i].last[:, _COLS]]
            for j in range(k):
                r = extra[j * len(cases) + i]
                runs.append(None if r.cls in off else r.last[:, _COLS])
            attractors[i], basin[i] = _attractors(runs, spec.tol)
        out["attractors"] = attractors
        out["basin_fraction"] = basin
    return out


def _assemble(spec: AtlasSpec, index: int, results: list) -> dict:
    """Chunk `index`'s {variable: array of its block shape (+ (SECTION_SAMPLES,))} from the
    `compute_part` results of its parts 0, 1, ..., len(results) - 1."""
    block = tuple(s.stop - s.start for s in spec.chunk_region(index).values())
    out = {}
    for name, first in results[0].items():
        v = np.empty((int(np.prod(block)),) + first.shape[1:], dtype=first.dtype)
        for part, r in enumerate(results):
            v[part :: len(results)] = r[name]
        out[name] = v.reshape(block + first.shape[1:])
    return out


def _exact_advance(case) -> Callable:
    """The `settle.settle` advance of one case on the exact stick-slip ODE
    (`pd_mujoco.engines.exact`, DOP853 with located events), period by period, the Benettin
    twin at `engines.benettin.LYAPUNOV_D0` renormalised once per period as the kernel does. The exact
    model stops where the base leaves the floor: it raises `NegativeNormalForce` there."""
    from ..engines import benettin as B
    from ..engines.benettin import LYAPUNOV_D0
    from ..engines.exact import simulate_reference

    p = case.physical
    nd = p.nondimensional()
    T = case.excitation.period(p)

    def inputs(t):
        return case.excitation.inputs(t, p)

    def period(y):
        """Advance the non-dimensional state y by one excitation period (from phase 0)."""
        theta, theta_dot, x, x_dot = nd.state_to_si(*y)
        tr = simulate_reference(
            RunSetup(
                p,
                duration=T,
                system=case.system,
                normal_force=case.normal_force,
                engine="exact",
                start=(theta, theta_dot, x, x_dot),
            ),
            inputs=inputs,
            sample_dt=T / 64,
        )
        y = np.array(nd.state_to_tau(tr.theta[-1], tr.theta_dot[-1], tr.x[-1], tr.x_dot[-1]))
        return y, float(np.min(tr.normal_force)) / (p.m * p.g)  # (sampled 64 times a period)

    def advance(index, states, twins, n, lyapunov):
        y = np.array(states[0], dtype=float)
        twin = None
        if lyapunov:
            twin = np.array(twins[0], dtype=float) if twins is not None else np.empty(4)
            if twins is None:
                B.start_twin(y, twin, LYAPUNOV_D0, B.START_AXES)
        sections = np.empty((1, n + 1, 4))
        sections[0, 0] = y
        n_min, log_sum = np.inf, 0.0
        for j in range(n):
            y, nj = period(y)
            n_min = min(n_min, nj)
            sections[0, j + 1] = y
            if lyapunov:
                twin, _ = period(twin)
                log_sum += B.renormalise(y, twin, LYAPUNOV_D0, B.SECTION_AXES)
        return S.Block(
            sections, (y if twin is None else twin)[None], np.array([log_sum]), np.array([n_min]), np.array([np.nan])
        )

    return advance


def engine_check(
    point: dict,
    *,
    n_transient: int = S.DEFAULT_TRANSIENT,
    n_periods: int = S.DEFAULT_BLOCK,
    max_periods: int = S.DEFAULT_MAX_PERIODS,
    lyapunov: bool = True,
    theta0: float = -math.pi / 3,
    engines: Sequence[str] = ("kernel", "mujoco", "exact"),
    contact: ContactSettings | None = None,
) -> dict:
    """One grid point (`point`: {name: value} over `AXES`, the rest `DEFAULTS`) classified on
    the numba kernel, on MuJoCo and on the exact reference ODE by the atlas's rules
    (`analysis.settle`: blocks of n_periods after n_transient, up to max_periods).

    Returns {engine: {'label', 'lyapunov' [1/tau], 'progression' [l per period],
    'min_normal_force' (N / (m g), the last block's), 'periods_used', 'theta_section' (the
    last 4 sections [rad])}}. `contact`: the mujoco engine's settings (`ContactSettings()` if
    None). The exact ODE stops at a lift-off: its label is then
    "left-floor" and its numbers NaN.
    """
    from ..engines.exact import NegativeNormalForce

    p = {**DEFAULTS, **point}
    case = make_case(
        {n: float(p[n]) for n in NUMERIC_AXES}, excitation_mode=p["excitation"], normal_force=p["normal_force"]
    )
    rules = S.SettleRules(block=int(n_periods), max_periods=int(max_periods))
    y0 = np.array([[theta0, 0.0, 0.0, 0.0]])
    period_tau = 2 * math.pi / case.excitation.omega
    out = {}
    for engine in engines:
        if engine in ("kernel", "mujoco"):
            advance = block_advance([case], engine, workers=1, contact=contact if engine == "mujoco" else None)
        elif engine == "exact":
            advance = _exact_advance(case)
        else:
            raise ValueError(f"engine must be kernel, mujoco or exact, got {engine!r}")
        try:
            r = S.settle(advance, y0, int(n_transient), period_tau, rules, lyapunov=lyapunov, coords=_COLS)[0]
        except NegativeNormalForce:
            out[engine] = {
                "label": "left-floor",
                "lyapunov": math.nan,
                "progression": math.nan,
                "min_normal_force": math.nan,
                "periods_used": 0,
                "theta_section": [math.nan] * 4,
            }
            continue
        used = r.periods_used - int(n_transient)
        out[engine] = {
            "label": f"period-{r.period}" if r.cls == "periodic" else r.cls,
            "lyapunov": float(r.lyapunov),
            "progression": float((r.last[-1, 2] - r.start[2]) / used),
            "min_normal_force": float(r.min_normal_force),
            "periods_used": int(r.periods_used),
            "theta_section": [float(v) for v in r.last[-4:, 0]],
        }
    return out
