"""Contact settings against the exact reference, the default's mj_step rate against the old
default's side by side, and the creep of a symmetric slip orbit.

    python benchmarks/bench_contact.py [--rows all|main] [--slip-heavy]

For each setting (the directions of models/README.md) MuJoCo runs every crossval scenario
(`pd_mujoco.analysis.crossval.SCENARIOS`: six excitations for ten periods, three free releases for
3 s) and is compared with the exact stick-slip reference ODE (computed once per scenario and
timestep). Printed per setting, worst case over the scenarios:
- theta: max |theta error| [rad] (goal 1e-3);
- x/bound: max |x error| over max(0.1 mm, 0.5 % of the x range) (goal <= 1);
- off-floor: steps with MuJoCo's N <= 0 where the reference's N > 0 (goal 0);
- N p99: 99th percentile of |N - closed form| on MuJoCo's own motion [N];
- speed: simulated time per second of bare mj_step at the paper's values, over the old
  default's (`ContactSettings.overdamped()`; the step rate ratio times the timestep ratio),
  timed back to back, median of three;
- creep: `pd_mujoco.analysis.crossval.symmetric_orbit_creep`, the mean progression per period [l] of
  a slip orbit the exact model makes symmetric (0); "-" for a setting made by a spec hook.
The first line times the default's and the old default's step rates five times,
alternating, and gives the range of their ratio in simulated time per second.
`--slip-heavy` adds seven slip-heavy excitations at mu = 0.1-0.3 (h 1-1.4, outside the
goal's set; the exact N stays above 0.5 N), ten periods each. `--rows main` runs only the
default, the precise preset and the old default.
"""

from __future__ import annotations

import dataclasses
import math
import time
import warnings

import mujoco
import numpy as np
from _common import parser, tee_output

from pd_mujoco import Params
from pd_mujoco.analysis.crossval import SCENARIOS, Scenario, closed_form_normal_force, symmetric_orbit_creep, x_bound_m
from pd_mujoco.engines.exact import simulate_reference
from pd_mujoco.engines.mujoco.model import CONTACT_PAIR, ContactSettings, build_spec, initial_state
from pd_mujoco.engines.mujoco.run import simulate_mujoco
from pd_mujoco.engines.setup import RunSetup
from pd_mujoco.targets.excitation import Excitation

OLD = ContactSettings.overdamped()  # the old default: the speed baseline
DEFAULT = ContactSettings()
PRECISE = ContactSettings.precise()
STEPS = 20000


def _margin(m):
    def hook(spec):
        spec.pair(CONTACT_PAIR).margin = m

    return hook


def _flag_on(flag):
    def hook(spec):
        spec.option.enableflags |= int(flag)

    return hook


