"""Optimal gaits of three actuation designs under the same torque bound (SPEC "Gait design").

With no arguments: the fastest eq8 gait of each design (pdc, viscoelastic, series) at
|motor torque| <= 0.4 N m, found by CMA-ES on the fast evaluator and re-run in MuJoCo;
writes runs/optimize_gait-<timestamp>/ with summary.json, one gait JSON per design and
bound (runnable with `run_cycle.py --profile`), front.csv, front.png and gaits.png.

  --design NAME         pdc, viscoelastic, series or all (default all)
  --family NAME         eq8 (the repaired Eq. 8 profile) or spline (periodic, --knots K)
  --max-torque U ...    torque bounds [N m]; several make a front along the bound
  --front               also the NSGA-II front of speed against cost of transport
  --param NAME=VALUE    any Params field (M m l g mu k c) or lambda_ rho nu; repeatable
Bad flags or values (within `pd_mujoco.checks.RANGES`; --workers at most the cores): one
line on stderr, exit status 2, no output folder. Ctrl-C or SIGTERM: one line, exit status
130, nothing written. The worker processes die with this one, even when it is killed.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from pd_mujoco import checks
from pd_mujoco.cli import OneLineParser, claim_folder, param_overrides, progress_bar, run_main, staged_folder
from pd_mujoco.gait import DEFAULT_KNOTS, DESIGNS, FAMILIES
from pd_mujoco.gait_study import run_study, write_study
from pd_mujoco.optimize import GaitProblem
from pd_mujoco.params import NONDIMENSIONAL_FIELDS, PARAM_FIELDS


def _parse(argv):
    ap = OneLineParser(prog="optimize_gait.py", description=__doc__.splitlines()[0])
    ap.add_argument("--design", choices=DESIGNS + ("all",), default="all")
    ap.add_argument("--family", choices=FAMILIES, default="eq8")
    ap.add_argument("--knots", type=int, default=DEFAULT_KNOTS, help=f"spline knots (default {DEFAULT_KNOTS})")
    ap.add_argument("--max-torque", type=float, nargs="+", default=[0.4], metavar="U",
                    help="peak motor torque bound(s) [N m] (default 0.4)")
    ap.add_argument("--max-motor-speed", type=float, metavar="W", help="series: bound on |theta_m'| [rad/s]")
    ap.add_argument("--front", action="store_true", help="also the Pareto front of speed against cost of transport")
    ap.add_argument("--budget", type=int, default=4000, help="evaluations per optimisation (default 4000)")
    ap.add_argument("--restarts", type=int, default=1, help="independent CMA-ES runs sharing the budget (default 1)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=checks.cores(), help="evaluation processes (default: cores)")
    ap.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                    help=f"override a parameter: {', '.join(PARAM_FIELDS + NONDIMENSIONAL_FIELDS)}")
    ap.add_argument("--out", type=Path, help="output folder (default runs/optimize_gait-<timestamp>)")
    ap.add_argument("--force", action="store_true", help="replace an existing output folder")
    ap.add_argument("--quiet", action="store_true", help="no progress bars, no table")
    return ap, ap.parse_args(argv)


def _table(study) -> str:
    lines = [f"{'design':<13} {'bound [N m]':>11} {'speed [cm/s]':>12} {'d/cycle [cm]':>12} {'period [s]':>10} "
             f"{'peak [N m]':>10} {'CoT':>7} {'MuJoCo d err':>12} {'u err':>7}"]
    for d, levels in study.levels.items():
        for lv in levels:
            if lv.result is None:
                lines.append(f"{d:<13} {lv.max_torque_Nm:>11.4g}   no feasible gait found in {lv.evaluations} evaluations")
                continue
            r, c = lv.result, lv.check
            cot = f"{r.cost_of_transport:7.3f}" if r.cost_of_transport < 1e9 else "    inf"
            flag = "" if c.agrees else "  (MuJoCo disagrees by more than 2 %)"
            lines.append(f"{d:<13} {lv.max_torque_Nm:>11.4g} {100 * r.speed_m_per_s:>12.3f} "
                         f"{100 * r.distance_per_cycle_m:>12.3f} {r.period_s:>10.3f} {r.peak_torque_Nm:>10.4f} {cot} "
                         f"{100 * c.rel_err_distance:>+11.2f}% {100 * c.rel_err_peak_torque:>+6.2f}%{flag}")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap, args = _parse(argv)
    designs = DESIGNS if args.design == "all" else (args.design,)
    try:
        params = param_overrides(args.param)
        for flag in ("--budget", "--restarts", "--seed", "--knots"):
            checks.in_range(flag, getattr(args, flag[2:]))
        if args.restarts > args.budget:
            raise ValueError(f"--restarts {args.restarts} is more than --budget {args.budget}: each restart needs "
                             "evaluations of its own")
        checks.check_workers(args.workers)
        for u in args.max_torque:
            checks.in_range("--max-torque", u)
        if args.max_motor_speed is not None:
            checks.in_range("--max-motor-speed", args.max_motor_speed)
            if "series" not in designs:
                raise ValueError(f"--max-motor-speed bounds the series design's motor, and --design {args.design} "
                                 "has none")
        for d in designs:  # every bound and setting is checked before any work
            for u in args.max_torque:
                GaitProblem(params, d, args.family, u, knots=args.knots,
                            max_motor_speed=args.max_motor_speed if d == "series" else None)
        out = claim_folder(args.out or Path("runs") / time.strftime("optimize_gait-%Y%m%d-%H%M%S"),
                           force=args.force)
    except ValueError as e:
        ap.exit(2, f"optimize_gait.py: error: {e}\n")

    bars = []

    def progress(label, total):
        if bars:
            bars.pop().close()
        bar = progress_bar(total=total, desc=label, unit="eval", leave=False)
        bars.append(bar)

        def tick(done):
            bar.update(done - bar.n)
        return tick

    t0 = time.perf_counter()
    study = run_study(params, designs, args.family, args.max_torque, budget=args.budget, seed=args.seed,
                      workers=args.workers, restarts=args.restarts, front=args.front, knots=args.knots,
                      max_motor_speed=args.max_motor_speed, progress=None if args.quiet else progress)
    for bar in bars:
        bar.close()
    with staged_folder(out) as tmp:
        write_study(study, tmp)
    if not args.quiet:
        print(_table(study))
        print(f"wrote {out} in {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(run_main("optimize_gait.py", main))
