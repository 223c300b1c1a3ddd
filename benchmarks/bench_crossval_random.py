"""MuJoCo against the exact engine on random valid parameter sets (issue 34): each set within
the crossval's bounds, or stopped at a documented lift-off, or refused with the reason.

    python benchmarks/bench_crossval_random.py [--sets 30] [--seed 0] [--periods 2]

Each set is drawn (numpy's default_rng(--seed)) inside `pd_mujoco.checks.RANGES`:
l [m], g [m/s^2], m [kg] and the mass ratio lambda_ log-uniform over their rows, mu uniform
over [0, 2], rho over [1e-2, 1e4] and nu over [1e-2, 100] log-uniform (their rows start at 0),
the Eq. 7 motor-angle excitation's h [rad] log-uniform over [0.01, 10] and omega over
[0.1, 10] (its row reaches 100, but at omega = 0.01 two periods are thousands of seconds);
a draw that `Params` refuses (M outside its row) is drawn again. Each runs from the paper's
start (theta = -pi/3 at rest) for --periods excitation periods through
`pd_mujoco.analysis.crossval.run_scenario`, with the step and contact the robot's time
scales need (`check_settings`). Outcomes, printed per set with its errors over its bounds:

- passed: theta within `THETA_BOUND_RAD`, x within `x_bound_m` (of the x range and the rod's
  length), MuJoCo's base on the floor wherever the exact one is;
- lift-off at t: the exact engine's normal force reaches zero at t (`NegativeNormalForce`,
  the model no longer applies); the set is then run again up to the last MuJoCo step before
  t and compared up to the first lift-off of either engine. MuJoCo's base may leave the floor
  first, but only once the exact N has fallen below `LIFTOFF_MARGIN` = 0.5 of the weight
  (M + m) g: there MuJoCo's elliptic cone, which adds normal force in proportion to mu b |v_t|
  (models/README.md), lifts a slipping base whose load has mostly gone a few contact time
  constants early (set 11 of seed 0: at 0.39 (M + m) g, 1 ms before the exact lift-off). The
  lift-off counts as documented only if the part compared is within the bounds and MuJoCo's
  base left no earlier;
- refused: `check_settings` refuses the robot with the reason (its fastest rate needs a step
  below `MIN_TIMESTEP`, or the floor would give more than `MAX_FLOOR_GIVE_L` of the rod under
  the start's load: `pd_mujoco.engines.mujoco.time_scales`);
- FAILED: a bound exceeded with no documented reason.

Exits 1 if any set FAILED. Seed 0 at the defaults: 627 s on the shared 2-core machine at a
load of about 3, 1244 s at a load of 12 (docs/contact.md).
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np
from _common import parser, tee_output

from pd_mujoco import Params
from pd_mujoco.analysis.crossval import (
    THETA_BOUND_RAD,
    Scenario,
    ScenarioResult,
    check_settings,
    run_scenario,
    x_bound_m,
)
from pd_mujoco.checks import RANGES
from pd_mujoco.engines.exact import NegativeNormalForce
from pd_mujoco.targets.excitation import Excitation

#: log-uniform draw bounds of the rows that start at 0 or reach beyond a short run (module docstring).
RHO = (1e-2, RANGES["rho"].high)
NU = (1e-2, RANGES["nu"].high)
H = (1e-2, RANGES["h"].high)
OMEGA = (0.1, 10.0)
#: Where the exact engine lifts off, MuJoCo's base may leave the floor first only once the exact
#: normal force has fallen below this share of the weight (M + m) g (module docstring).
LIFTOFF_MARGIN = 0.5


def _log_uniform(rng: np.random.Generator, lo: float, hi: float) -> float:
    return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))


def draw_set(rng: np.random.Generator) -> tuple[Params, Excitation]:
    """One valid (Params, Excitation) drawn as the module docstring says."""
    while True:
        try:
            p = Params.from_nondimensional(
                lambda_=_log_uniform(rng, RANGES["lambda_"].low, RANGES["lambda_"].high),
                rho=_log_uniform(rng, *RHO),
                nu=_log_uniform(rng, *NU),
                mu=float(rng.uniform(RANGES["mu"].low, RANGES["mu"].high)),
                m=_log_uniform(rng, RANGES["m"].low, RANGES["m"].high),
                l=_log_uniform(rng, RANGES["l"].low, RANGES["l"].high),
                g=_log_uniform(rng, RANGES["g"].low, RANGES["g"].high),
            )
        except ValueError:
            continue
        return p, Excitation(_log_uniform(rng, *H), _log_uniform(rng, *OMEGA))


def draw_sets(n: int, seed: int) -> list[tuple[Params, Excitation]]:
    """The first `n` sets of `seed`."""
    rng = np.random.default_rng(seed)
    return [draw_set(rng) for _ in range(n)]


def _errors(summary: dict, l_m: float) -> dict:
    x_bound = x_bound_m(summary["x_range_m"], l_m)
    return {
        "theta_err_rad": summary["max_abs_theta_err_rad"],
        "theta_over_bound": summary["max_abs_theta_err_rad"] / THETA_BOUND_RAD,
        "x_err_m": summary["max_abs_x_err_m"],
        "x_bound_m": x_bound,
        "x_over_bound": summary["max_abs_x_err_m"] / x_bound,
        "steps_off_floor": summary["steps_off_floor_mujoco"],
        "passed": summary["passed"],
    }


def _errors_to_liftoff(res: ScenarioResult, weight: float) -> dict:
    """The errors of a run that ends at the exact engine's lift-off, up to the first lift-off of
    either engine (module docstring): MuJoCo's base may leave the floor first only where the
    exact N is below `LIFTOFF_MARGIN` of the weight."""
    mj, ref = res.mujoco, res.reference
    n = min(len(mj), len(ref))
    off = np.nonzero((mj.normal_force[:n] <= 0) & (ref.normal_force[:n] > 0))[0]
    k = int(off[0]) if off.size else n
    early = k < n and ref.normal_force[k] >= LIFTOFF_MARGIN * weight  # MuJoCo's hop while the floor still carries
    theta_err = float(np.max(np.abs(mj.theta[:k] - ref.theta[:k]))) if k else 0.0
    x_err = float(np.max(np.abs(mj.x[:k] - ref.x[:k]))) if k else 0.0
    x_bound = x_bound_m(float(np.ptp(ref.x[:k])) if k else 0.0, ref.params.l)
    return {
        "theta_err_rad": theta_err,
        "theta_over_bound": theta_err / THETA_BOUND_RAD,
        "x_err_m": x_err,
        "x_bound_m": x_bound,
        "x_over_bound": x_err / x_bound,
        "steps_off_floor": int(early),
        "compared_s": float(ref.t[k - 1]) if k else 0.0,
        "normal_force_end_weights": float(ref.normal_force[k - 1] / weight) if k else float("nan"),
        "mujoco_first": k < n,
        "passed": bool(theta_err <= THETA_BOUND_RAD and x_err <= x_bound and not early),
    }


def check_set(params: Params, ex: Excitation, periods: float, name: str = "random") -> dict:
    """The outcome of one set: {"outcome": "passed" | "lift-off" | "refused" | "FAILED",
    "documented": bool (False only for FAILED), "reason", "liftoff_s", and the errors
    (theta [rad], x [m], each over its bound) of the run compared}."""
    sc = Scenario(name, params, ex)
    try:
        model = check_settings(periods, (sc,))[name]
    except ValueError as err:
        return {"outcome": "refused", "documented": True, "reason": str(err)}
    try:
        res = run_scenario(sc, periods, model=model)
    except NegativeNormalForce as err:
        t_lift = err.time
        out = {"outcome": "lift-off", "liftoff_s": t_lift, "reason": str(err)}
        # up to the last whole step before the lift-off (the exact engine's record may not reach it)
        before = (t_lift - 1.01 * model.opt.timestep) / ex.period(params)
        try:
            if before <= 0:
                raise ValueError(f"the lift-off at {t_lift:.4g} s comes within the first MuJoCo step")
            res = run_scenario(sc, before)
        except ValueError as err2:  # too short for two steps: nothing before the lift-off to compare
            return {**out, "documented": True, "compared_s": 0.0, "note": str(err2)}
        errs = _errors_to_liftoff(res, (params.M + params.m) * params.g)
        ok = errs["passed"]
        return {**out, **errs, "documented": ok, "outcome": "lift-off" if ok else "FAILED"}
    except ValueError as err:  # MuJoCo diverged: not a documented outcome
        return {"outcome": "FAILED", "documented": False, "reason": str(err)}
    errs = _errors(res.summary, params.l)
    return {**errs, "outcome": "passed" if errs["passed"] else "FAILED", "documented": errs["passed"]}


def describe(i: int, params: Params, ex: Excitation, r: dict) -> str:
    """One printed line per set."""
    nd = params.nondimensional()
    head = (
        f"set {i:2d}: l={params.l:.3g} m g={params.g:.3g} m/s^2 m={params.m:.3g} kg lambda={nd.lambda_:.3g} "
        f"mu={params.mu:.3g} rho={nd.rho:.3g} nu={nd.nu:.3g} h={ex.h:.3g} omega={ex.omega:.3g}"
    )
    if r["outcome"] == "refused":
        return f"{head}\n    refused: {r['reason']}"
    errs = ""
    if "theta_err_rad" in r:
        errs = (
            f"theta err {r['theta_err_rad']:.3g} rad ({r['theta_over_bound']:.2f} of bound), "
            f"x err {1e3 * r['x_err_m']:.3g} mm ({r['x_over_bound']:.2f} of {1e3 * r['x_bound_m']:.3g} mm)"
            + (f", {r['steps_off_floor']} steps off the floor" if r["steps_off_floor"] else "")
        )
    if "liftoff_s" in r:
        what = "lift-off" if r["documented"] else "FAILED before the lift-off"
        before = f"compared to t = {r['compared_s']:.4g} s"
        if "normal_force_end_weights" in r:
            who = "MuJoCo's base leaves first" if r["mujoco_first"] else "the last step before it"
            before += f" ({who}, the exact N at {r['normal_force_end_weights']:.3g} (M + m) g)"
        return f"{head}\n    {what} at t = {r['liftoff_s']:.4g} s; {before}: {errs or 'too short to compare'}"
    if r["outcome"] == "FAILED" and not errs:
        return f"{head}\n    FAILED: {r['reason']}"
    return f"{head}\n    {r['outcome']}: {errs}"


def main(argv: list[str] | None = None) -> int:
    ap = parser(__doc__)
    ap.add_argument("--sets", type=int, default=30, help="random parameter sets (default 30)")
    ap.add_argument("--seed", type=int, default=0, help="numpy seed of the draw (default 0)")
    ap.add_argument("--periods", type=float, default=2.0, help="excitation periods per set (default 2)")
    args = ap.parse_args(argv)
    if args.sets < 1 or not (args.periods > 0 and math.isfinite(args.periods)):
        ap.error("--sets must be >= 1 and --periods a positive number")
    tee_output("bench_crossval_random", not args.no_save)
    counts: dict[str, int] = {}
    t0 = time.perf_counter()
    for i, (p, ex) in enumerate(draw_sets(args.sets, args.seed)):
        r = check_set(p, ex, args.periods, name=f"set{i}")
        counts[r["outcome"]] = counts.get(r["outcome"], 0) + 1
        print(describe(i, p, ex, r), flush=True)
    print(
        f"{args.sets} sets (seed {args.seed}, {args.periods:g} periods) in {time.perf_counter() - t0:.0f} s: "
        + ", ".join(f"{n} {k}" for k, n in sorted(counts.items()))
    )
    return 1 if counts.get("FAILED") else 0


if __name__ == "__main__":
    sys.exit(main())
