"""Where the default contact's creep of a symmetric slip orbit comes from: each candidate
mechanism measured in isolation (models/README.md, "The known limit").

    python benchmarks/bench_creep.py [--periods N] [--step-counts K]

The orbit is `pd_mujoco.analysis.crossval.CREEP_ORBIT` (h = 1, omega = 2.4, the paper's values
otherwise, motor-angle reading), from the paper's start, stepped as the MuJoCo sweep engine
steps it (a whole, even number of steps per period, the forcing sampled at the step
midpoints). Creep: the mean progression per period [l] over the last 8 of --periods
(default 120); the exact model's is 0. Printed, each with everything else at the default:
- symmetry: the creep at periods 50-58 and at the end, and from the mirrored start
  (theta0 = +pi/3, the forcing half a period on): a mirror-image orbit creeps the other way;
- the friction regularisation: the creep against the friction damping b at three timesteps;
- the step at which a reversal is resolved: the creep over --step-counts step counts per
  period (default 12, from the nominal one up in steps of 2) for several (timestep, b);
- the asymmetry of N between the half-periods on the settled orbit;
- the normal row, the frictional rows' softness (impratio, impedance), the solver's
  tolerance and type, noslip, and the integrator.
About 15 minutes on one idle core.
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import mujoco.rollout
import numpy as np
from _common import parser, tee_output

from pd_mujoco import Params
from pd_mujoco.analysis.crossval import CREEP_ORBIT
from pd_mujoco.engines.mujoco.model import ContactSettings, Robot, build_model
from pd_mujoco.engines.mujoco.rollouts import mujoco_steps_per_period
from pd_mujoco.engines.mujoco.run import step_times
from pd_mujoco.targets.excitation import Excitation

DEFAULT = ContactSettings()
_STATE = mujoco.mjtState.mjSTATE_FULLPHYSICS


def orbit(
    contact: ContactSettings,
    periods: int,
    steps_per_period: int | None = None,
    mirrored: bool = False,
    options: dict | None = None,
):
    """(x at each period start (periods + 1,) [m], the last period's states (n + 1, nstate),
    the model) of the creep orbit under `contact` (and `options`, mjOption fields)."""
    p = Params.paper()
    h, omega = CREEP_ORBIT
    ex = Excitation(-h if mirrored else h, omega)  # -h: the forcing half a period on
    period = ex.period(p)
    model = build_model(p, contact=contact)
    for name, value in (options or {}).items():
        setattr(model.opt, name, value)
    n = steps_per_period or mujoco_steps_per_period(period, model.opt.timestep)
    model.opt.timestep = period / n
    data = mujoco.MjData(model)
    Robot(model, data).reset(theta=math.pi / 3 if mirrored else -math.pi / 3)
    start = np.empty(mujoco.mj_stateSize(model, _STATE))
    mujoco.mj_getState(model, data, start, _STATE)
    ctrl = ex.controls(step_times(0, periods * n, period / n), p)
    states, _ = mujoco.rollout.rollout(model, data, start[None], ctrl[None])
    states = np.concatenate([start[None], states[0]])
    return states[np.arange(periods + 1) * n, 1 + Robot.QPOS_X], states[-n - 1 :], model


def creep(x: np.ndarray, last: int = 8) -> float:
    """Mean progression per period [l] over the last `last` periods of x [m]."""
    return float((x[-1] - x[-1 - last]) / last / Params.paper().l)


def half_period_asymmetry(states: np.ndarray, model) -> tuple[float, float]:
    """(max, mean) of N(t) - N(t + T/2) [N] over one period's states (n + 1 rows)."""
    data = mujoco.MjData(model)
    normal = np.empty(len(states))
    for i, s in enumerate(states):
        mujoco.mj_setState(model, data, s, _STATE)
        mujoco.mj_forward(model, data)
        normal[i] = data.qfrc_constraint[Robot.QVEL_Z]
    half = (len(states) - 1) // 2
    diff = normal[:half] - normal[half : 2 * half]
    return float(np.max(np.abs(diff))), float(np.mean(diff))


def at_step(timestep: float, friction_damping: float) -> ContactSettings:
    """The default at `timestep` [s] with friction damping b [1/s]; the normal row's time
    constant stays 1 ms down to 0.5 ms steps and is two steps below."""
    tc = 0.001 if timestep >= 0.0005 else 2 * timestep
    return dataclasses.replace(DEFAULT, timestep=timestep, solref_timeconst=tc, friction_damping=friction_damping)