def _rows():
    """(label, ContactSettings, spec hook or None) for each direction measured."""
    r = dataclasses.replace
    stiff = dict(solref_timeconst=0.001, solref_dampratio=1.0)
    return [
        ("old default (overdamped: solref 6 ms / 15, solimp 0.9-0.95, impratio 10, noslip 10)", OLD, None),
        ("  MuJoCo's own solref (20 ms, dampratio 1)", r(OLD, solref_timeconst=0.02, solref_dampratio=1.0), None),
        ("  pyramidal cone", r(OLD, cone="pyramidal"), None),
        ("  pyramidal cone, solref 1 ms", r(OLD, cone="pyramidal", solref_timeconst=0.001), None),
        ("  solimp width 0.01 m", r(OLD, solimp=(0.9, 0.95, 0.01, 0.5, 2)), None),
        ("  solimp width 0.1 mm", r(OLD, solimp=(0.9, 0.95, 0.0001, 0.5, 2)), None),
        ("  solimp midpoint 0.1", r(OLD, solimp=(0.9, 0.95, 0.001, 0.1, 2)), None),
        ("  solimp dmax 0.99", r(OLD, solimp=(0.9, 0.99, 0.001, 0.5, 2)), None),
        ("  diagexact", r(OLD, diagexact=True), None),
        (
            "direct solref -1e4 -1000 (impedance 0.9-0.95)",
            r(OLD, solref_timeconst=-1e4, solref_dampratio=-1000.0),
            None,
        ),
        ("direct solref -1e5 -1000", r(OLD, solref_timeconst=-1e5, solref_dampratio=-1000.0), None),
        ("direct solref -1e6 -3000", r(OLD, solref_timeconst=-1e6, solref_dampratio=-3000.0), None),
        (
            "solref 1 ms / 1, impedance 0.5, friction damping 600, impratio 10",
            r(OLD, **stiff, solimp=(0.5, 0.5, 0.001, 0.5, 2), friction_damping=600.0),
            None,
        ),
        (
            "  impedance 0.1, friction damping 2000",
            r(OLD, **stiff, solimp=(0.1, 0.1, 0.001, 0.5, 2), friction_damping=2000.0),
            None,
        ),
        (
            "  impedance 0.1, friction damping 2000, impratio 100",
            r(OLD, **stiff, solimp=(0.1, 0.1, 0.001, 0.5, 2), friction_damping=2000.0, impratio=100.0),
            None,
        ),
        (
            "  impedance 0.01, friction damping 2000, impratio 1000",
            r(DEFAULT, solimp=(0.01, 0.01, 0.001, 0.5, 2), impratio=1000.0),
            None,
        ),
        ("default (impedance 0.001, solref 1 ms / 1, friction damping 2000, impratio 1e4)", DEFAULT, None),
        ("  impratio 100", r(DEFAULT, impratio=100.0), None),
        ("  friction damping 500", r(DEFAULT, friction_damping=500.0), None),
        ("  friction damping 1000", r(DEFAULT, friction_damping=1000.0), None),
        ("  friction damping 1200", r(DEFAULT, friction_damping=1200.0), None),
        ("  noslip 10", r(DEFAULT, noslip_iterations=10), None),
        ("  diagexact off", r(DEFAULT, diagexact=False), None),
        ("  margin 1 mm", DEFAULT, _margin(0.001)),
        ("  pyramidal cone, noslip 10", r(DEFAULT, cone="pyramidal", noslip_iterations=10), None),
        (
            "  timestep 0.25 ms, solref 0.5 ms, friction damping 4000",
            r(DEFAULT, timestep=0.00025, solref_timeconst=0.0005, friction_damping=4000.0),
            None,
        ),
        (
            "  timestep 0.25 ms, solref 0.5 ms, friction damping 1200",
            r(DEFAULT, timestep=0.00025, solref_timeconst=0.0005, friction_damping=1200.0),
            None,
        ),
        ("precise (timestep 0.25 ms, solref 0.5 ms, friction damping 1500)", PRECISE, None),
        ("  timestep 0.2 ms, solref 0.4 ms", r(PRECISE, timestep=0.0002, solref_timeconst=0.0004), None),
        ("  friction damping 5000 at 0.2 ms", r(DEFAULT, friction_damping=5000.0, timestep=0.0002), None),
        ("  discrete integrator", r(DEFAULT, integrator="discrete"), None),
        ("  discrete integrator at 0.1 ms", r(DEFAULT, integrator="discrete", timestep=0.0001), None),
        ("  implicitfast", r(DEFAULT, integrator="implicitfast"), None),
    ]


def _slip_heavy():
    p = Params.paper()
    cases = [
        (0.1, 1.0, 1.1),
        (0.3, 1.0, 1.1),
        (0.1, 1.3, 1.7),
        (0.1, 1.0, 1.7),
        (0.1, 1.3, 2.5),
        (0.3, 1.4, 1.7),
        (0.1, 1.4, 0.8),
    ]
    return tuple(Scenario(f"slip_mu{mu}_h{h}_w{w}", p.replace(mu=mu), Excitation(h, w)) for mu, h, w in cases)


def _model(sc: Scenario, contact: ContactSettings, hook):
    spec = build_spec(sc.params, sc.system, contact)
    if hook is not None:
        hook(spec)
    model = spec.compile()
    key = model.key("initial").id
    model.key_qpos[key] = initial_state(model, theta=float(model.key_qpos[key][2]))[:3]
    return model


_REFERENCE = {}


def _reference(sc: Scenario, dt: float):
    key = (sc.name, dt)
    if key not in _REFERENCE:
        _REFERENCE[key] = simulate_reference(
            RunSetup(sc.params, duration=sc.duration(10), system=sc.system, start=(sc.theta0, 0.0, 0.0, 0.0)),
            inputs=sc.inputs(),
            sample_dt=dt,
        )
    return _REFERENCE[key]


