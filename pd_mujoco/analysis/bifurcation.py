"""Orbit (bifurcation) diagrams over one parameter, and maps over two, of the open-loop robot.

In the spirit of ChaosTools.jl's `orbitdiagram`: per parameter value, the stroboscopic
section (theta, theta', X, X') after `n_transient` excitation periods for `n_periods`
periods, the mean progression per period (units of l), and the classification of
`classify.classify_orbit` (period-k / quasi-periodic / chaotic; drifting or in place).
The swept parameter may be "h" or "omega" (the excitation), a `Params` field (M, m, l, g,
mu, k, c) or an Eq. 6 group (lambda_, rho, nu); the others stay at `fixed` (defaults: the
paper's Section V values, h = 1, omega = 1.7). `continuation=True` starts each value from
the last state of the previous one (so the order of `values` decides the sweep direction,
up or down, exposing hysteresis); otherwise every value starts at rest at theta0.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..engines.exact import NORMAL_FORCES
from ..engines.mujoco.model import ContactSettings
from ..engines.setup import RunSetup
from ..engines.sweeps import Case, SweepOptions, SweepRun, kernel_params, run_kernel, run_mujoco, sweep_engine
from ..params import NONDIMENSIONAL_FIELDS, PARAM_FIELDS, Params
from ..targets.excitation import EXCITATION_MODES, Excitation
from . import classify as C

__all__ = [
    "SWEEPABLE",
    "PAPER_WINDOWS",
    "PAPER_RANGES",
    "OrbitDiagram",
    "orbit_diagram",
    "parameter_map",
    "class_windows",
    "classify_run",
    "diverged",
    "DIVERGED",
    "DIVERGED_BOUND",
    "diagram_windows",
    "make_case",
    "time_history",
    "VARIANTS",
    "engine_variants",
    "variant_windows",
]

SWEEPABLE = ("h", "omega") + PARAM_FIELDS + NONDIMENSIONAL_FIELDS


def make_case(
    fixed: dict,
    *,
    excitation_mode: str = "motor_angle",
    normal_force: str = "newtonian",
    system: str = "viscoelastic",
    base: Params | None = None,
) -> Case:
    """A `Case` from {name: value} over `SWEEPABLE` (missing: paper values, h = 1, omega = 1.7)."""
    unknown = sorted(set(fixed) - set(SWEEPABLE))
    if unknown:
        raise ValueError(f"unknown parameter {unknown[0]!r}; known: {', '.join(SWEEPABLE)}")
    if excitation_mode not in EXCITATION_MODES:
        raise ValueError(f"excitation mode must be one of {EXCITATION_MODES}, got {excitation_mode!r}")
    base = Params.paper() if base is None else base
    changes = {k: v for k, v in fixed.items() if k not in ("h", "omega")}
    params = base.replace(**changes) if changes else base
    exc = Excitation(h=float(fixed.get("h", 1.0)), omega=float(fixed.get("omega", 1.7)), mode=excitation_mode)
    return Case(params, exc, normal_force, system)


@dataclass
class OrbitDiagram:
    """Result of `orbit_diagram`.

    Attributes:
        param: the swept parameter's name.
        values: (V,) its values, in the order run.
        sections: (V, n_periods + 1, 4) section states (theta [rad], theta' [1/tau], X [l], X' [1/tau]).
        progression: (V,) mean progression per period [l] (X at the last section minus X at the first, / n_periods).
        lyapunov: (V,) largest Lyapunov exponent [1/tau] (NaN when not asked).
        classes: per value, {'class', 'period', 'drifting'} (`classify.classify_orbit`; class
            "diverged" for a run that blew up, see `diverged`, its progression NaN).
        settings: everything needed to reproduce and read it (engine, tolerances, fixed values...).
    """

    param: str
    values: np.ndarray
    sections: np.ndarray
    progression: np.ndarray
    lyapunov: np.ndarray
    classes: list
    settings: dict = field(default_factory=dict)

    @property
    def periods(self) -> list:
        return [c["period"] for c in self.classes]


def _check_contact(engine: str, contact) -> None:
    if contact is not None and engine != "mujoco":
        raise ValueError(f"contact settings apply to engine 'mujoco' only, not {engine!r}")


def _check_counts(n_transient, n_periods):
    for name, v in (("n_transient", n_transient), ("n_periods", n_periods)):
        if isinstance(v, bool) or int(v) != v or v < (0 if name == "n_transient" else 2):
            raise ValueError(f"{name} must be an integer >= {0 if name == 'n_transient' else 2}, got {v!r}")


def orbit_diagram(
    param: str,
    values: ArrayLike,
    *,
    fixed: dict | None = None,
    engine: str = "kernel",
    excitation_mode: str = "motor_angle",
    normal_force: str = "newtonian",
    system: str = "viscoelastic",
    n_transient: int = 100,
    n_periods: int = 100,
    continuation: bool = False,
    lyapunov: bool = False,
    theta0: float = -math.pi / 3,
    workers: int | None = None,
    steps_per_period: int = 256,
    tol: float = C.DEFAULT_TOL,
    max_period: int = C.DEFAULT_MAX_PERIOD,
    lyapunov_tol: float = C.DEFAULT_LYAPUNOV_TOL,
    drift_tol: float = C.DEFAULT_DRIFT_TOL,
    contact: ContactSettings | None = None,
    progress: Callable[[int], None] | None = None,
) -> OrbitDiagram:
    """The orbit diagram of `param` over `values` (see the module docstring).

    Args:
        param: one of `SWEEPABLE`.
        values: (V,) finite values, V >= 1, run in this order.
        fixed: the other parameters {name: value}; `param` must not be among them.
        engine: "kernel" (the compiled kernel) or "mujoco" (mujoco.rollout).
        steps_per_period: the kernel's RK4 steps per period (MuJoCo uses its timestep).
        contact: MuJoCo's contact and solver settings (engine "mujoco" only; default
            `ContactSettings()`: RK4 at 0.5 ms).
        progress: called with the number of values just finished.
    """
    if param not in SWEEPABLE:
        raise ValueError(f"unknown parameter {param!r}; known: {', '.join(SWEEPABLE)}")
    engine = sweep_engine(engine)
    _check_contact(engine, contact)
    values = np.asarray(values, dtype=float).reshape(-1)
    if len(values) == 0 or not np.all(np.isfinite(values)):
        raise ValueError(f"values must be a non-empty array of finite numbers, got {values!r}")
    _check_counts(n_transient, n_periods)
    fixed = dict(fixed or {})
    if param in fixed:
        raise ValueError(f"{param!r} is both swept and fixed")
    cases = [
        make_case({**fixed, param: float(v)}, excitation_mode=excitation_mode, normal_force=normal_force, system=system)
        for v in values
    ]
    options = SweepOptions(
        int(n_transient),
        int(n_periods),
        continuation=continuation,
        lyapunov=lyapunov,
        theta0=theta0,
        workers=workers,
        progress=progress,
    )
    if engine == "kernel":
        run = run_kernel(cases, options, steps_per_period=steps_per_period)
    else:
        run = run_mujoco(cases, options, contact=contact)
    progression, classes = classify_run(
        run, tol=tol, max_period=max_period, lyapunov_tol=lyapunov_tol, drift_tol=drift_tol
    )
    progression = np.array(progression, dtype=float)
    for i in np.flatnonzero(diverged(run.sections)):
        classes[i] = {"class": DIVERGED, "period": None, "drifting": False}
        progression[i] = np.nan
    if engine == "kernel":
        integrator = f"RK4, fixed step 2 pi / (omega {steps_per_period:d}), stick-slip switches located in the step"
    else:
        cs = ContactSettings() if contact is None else contact
        integrator = (
            f"MuJoCo {cs.integrator}, timestep {1e3 * cs.timestep:g} ms, {cs.cone} cone, soft contact "
            f"solref ({cs.solref_timeconst:g} s, {cs.solref_dampratio:g})"
        )
    settings = dict(
        param=param,
        engine=engine,
        excitation_mode=excitation_mode,
        normal_force=normal_force,
        system=system,
        n_transient=int(n_transient),
        n_periods=int(n_periods),
        continuation=bool(continuation),
        theta0=theta0,
        fixed=fixed,
        integrator=integrator,
        contact=None if engine == "kernel" else dataclasses.asdict(cs),
        period_tol=tol,
        period_tol_meaning="max-norm over (theta [rad], theta' [1/tau], X' [1/tau])",
        max_period=max_period,
        lyapunov_tol=lyapunov_tol,
        drift_tol=drift_tol,
    )
    return OrbitDiagram(param, values, run.sections, progression, run.lyapunov, classes, settings)


#: The class of a run that blew up (`diverged`): its numbers mean nothing and are not reported.
DIVERGED = "diverged"
#: A section state component beyond this magnitude (rad, 1/tau, l) counts as blown up.
DIVERGED_BOUND = 1e9


def diverged(sections: np.ndarray) -> np.ndarray:
    """(V,) bool: which runs of (V, n, 4) sections blew up (a value not finite, or beyond
    `DIVERGED_BOUND`)."""
    s = np.asarray(sections, dtype=float)
    s = s.reshape(len(s), -1)
    with np.errstate(invalid="ignore"):
        return ~np.all(np.isfinite(s) & (np.abs(s) <= DIVERGED_BOUND), axis=1)


def classify_run(
    run: SweepRun,
    *,
    tol: float = C.DEFAULT_TOL,
    max_period: int = C.DEFAULT_MAX_PERIOD,
    lyapunov_tol: float = C.DEFAULT_LYAPUNOV_TOL,
    drift_tol: float = C.DEFAULT_DRIFT_TOL,
) -> tuple[np.ndarray, list[dict]]:
    """Mean progression per period (V,) [l] and the classes (V dicts, `classify.classify_orbit`,
    "left-floor" where the base left the floor) of an engine's `SweepRun`.

    The period test runs over (theta, theta', X') at the sections (X drifts).
    """
    n_periods = run.sections.shape[1] - 1
    progression = (run.sections[:, -1, 2] - run.sections[:, 0, 2]) / n_periods
    classes = []
    for i in range(len(progression)):
        if run.left_floor[i]:
            classes.append({"class": "left-floor", "period": None, "drifting": False})
            continue
        pts = run.sections[i][:, [0, 1, 3]]
        classes.append(
            C.classify_orbit(
                pts,
                progression[i],
                run.lyapunov[i],
                tol=tol,
                max_period=max_period,
                lyapunov_tol=lyapunov_tol,
                drift_tol=drift_tol,
            )
        )
    return progression, classes


def _label(c: dict) -> str:
    return f"period-{c['period']}" if c["class"] == "periodic" else c["class"]


def class_windows(values: ArrayLike, classes: Sequence[dict]) -> list:
    """Maximal runs of consecutive values with the same label ('period-1', 'chaotic', ...).

    Returns a list of {'class', 'start', 'stop', 'count'} in the order of `values`.
    """
    out: list[dict[str, Any]] = []
    for v, c in zip(np.asarray(values, dtype=float), classes):
        lab = _label(c)
        if out and out[-1]["class"] == lab:
            out[-1]["stop"] = float(v)
            out[-1]["count"] += 1
        else:
            out.append({"class": lab, "start": float(v), "stop": float(v), "count": 1})
    return out


def diagram_windows(diagram: OrbitDiagram) -> list:
    """`class_windows` of a diagram in increasing parameter order (whatever order it ran in)."""
    order = np.argsort(diagram.values, kind="stable")
    return class_windows(diagram.values[order], [diagram.classes[i] for i in order])


#: The readings of the paper the comparison covers: (excitation mode, normal-force variant).
VARIANTS = tuple((e, n) for e in ("motor_angle", "torque") for n in NORMAL_FORCES)


def engine_variants(engine: str) -> tuple:
    """The `VARIANTS` an engine can run (MuJoCo's contact force is the newtonian one)."""
    return tuple(v for v in VARIANTS if engine != "mujoco" or v[1] == "newtonian")


def variant_windows(param: str, values: ArrayLike, done: OrbitDiagram | None = None, **kw: Any) -> list:
    """The class windows of `param` over `values` under every reading in `VARIANTS`.

    Runs `orbit_diagram(param, values, excitation_mode=..., normal_force=..., **kw)` for each
    (the readings of `engine_variants`; `done` is reused for the reading it was run with).
    Returns a list of {'excitation_mode', 'normal_force', 'windows', 'paper_windows'}.
    """
    out = []
    for exc, nf in engine_variants(sweep_engine(kw.get("engine", "kernel"))):
        if done is not None and (done.settings["excitation_mode"], done.settings["normal_force"]) == (exc, nf):
            d = done
        else:
            d = orbit_diagram(param, values, excitation_mode=exc, normal_force=nf, **kw)
        out.append(
            {
                "excitation_mode": exc,
                "normal_force": nf,
                "windows": diagram_windows(d),
                "paper_windows": PAPER_WINDOWS.get(param),
            }
        )
    return out


def parameter_map(h_values: ArrayLike, omega_values: ArrayLike, **kw: Any) -> dict:
    """Period and mean progression over the (h, omega) grid.

    Runs `orbit_diagram("h", h_values, fixed={"omega": w}, ...)` for each omega (keywords
    passed on). Returns {'h': (H,), 'omega': (W,), 'period': (W, H) int, 0 where not
    periodic, 'progression': (W, H) [l per period], 'classes': (W, H) labels}.
    """
    h_values = np.asarray(h_values, dtype=float)
    omega_values = np.asarray(omega_values, dtype=float)
    fixed = dict(kw.pop("fixed", {}) or {})
    period = np.zeros((len(omega_values), len(h_values)), dtype=int)
    prog = np.zeros(period.shape)
    labels = np.empty(period.shape, dtype=object)
    for j, w in enumerate(omega_values):
        d = orbit_diagram("h", h_values, fixed={**fixed, "omega": float(w)}, **kw)
        period[j] = [p or 0 for p in d.periods]
        prog[j] = d.progression
        labels[j] = [_label(c) for c in d.classes]
    return {"h": h_values, "omega": omega_values, "period": period, "progression": prog, "classes": labels}


#: The ranges the paper's Figs. 5 and 7 sweep (the scripts' default ranges).
PAPER_RANGES = {"h": (0.15, 2.1), "omega": (0.15, 3.1)}

#: The paper's Section IV statements (SPEC "Paper values"), for side-by-side reports only.
PAPER_WINDOWS = {
    "h": {"period-1": [0.15, 1.174], "chaotic": [1.174, 2.1], "held_fixed": "not stated"},
    "omega": {"chaotic": [0.15, 1.575], "period-1": [1.575, 3.1], "held_fixed": "not stated"},
}


def time_history(
    case: Case,
    n_periods: int,
    *,
    engine: str = "kernel",
    theta0: float = -math.pi / 3,
    steps_per_period: int = 256,
    contact: ContactSettings | None = None,
) -> dict:
    """A run from rest, recorded: {'tau' (n,), 'theta' [rad], 'theta_dot' [1/tau], 'X' [l],
    'X_dot' [1/tau], 'period_tau' (the excitation period 2 pi / omega)}.

    engine: as `orbit_diagram`; contact: MuJoCo's settings, as `orbit_diagram`.
    """
    engine = sweep_engine(engine)
    _check_contact(engine, contact)
    if engine == "kernel":
        from ..engines import kernel_runs as KR

        tau, y, _, _ = KR.simulate_history([theta0, 0, 0, 0], kernel_params(case), steps_per_period, n_periods)
        return {
            "tau": tau,
            "theta": y[:, 0],
            "theta_dot": y[:, 1],
            "X": y[:, 2],
            "X_dot": y[:, 3],
            "period_tau": 2 * math.pi / case.excitation.omega,
        }
    from ..engines.mujoco.run import simulate_mujoco

    p = case.physical
    traj = simulate_mujoco(
        RunSetup(
            case.params,
            duration=n_periods * case.excitation.period(p),
            system=case.system,
            contact=ContactSettings() if contact is None else contact,
            start=(theta0, 0.0, 0.0, 0.0),
        ),
        inputs=lambda t: case.excitation.inputs(t, p),
        record_every=5,
    )
    nd = p.nondimensional()
    theta, theta_dot, X, X_dot = nd.state_to_tau(traj.theta, traj.theta_dot, traj.x, traj.x_dot)
    return {
        "tau": nd.time_to_tau(traj.t),
        "theta": theta,
        "theta_dot": theta_dot,
        "X": X,
        "X_dot": X_dot,
        "period_tau": 2 * math.pi / case.excitation.omega,
    }