def main() -> None:
    ap = parser(__doc__)
    ap.add_argument("--periods", type=int, default=120)
    ap.add_argument("--step-counts", type=int, default=12)
    args = ap.parse_args()
    tee_output("bench_creep", not args.no_save)
    r = dataclasses.replace
    n_per = args.periods

    def c(contact, **kw):
        return f"{creep(orbit(contact, n_per, **kw)[0]):.2e}"

    x, _, _ = orbit(DEFAULT, 200)
    xm, _, _ = orbit(DEFAULT, 200, mirrored=True)
    print(
        f"symmetry: creep [l] periods 50-58 {creep(x[:59]):.5e}, 192-200 {creep(x):.5e}; mirrored start "
        f"{creep(xm[:59]):.5e}, {creep(xm):.5e}",
        flush=True,
    )

    print("friction regularisation: creep [l] against the friction damping b [1/s]")
    for dt, bs in (
        (0.0005, (250, 500, 1000, 1500, 2000)),
        (0.00025, (500, 1000, 2000, 4000)),
        (0.000125, (2000, 4000, 8000)),
    ):
        cells = [f"b {b}: {c(at_step(dt, b))}" for b in bs]
        print(f"  timestep {1e3 * dt:g} ms: " + ", ".join(cells), flush=True)

    print(f"the step at which a reversal is resolved: creep [l] over {args.step_counts} step counts per period")
    period = Excitation(*CREEP_ORBIT).period(Params.paper())
    for dt, b in ((0.0005, 2000), (0.0005, 1200), (0.00025, 1500), (0.00025, 1200), (0.0002, 1500)):
        cs = at_step(dt, b)
        n0 = mujoco_steps_per_period(period, dt)
        drift = [creep(orbit(cs, n_per, steps_per_period=n0 + 2 * k)[0]) for k in range(args.step_counts)]
        shown = ", ".join(f"{d:.1e}" for d in drift[:6])
        print(
            f"  timestep {1e3 * dt:g} ms, b {b} (b dt {b * dt:g}): max |creep| {max(map(abs, drift)):.2e}, "
            f"{sum(abs(d) > 1e-9 for d in drift)} of {len(drift)} creep; from {n0} steps: {shown} ...",
            flush=True,
        )

    for label, cs in (("default", DEFAULT), ("b 500", r(DEFAULT, friction_damping=500.0))):
        x, states, model = orbit(cs, n_per)
        big, mean = half_period_asymmetry(states, model)
        print(
            f"N asymmetry on the settled orbit, {label}: max |N(t) - N(t + T/2)| {big:.2e} N, mean {mean:.1e} N "
            f"(creep {creep(x):.2e})",
            flush=True,
        )

    print(
        "normal row: "
        + ", ".join(f"solref {1e3 * tc:g} ms: {c(r(DEFAULT, solref_timeconst=tc))}" for tc in (0.001, 0.002, 0.004)),
        flush=True,
    )
    print(
        "frictional rows' softness: "
        + ", ".join(
            [f"impratio {ir:g}: {c(r(DEFAULT, impratio=ir))}" for ir in (1e3, 1e5)]
            + [f"impedance {d:g}: {c(r(DEFAULT, solimp=(d, d, 0.001, 0.5, 2)))}" for d in (0.01, 0.0001)]
        ),
        flush=True,
    )
    print(
        "solver: "
        + ", ".join(
            [
                f"tolerance {tol:g} ({it} iterations): {c(DEFAULT, options=dict(tolerance=tol, iterations=it))}"
                for tol, it in ((1e-6, 50), (1e-8, 50), (1e-12, 50), (1e-15, 200), (0.0, 100))
            ]
            + [
                f"{name}: {c(DEFAULT, options=dict(solver=s, iterations=200))}"
                for name, s in (("CG", mujoco.mjtSolver.mjSOL_CG), ("PGS", mujoco.mjtSolver.mjSOL_PGS))
            ]
        ),
        flush=True,
    )
    print(
        f"noslip 10: {c(r(DEFAULT, noslip_iterations=10))}, with b 500: "
        f"{c(r(DEFAULT, noslip_iterations=10, friction_damping=500.0))}; implicitfast: "
        f"{c(r(DEFAULT, integrator='implicitfast'))}, Euler: {c(r(DEFAULT, integrator='Euler'))}",
        flush=True,
    )


if __name__ == "__main__":
    main()