def errors(contact: ContactSettings, hook, scenarios) -> dict:
    """Worst theta error [rad], x error / bound, off-floor steps and N p99 [N] over `scenarios`."""
    worst = dict(theta=0.0, x_over_bound=0.0, off_floor=0, n_p99=0.0)
    for sc in scenarios:
        model = _model(sc, contact, hook)
        ref = _reference(sc, model.opt.timestep)
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")
            mj = simulate_mujoco(
                RunSetup(sc.params, duration=sc.duration(10), system=sc.system, start=(sc.theta0, 0.0, 0.0, 0.0)),
                inputs=sc.inputs(),
                model=model,
            )
            n = min(len(mj), len(ref))
            th = float(np.max(np.abs(mj.theta[:n] - ref.theta[:n])))
            x = float(np.max(np.abs(mj.x[:n] - ref.x[:n]))) / x_bound_m(float(np.ptp(ref.x)))
            off = int(np.sum((mj.normal_force[:n] <= 0) & (ref.normal_force[:n] > 0)))
            n99 = float(np.percentile(np.abs(mj.normal_force - closed_form_normal_force(mj))[1:-1], 99))
        bad = not all(math.isfinite(v) for v in (th, x, n99))
        worst["theta"] = math.inf if bad else max(worst["theta"], th)
        worst["x_over_bound"] = math.inf if bad else max(worst["x_over_bound"], x)
        worst["off_floor"] += off
        worst["n_p99"] = math.inf if bad else max(worst["n_p99"], n99)
    return worst


def step_rate(contact: ContactSettings, hook=None) -> float:
    """Bare mj_step rate [steps/s] at the paper's values, from the keyframe."""
    model = _model(SCENARIOS[0], contact, hook)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("initial").id)
    t0 = time.perf_counter()
    for _ in range(STEPS):
        mujoco.mj_step(model, data)
    return STEPS / (time.perf_counter() - t0)


def speed_ratio(contact: ContactSettings, hook=None, rounds: int = 3) -> float:
    """Simulated seconds per second under `contact` over the default's (step rate
    times timestep), timed back to back, median of `rounds`."""
    return float(
        np.median(
            [step_rate(contact, hook) * contact.timestep / (step_rate(OLD) * OLD.timestep) for _ in range(rounds)]
        )
    )


def main() -> None:
    ap = parser(__doc__)
    ap.add_argument("--rows", choices=("all", "main"), default="all")
    ap.add_argument("--slip-heavy", action="store_true", help="add seven slip-heavy excitations at mu 0.1-0.3")
    args = ap.parse_args()
    tee_output("bench_contact", not args.no_save)

    pairs = [(step_rate(DEFAULT), step_rate(OLD)) for _ in range(5)]
    ratios = [a * DEFAULT.timestep / (b * OLD.timestep) for a, b in pairs]
    print(
        f"bare mj_step, paper's values: default {np.mean([a for a, _ in pairs]):.0f} steps/s, old default "
        f"{np.mean([b for _, b in pairs]):.0f} steps/s; default / old default in simulated time per second "
        f"{min(ratios):.2f}-{max(ratios):.2f} (median {np.median(ratios):.2f})",
        flush=True,
    )

    rows = _rows()
    if args.rows == "main":
        rows = [row for row in rows if row[1] in (DEFAULT, PRECISE, OLD) and row[2] is None]
    sets = [("goal set", SCENARIOS)] + ([("slip-heavy", _slip_heavy())] if args.slip_heavy else [])
    head = "".join(f" | {name}: theta [rad]  x/bound  off-floor  N p99 [N]" for name, _ in sets)
    print(f"{'setting':88s} | speed | creep [l]{head}")
    for label, contact, hook in rows:
        rate = speed_ratio(contact, hook)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                drift = "-" if hook is not None else f"{symmetric_orbit_creep(contact):.1e}"
            except ValueError:  # diverged
                drift = "diverges"
        cols = ""
        for _, scenarios in sets:
            e = errors(contact, hook, scenarios)
            cols += f" | {e['theta']:9.1e}  {e['x_over_bound']:7.2f}  {e['off_floor']:9d}  {e['n_p99']:9.3f}"
        print(f"{label:88s} | {rate:5.2f} | {drift:>9s}{cols}", flush=True)


if __name__ == "__main__":
    main()
