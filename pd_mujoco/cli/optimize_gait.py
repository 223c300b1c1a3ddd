"""Optimal gaits of three actuation designs under the same torque bound (SPEC "Gait design").

With no arguments: the fastest eq8 gait of each design (pdc, viscoelastic, series) under a
DC motor whose stall torque is 0.45 N m (its torque-speed line and slew limit:
pd_mujoco.motor), feasible from rest on the nominal floor and body and on mu x 0.8 / 1.2 and
base mass x 0.8 / 1.2; the best of several independent BIPOP-CMA-ES searches on the fast
evaluator (pd_mujoco.design.optimize), warm-started from the shipped gait library, each
optimum given a start-up from rest and re-run in MuJoCo from rest with the bound as the
actuator's range; writes runs/optimize_gait-<timestamp>/ with summary.json, one gait JSON
per design and bound (runnable with `run_cycle.py --profile`), front.csv, front.png and
gaits.png. The searches run on a local Dask cluster (--workers) or the cluster at
--scheduler / DASK_SCHEDULER_ADDRESS.

`optimize_gait.py library --out gaits RUN...` writes the shipped gait library from saved
study folders (pd_mujoco.design.library). `optimize_gait.py check GAIT.json` checks one gait
file instead: its verdict, settled speed,
spectral radius and observed contraction, cycles to 99 % from rest (with and without its
start-up), peak torque, at every member of the robustness set (--mu-scale F..., --mass-scale
F... add members; --json for JSON only); exit 0 feasible, 1 infeasible, 2 bad input.

  --design NAME         pdc, viscoelastic, series or all (default all)
  --family NAME         eq8 (the repaired Eq. 8 profile) or spline (periodic, --knots K)
  --torque-limit U ...  torque bounds [N m]; several make a front along the bound
  --objective NAME      settled (the settled cycle's speed) or from-rest (the mean over the
                        first --cycles N cycles from rest, default 10)
  --robust              maximise the worst speed over the robustness set (nominal, mu x 0.8,
                        1.2, base mass x 0.8, 1.2)
  --rules margin|relaxed  feasibility from rest with margins on every member (default), or
                        on the settled cycle only at the nominal floor and body
  --no-load-speed W     the motor's no-load speed [rad/s] (default 33; inf: no line)
  --rise-time S         the motor's torque-rise time [s] (default 0.002; 0: no slew limit)
  --no-library          do not warm-start from the shipped gait library
  --library DIR         warm-start from this folder of gait files instead
  --mujoco-members      re-run each optimum in MuJoCo at every robustness member too
  --contact NAME=VALUE  the MuJoCo checks' contact settings (a ContactSettings field, or
                        preset=NAME), as crossval.py's; repeatable
  --front               also the NSGA-II front of speed against cost of transport
  --budget N|DESIGN=N   evaluations per answer, for every design or some (the five-bound
                        study behind the results page: pdc=100000 viscoelastic=100000
                        series=20000)
  --param NAME=VALUE    any Params field (M m l g mu k c) or lambda_ rho nu; repeatable
Bad flags or values (within `pd_mujoco.checks.RANGES`; --workers at most the cores): one
line on stderr, exit status 2, no output folder. Ctrl-C or SIGTERM: one line, exit status
130, the finished search stages kept beside --out DIR for `optimize_gait.py --resume DIR`
(pd_mujoco.cli.resume). The worker processes die with this one, even when it is killed.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any

import matplotlib

from pd_mujoco import checks
from pd_mujoco.cli.exits import command, progress_bar
from pd_mujoco.cli.parsing import (
    CONTACT_FIELDS,
    OneLineParser,
    add_cluster_flags,
    add_name_values,
    add_run_folder_flags,
    cluster_workers,
    contact_settings,
    name_values,
    param_overrides,
    run_folder,
)
from pd_mujoco.cli.resume import StudyJournal
from pd_mujoco.design.gait_check import check_gait, check_table
from pd_mujoco.design.library import library
from pd_mujoco.design.optimize import best_two, warm_evaluator
from pd_mujoco.design.problem import (
    DEFAULT_BUDGET,
    FROM_REST_CYCLES,
    OBJECTIVES,
    ROBUSTNESS_SET,
    RULES,
    SERVO_ACCEL,
    SERVO_SPEED,
    START_PERIODS,
    STUDY_BUDGET,
    ProblemSpec,
)
from pd_mujoco.design.study import run_study
from pd_mujoco.executor import dask_client, warm_up
from pd_mujoco.folders import claim_folder, staged_folder
from pd_mujoco.motor import Motor
from pd_mujoco.params import NONDIMENSIONAL_FIELDS, PARAM_FIELDS
from pd_mujoco.provenance import provenance
from pd_mujoco.studies.gaits.assembly import binding
from pd_mujoco.studies.gaits.files import write_study
from pd_mujoco.targets.gait import DEFAULT_KNOTS, DESIGNS, FAMILIES

matplotlib.use("Agg")  # a command writes files and never opens a window


def _parse(argv):
    ap = OneLineParser(prog="optimize_gait.py", description=__doc__.splitlines()[0])
    ap.add_argument("--design", choices=DESIGNS + ("all",), default="all")
    ap.add_argument("--family", choices=FAMILIES, default="eq8")
    ap.add_argument("--knots", type=int, default=None, help=f"--family spline: its knots (default {DEFAULT_KNOTS})")
    ap.add_argument(
        "--torque-limit",
        dest="torque_limit",
        type=float,
        nargs="+",
        default=[DEFAULT_BOUND],
        metavar="U",
        help=f"bound(s) on |motor torque|, the motor's stall torque [N m] (default {DEFAULT_BOUND})",
    )
    _motor_flags(ap)
    ap.add_argument("--no-library", action="store_true", help="no warm starts from the shipped gait library")
    ap.add_argument(
        "--library",
        type=Path,
        metavar="DIR",
        help="warm-start from this folder of gait files (default: the shipped gaits/)",
    )
    ap.add_argument(
        "--mujoco-members", action="store_true", help="re-run each optimum in MuJoCo at every robustness member"
    )
    add_name_values(
        ap, "--contact", help="the MuJoCo checks' ContactSettings: override a field: " + ", ".join(CONTACT_FIELDS)
    )
    ap.add_argument("--max-motor-speed", type=float, metavar="W", help="bound on the motor's |speed| [rad/s]")
    ap.add_argument(
        "--max-motor-accel", type=float, metavar="A", help="bound on the motor's |angular acceleration| [rad/s^2]"
    )
    ap.add_argument(
        "--servo",
        action="store_true",
        help="a hobby servo's limits: --max-motor-speed 10.5 --max-motor-accel 420 (README)",
    )
    ap.add_argument("--objective", choices=OBJECTIVES, default="settled")
    ap.add_argument(
        "--cycles",
        type=int,
        default=FROM_REST_CYCLES,
        help=f"cycles from rest of the from-rest speed (default {FROM_REST_CYCLES})",
    )
    ap.add_argument(
        "--rules",
        choices=RULES,
        default="margin",
        help="feasibility: margin (from rest on, on every robustness member, with margins; default) or "
        "relaxed (the settled cycle only, nominal floor and body)",
    )
    ap.add_argument(
        "--robust",
        action="store_true",
        help="maximise the worst speed over the robustness set (nominal, mu x 0.8 / 1.2, base mass x 0.8 / 1.2)",
    )
    ap.add_argument("--front", action="store_true", help="also the Pareto front of speed against cost of transport")
    add_name_values(
        ap,
        "--budget",
        metavar="N|DESIGN=N",
        help="evaluations per answer (design, bound): one number for every design, or DESIGN=N for "
        "some (the others keep their default); default " + ", ".join(f"{d} {n}" for d, n in DEFAULT_BUDGET.items()),
    )
    ap.add_argument(
        "--periods",
        type=float,
        nargs="+",
        default=list(START_PERIODS),
        metavar="T",
        help="periods [s] the default gait is stretched to, one search each (default "
        f"{' '.join(f'{t:g}' for t in START_PERIODS)})",
    )
    ap.add_argument("--restarts", type=int, default=9, help="BIPOP restarts per search (pycma; default 9)")
    ap.add_argument("--seed", type=int, default=0)
    add_cluster_flags(ap, "local Dask worker processes (default: cores; 1: in this process)")
    add_name_values(ap, "--param", help=f"override a parameter: {', '.join(PARAM_FIELDS + NONDIMENSIONAL_FIELDS)}")
    add_run_folder_flags(ap, "optimize_gait", "replace an existing output folder")
    ap.add_argument("--resume", type=Path, metavar="DIR", help="continue the interrupted study of --out DIR, alone")
    ap.add_argument("--quiet", action="store_true", help="no progress bars, no table")
    return ap, ap.parse_args(argv)


#: The default bound [N m]: one of the five-bound study's, so the library holds its answer.
DEFAULT_BOUND = 0.45


def _motor_flags(ap) -> None:
    default = Motor()
    ap.add_argument(
        "--no-load-speed",
        type=float,
        default=default.no_load_speed_rad_per_s,
        metavar="W",
        help=f"the motor's no-load speed [rad/s] (default {default.no_load_speed_rad_per_s:g}; inf: no "
        "torque-speed line)",
    )
    ap.add_argument(
        "--rise-time",
        type=float,
        default=default.rise_time_s,
        metavar="S",
        help=f"the motor's torque-rise time [s] (default {default.rise_time_s:g}; 0: no slew limit)",
    )


def _motor(args) -> Motor:
    try:
        return Motor(args.no_load_speed, args.rise_time)
    except ValueError as e:
        raise ValueError(
            str(e)
            .replace("Motor.no_load_speed_rad_per_s", "--no-load-speed")
            .replace("Motor.rise_time_s", "--rise-time")
        ) from None


def _budgets(values) -> dict | None:
    """--budget's words -> {design: evaluations per answer} (None: the defaults)."""
    if not values:
        return None
    out = {}
    for word in values:  # N for every design, DESIGN=N for one (later words win)
        if "=" in word:
            out.update(name_values("--budget", [word], names=DESIGNS, kind=int, form="N or DESIGN=N"))
        else:
            try:
                out.update({d: int(word) for d in DESIGNS})
            except ValueError:
                raise ValueError(f"--budget must be an integer or DESIGN=integer, got {word!r}") from None
    for n in out.values():
        checks.in_range("--budget", n)
    return {d: out.get(d, DEFAULT_BUDGET[d]) for d in DESIGNS}


def _table(study) -> str:
    lines = [
        f"{'design':<13} {'bound':>6} {'settled':>8} {'rest':>7} {'period':>7} {'peak':>7} {'cycles':>6} "
        f"{'mult':>6} {'conv':>5} {'searches [cm/s]':<24} {'MuJoCo d':>9} {'peak':>7}  binding",
        f"{'':<13} {'[N m]':>6} {'[cm/s]':>8} {'[cm/s]':>7} {'[s]':>7} {'[N m]':>7} {'':>6} {'':>6} {'':>5} "
        f"{'(best, other start)':<24} {'err':>9} {'[N m]':>7}",
    ]
    for d, levels in study.levels.items():
        for lv in levels:
            rep = lv.report
            if lv.result is None:
                lines.append(
                    f"{d:<13} {lv.torque_limit_Nm:>6.4g}   no feasible gait found in {rep.evaluations} evaluations"
                )
                continue
            r, c = lv.result, lv.check
            two = " / ".join(f"{100 * s.speed:.3f}" for s in best_two(rep.searches))
            mj = f"{100 * c.rel_err_distance:>+8.2f}% {c.saturated.peak_torque_Nm:>7.4f}" if c else f"{'-':>9} {'-':>7}"
            lines.append(
                f"{d:<13} {lv.torque_limit_Nm:>6.4g} {100 * r.speed_m_per_s:>8.3f} "
                f"{100 * r.from_rest_speed_m_per_s:>7.3f} {r.period_s:>7.3f} "
                f"{r.from_rest_peak_torque_Nm:>7.4f} "
                f"{r.cycles:>6d} {r.dominant_multiplier:>6.3f} {'yes' if rep.converged else 'NO':>5} "
                f"{two:<24} {mj}  {', '.join(binding(lv))}"
            )
    return "\n".join(lines)


def _parse_check(argv):
    ap = OneLineParser(prog="optimize_gait.py check", description="check one gait file under the study's rules")
    ap.add_argument("gait", type=Path, help="a gait file of optimize_gait.py")
    ap.add_argument(
        "--torque-limit", type=float, metavar="U", help="the motor's stall torque [N m] (default: the file's claim)"
    )
    _motor_flags(ap)
    ap.add_argument("--mu-scale", type=float, nargs="+", default=[], metavar="F", help="more friction factors")
    ap.add_argument("--mass-scale", type=float, nargs="+", default=[], metavar="F", help="more base-mass factors")
    ap.add_argument("--cycles", type=int, default=FROM_REST_CYCLES, help="cycles of the from-rest figures")
    add_name_values(ap, "--param", help=f"override a parameter: {', '.join(PARAM_FIELDS + NONDIMENSIONAL_FIELDS)}")
    ap.add_argument("--json", action="store_true", help="print the JSON report only")
    return ap.parse_args(argv)


def check_main(argv: list[str]) -> int:
    """`optimize_gait.py check GAIT.json ...` (module docstring): exit 0 feasible, 1 not."""
    import json

    from pd_mujoco.targets.gait import Gait

    args = _parse_check(argv)
    params = param_overrides(args.param)
    checks.in_range("--cycles", args.cycles)
    gait = Gait.load(args.gait)
    d = json.loads(args.gait.read_text())
    claimed = Gait.claims_of(d) or {}
    bound = args.torque_limit if args.torque_limit is not None else claimed.get("torque_limit_Nm")
    if bound is None:
        raise ValueError(f"gait file {str(args.gait)!r} claims no torque_limit_Nm: give --torque-limit")
    checks.in_range("--torque-limit", bound)
    members = list(ROBUSTNESS_SET)
    for flag, name, values in (("--mu-scale", "mu", args.mu_scale), ("--mass-scale", "M", args.mass_scale)):
        for f in values:
            checks.positive(**{flag: f})
            if (name, f) not in members and f != 1.0:
                members.append((name, f))
    report = check_gait(gait, params, float(bound), _motor(args), tuple(members), gait.startup_of(d), args.cycles)
    report["gait_file"] = str(args.gait)
    print(json.dumps(report, indent=None if not args.json else 2, allow_nan=False))
    if not args.json:
        print(check_table(report))
    return 0 if report["feasible"] else 1


def library_main(argv: list[str]) -> int:
    """`optimize_gait.py library --out FOLDER RUN...`: the gait library from saved studies."""
    from pd_mujoco.studies.gaits.library import build_library

    ap = OneLineParser(prog="optimize_gait.py library", description="the gait library from saved study folders")
    ap.add_argument("runs", type=Path, nargs="+", help="optimize_gait.py result folders")
    ap.add_argument("--out", type=Path, required=True, help="the library folder (gaits/ in a checkout)")
    args = ap.parse_args(argv)
    for run in args.runs:
        if not (run / "summary.json").is_file():
            raise ValueError(f"{str(run)!r} has no summary.json: not an optimize_gait.py result folder")
    if not args.out.is_dir():
        raise ValueError(f"--out {str(args.out)!r} is not a folder")
    for path in build_library(args.runs, args.out):
        print(path)
    return 0


@command("optimize_gait.py")
def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ["check"]:
        return check_main(argv[1:])
    if argv[:1] == ["library"]:
        return library_main(argv[1:])
    _, args = _parse(argv)
    journal = None
    if args.resume is not None:  # the interrupted run's own arguments, its finished stages
        if len(argv) != (1 if argv[0].startswith("--resume=") else 2):
            raise ValueError("--resume DIR takes no other flags: the study's own come from its journal")
        resume, journal = args.resume, StudyJournal.open(args.resume)
        argv = journal.argv
        _, args = _parse(argv)
        args.out = resume
    designs = DESIGNS if args.design == "all" else (args.design,)
    if args.servo:
        args.max_motor_speed = args.max_motor_speed or SERVO_SPEED
        args.max_motor_accel = args.max_motor_accel or SERVO_ACCEL
    params = param_overrides(args.param)
    contact = contact_settings(args.contact)
    for flag in ("--restarts", "--seed", "--knots", "--cycles"):
        if getattr(args, flag[2:]) is not None:
            checks.in_range(flag, getattr(args, flag[2:]))
    if args.knots is not None and args.family != "spline":
        raise ValueError(f"--knots sets the spline family's knots; with --family {args.family} it does nothing")
    args.knots = DEFAULT_KNOTS if args.knots is None else args.knots
    args.budget = _budgets(args.budget)
    for n in (args.budget or {}).values():
        if args.restarts > n:
            raise ValueError(
                f"--restarts {args.restarts} is more than --budget {n}: each restart needs evaluations of its own"
            )
    args.workers = cluster_workers(args)  # None: the cluster at --scheduler
    for u in args.torque_limit:
        checks.in_range("--torque-limit", u)
    if args.library is not None and not args.library.is_dir():
        raise ValueError(f"--library {str(args.library)!r} is not a folder")
    if args.max_motor_speed is not None:
        checks.in_range("--max-motor-speed", args.max_motor_speed)
    for t in args.periods:
        checks.positive(**{"--periods": t})
    spec = ProblemSpec(
        params,
        args.family,
        knots=args.knots,
        max_motor_speed=args.max_motor_speed,
        max_motor_accel=args.max_motor_accel,
        objective=args.objective,
        cycles=args.cycles,
        robust=args.robust,
        rules=args.rules,
        motor=_motor(args),
    )
    for d in designs:  # every bound and setting is checked before any work
        for u in args.torque_limit:
            spec.build(d, u)
    out = claim_folder(run_folder(args, "optimize_gait"), force=args.force)
    journal = journal or StudyJournal.start(out, argv, force=args.force)  # each finished stage, for --resume

    bars: list[Any] = []

    def progress(label, total):
        if bars:
            bars.pop().close()
        bar = progress_bar(total=total, desc=label, unit="search", leave=False)
        bars.append(bar)

        def tick(done):
            bar.update(done - bar.n)

        return tick

    t0 = time.perf_counter()
    kwargs = dict(
        budget=args.budget,
        seed=args.seed,
        front=args.front,
        periods=tuple(args.periods),
        restarts=args.restarts,
        library=() if args.no_library else library(args.library),
        check_members=args.mujoco_members,
        progress=None if args.quiet else progress,
        contact=contact,
        journal=journal,
    )
    if args.workers == 1:
        study = run_study(spec, designs, args.torque_limit, **kwargs)
    else:
        with dask_client(args.workers, args.scheduler, log=None if args.quiet else print) as client:
            warm_up(client, warm_evaluator, "pd_mujoco-gait-evaluator")
            study = run_study(spec, designs, args.torque_limit, client=client, **kwargs)
    for bar in bars:
        bar.close()
    study.settings["wall_time_s"] = time.perf_counter() - t0
    with staged_folder(out) as tmp:
        write_study(study, tmp, provenance("optimize_gait.py", argv))
    journal.remove()
    if not args.quiet:
        print(_table(study))
        short = [d for d, n in study.settings["budget_per_answer"].items() if n < STUDY_BUDGET[d]]
        if short:
            print(
                f"note: {', '.join(short)} ran below the study's budget per answer "
                f"({', '.join(f'{d}={STUDY_BUDGET[d]}' for d in short)}): 'converged' compares this run's "
                "searches only, and a short run can miss the narrow fast viscoelastic family (README)"
            )
        print(f"wrote {out} in {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
