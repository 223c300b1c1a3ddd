"""Orbit (bifurcation) diagram of the open-loop robot over one parameter, or an (h, omega) map.

Examples:
    python scripts/bifurcation.py --param h --start 0.15 --stop 2.1 --num 200 --out runs/bif_h
    python scripts/bifurcation.py --param omega --start 0.15 --stop 3.1 --fixed h=1 --lyapunov --out runs/bif_w
    python scripts/bifurcation.py --map --start 0.15 --stop 2.1 --num 40 --omega-start 0.15 \
        --omega-stop 3.1 --omega-num 40 --out runs/map

Writes into --out (refused if it exists, unless --force; written to a temporary folder and
renamed, so a failed run leaves nothing): bifurcation.npz, bifurcation.csv (one row per
section point), summary.json, bifurcation.png, and history_<V>.png per --history value;
with --map: map.npz, map.png, summary.json.

Every value of the sweep (each parameter set, with --fixed) is checked before the run
starts: a bad flag or value ends with one line on stderr naming it, exit status 2, and no
--out; so does a MuJoCo run that diverges, and a sweep whose memory or disk need (estimated
from the flags) exceeds what is available. A value whose run blows up (through the Python
API, which has no ranges) gets the class "diverged", its numbers null in summary.json and
empty in bifurcation.csv. A kernel sweep estimated to take longer than a week is refused
(the estimate in the message); one longer than a minute says how long, in one line. Ctrl-C
or SIGTERM: one line, exit status 130, no --out (within milliseconds: the compiled loops
look for it once per period).
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import sys
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np

from pd_mujoco import checks
from pd_mujoco.analysis import bifurcation as bif
from pd_mujoco.analysis.bifurcation import DIVERGED, PAPER_RANGES, SWEEPABLE
from pd_mujoco.analysis.plots import plot_history, plot_map, plot_orbit_diagram
from pd_mujoco.cli.exits import command, progress_bar, warn
from pd_mujoco.cli.parsing import (
    CONTACT_FIELDS,
    OneLineParser,
    add_name_values,
    contact_settings,
    name_values,
)
from pd_mujoco.engines.exact import NORMAL_FORCES
from pd_mujoco.folders import FolderClaim, claim_folder, staged_folder
from pd_mujoco.io import atomic_path, atomic_write
from pd_mujoco.params import SYSTEMS
from pd_mujoco.provenance import provenance
from pd_mujoco.studies.dynamics import Map, Sweep
from pd_mujoco.studies.record import write_summary

matplotlib.use("Agg")  # a command writes files and never opens a window


#: Disk per section point in bifurcation.csv (and its npz twin) [bytes].
CSV_BYTES_PER_ROW = 160

#: The kernel's RK4 steps per excitation period in a sweep (`engines.sweeps.run_kernel`'s default).
STEPS_PER_PERIOD = 256

#: A run estimated to take longer than this [s] says so, in one line, before it starts.
LONG_RUN_S = 60.0


def _fixed(items):
    out = checks.no_conflicts("--fixed", name_values("--fixed", items, names=SWEEPABLE))
    for name, value in out.items():
        checks.in_range(name, value, label=f"--fixed {name}")
    return out


def _range(param, start, stop) -> tuple[float, float]:
    """--start/--stop, with the paper's range of h or omega (Figs. 5, 7) for what is not given."""
    default: Any = PAPER_RANGES.get(param)  # None only where start and stop are both given
    if default is None and (start is None or stop is None):
        raise ValueError(f"--param {param} has no default range: give --start and --stop")
    return (default[0] if start is None else start), (default[1] if stop is None else stop)


def _values(param, start, stop, num, reverse, what="--start/--stop", num_flag="--num"):
    first, last = what.split("/")
    checks.finite(**{first: start, last: stop})
    for flag, v in ((first, start), (last, stop)):
        checks.in_range(param, v, label=f"{flag} ({param})")
    checks.in_range(num_flag, num)
    if start > stop and not reverse:
        raise ValueError(f"{what}: start {start} > stop {stop}; pass --reverse to sweep downwards")
    lo, hi = min(start, stop), max(start, stop)
    v = np.linspace(lo, hi, num)
    return v[::-1] if reverse else v


def parse(argv: list[str] | None) -> argparse.Namespace:
    ap = OneLineParser(prog="bifurcation.py", description=__doc__.split("\n")[0])
    ap.add_argument("--param", default="h", help=f"swept parameter: {', '.join(SWEEPABLE)}")
    ap.add_argument(
        "--start",
        type=float,
        default=None,
        help="first value (default for h and omega: the paper's range, h 0.15-2.1, omega 0.15-3.1)",
    )
    ap.add_argument("--stop", type=float, default=None, help="last value (see --start)")
    ap.add_argument("--num", type=int, default=200)
    ap.add_argument("--reverse", action="store_true", help="sweep from the high end down")
    add_name_values(ap, "--fixed", help="a parameter held at VALUE (default: paper values)")
    ap.add_argument("--transient", type=int, default=100, help="excitation periods discarded")
    ap.add_argument("--periods", type=int, default=100, help="excitation periods sampled")
    ap.add_argument(
        "--engine",
        choices=("kernel", "mujoco"),
        default="kernel",
        help="kernel: the numba kernel of the exact model; mujoco: MuJoCo rollouts",
    )
    ap.add_argument("--excitation", choices=("motor_angle", "torque"), default="motor_angle")
    ap.add_argument("--normal-force", choices=NORMAL_FORCES, default="newtonian")
    add_name_values(
        ap, "--contact", help="--engine mujoco: override a ContactSettings field: " + ", ".join(CONTACT_FIELDS)
    )
    ap.add_argument("--system", choices=SYSTEMS, default="viscoelastic")
    ap.add_argument("--continuation", action="store_true")
    ap.add_argument("--lyapunov", action="store_true", help="also the largest Lyapunov exponent per value")
    ap.add_argument(
        "--variants",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="also sweep the other readings (excitation x normal force) for summary.json's "
        "comparison with the paper (default: on for the kernel, off for MuJoCo)",
    )
    ap.add_argument(
        "--threads",
        dest="threads",
        type=int,
        default=2,
        help="threads in this process: numba's (kernel engine) or one MjData each (mujoco)",
    )
    ap.add_argument("--history", default=None, help="comma-separated parameter values for time-history plots")
    ap.add_argument("--map", action="store_true", help="(h, omega) map; --start/--stop/--num give h")
    ap.add_argument("--omega-start", type=float, default=None, help="--map: first omega (default 0.15)")
    ap.add_argument("--omega-stop", type=float, default=None, help="--map: last omega (default 3.1)")
    ap.add_argument("--omega-num", type=int, default=None, help="--map: omega values (default 20)")
    ap.add_argument("--out", required=True)
    ap.add_argument("--force", action="store_true", help="replace an existing --out")
    ap.add_argument("--quiet", action="store_true", help="no progress bar (none either when stderr is not a terminal)")
    return ap.parse_args(argv)


def _check_cases(args, fixed, values, omegas, history_values):
    """Every parameter set the run will use, built now, so a bad one is refused before it starts."""
    kw = dict(excitation_mode=args.excitation, normal_force=args.normal_force, system=args.system)
    if args.map:
        grid = [({"h": h, "omega": w}, f"--map h = {float(h)!r}, omega = {float(w)!r}") for h in values for w in omegas]
    else:
        grid = [({args.param: v}, f"--param {args.param} = {float(v)!r}") for v in values]
        grid += [({args.param: v}, f"--history {v!r}") for v in history_values]
    for swept, label in grid:
        try:
            case = bif.make_case({**fixed, **swept}, **kw)
            checks.check_params(case.params, label="")
        except ValueError as e:
            raise ValueError(f"{label}: {e}") from None
        if args.excitation == "motor_angle" and case.physical.k == case.physical.c == 0:
            robot = "--system pdc" if args.system == "pdc" else f"{label}: a joint with k = c = 0"
            raise ValueError(
                f"{robot}: the motor-angle excitation acts through the joint's spring and damper, "
                "which this robot does not have, so it would do nothing; use --excitation torque"
            )
    return case


def _write_diagram(d, variants, tmp: Path, args, history_values, contact, argv=None):
    atomic_write(
        tmp / "bifurcation.npz",
        lambda t: np.savez(
            t,
            values=d.values,
            sections=d.sections,
            progression=d.progression,
            lyapunov=d.lyapunov,
            period=np.array([p or 0 for p in d.periods]),
            param=d.param,
        ),
    )
    with atomic_path(tmp / "bifurcation.csv") as out_tmp, open(out_tmp, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow([d.param, "section", "theta", "theta_dot", "X", "X_dot", "class", "period"])
        for i, v in enumerate(d.values):
            for j, s in enumerate(d.sections[i]):
                numbers = ["" if d.classes[i]["class"] == DIVERGED else repr(float(x)) for x in s]
                w.writerow([repr(float(v)), j, *numbers, d.classes[i]["class"], d.classes[i]["period"] or ""])
    write_summary(tmp, Sweep.of(d, variants, args.lyapunov, provenance("bifurcation.py", argv)))  # diverged: null
    plot_orbit_diagram(d, tmp / "bifurcation.png")
    for v in history_values:
        case = bif.make_case(
            {**d.settings["fixed"], d.param: v},
            excitation_mode=args.excitation,
            normal_force=args.normal_force,
            system=args.system,
        )
        h = bif.time_history(case, args.transient + args.periods, engine=args.engine, contact=contact)
        plot_history(
            h,
            f"{d.param} = {v:g} ({args.engine}, {args.excitation}, N {args.normal_force})",
            tmp / f"history_{v:g}.png",
        )


@command("bifurcation.py")
def main(argv: list[str] | None = None) -> int:
    args = parse(argv)
    out: Path | FolderClaim = Path(args.out)
    fixed = _fixed(args.fixed)
    omegas = []
    given = [
        f
        for f in ("--omega-start", "--omega-stop", "--omega-num")
        if getattr(args, f[2:].replace("-", "_")) is not None
    ]
    if given and not args.map:
        raise ValueError(f"{given[0]} sets the omega axis of --map; without --map it does nothing")
    if args.map:
        if args.param != "h":
            raise ValueError(f"--param {args.param}: --map sweeps h and omega (drop --param)")
        both = sorted(set(fixed) & {"h", "omega"})
        if both:
            raise ValueError(f"--fixed {both[0]}: --map sweeps h and omega both")
        values = _values("h", *_range("h", args.start, args.stop), args.num, False)
        omegas = _values(
            "omega",
            0.15 if args.omega_start is None else args.omega_start,
            3.1 if args.omega_stop is None else args.omega_stop,
            20 if args.omega_num is None else args.omega_num,
            False,
            "--omega-start/--omega-stop",
            "--omega-num",
        )
    else:
        if args.param not in SWEEPABLE:
            raise ValueError(f"unknown parameter --param {args.param!r}; known: {', '.join(SWEEPABLE)}")
        if args.param in fixed:
            raise ValueError(f"--fixed {args.param}: {args.param} is the swept parameter (--param)")
        values = _values(args.param, *_range(args.param, args.start, args.stop), args.num, args.reverse)
    try:
        history_values = [float(x) for x in (args.history or "").split(",") if x.strip()]
    except ValueError:
        raise ValueError(f"--history {args.history!r}: expected comma-separated numbers") from None
    if args.history is not None and not history_values:
        raise ValueError(f"--history {args.history!r}: no values given")
    for v in history_values:
        checks.in_range(args.param, v, label="--history")
    checks.in_range("--transient", args.transient)
    checks.in_range("--periods", args.periods)
    checks.check_threads(args.threads)
    compare = (args.engine == "kernel" if args.variants is None else args.variants) and args.system != "pdc"
    runs = (
        len(values) * max(1, len(omegas)) * (len(bif.engine_variants(args.engine)) if compare and not args.map else 1)
    )
    checks.check_memory(
        2 * runs * (args.periods + 1) * 4 * 8,
        f"{runs} runs of {args.periods} sampled periods",
        "sample fewer values or periods",
    )
    steps = runs * (args.transient + args.periods) * STEPS_PER_PERIOD * (2 if args.lyapunov else 1)
    if args.engine == "kernel":  # (MuJoCo's runs are shorter: --periods caps them by memory)
        seconds = checks.estimate_seconds(steps, args.threads)
        what = f"{runs} runs of {args.transient + args.periods} periods at {STEPS_PER_PERIOD} steps"
        checks.check_duration(seconds, what, "sample fewer values or periods")
        if seconds > LONG_RUN_S:
            warn("bifurcation.py", f"{what}: about {checks.format_duration(seconds)} on {args.threads} threads")
    if args.engine == "mujoco" and args.normal_force != "newtonian":
        raise ValueError("--engine mujoco has only --normal-force newtonian")
    if args.contact and args.engine != "mujoco":
        raise ValueError("--contact needs --engine mujoco (the kernel has exact Coulomb contact)")
    contact = contact_settings(args.contact) if args.contact else None
    if args.system == "pdc" and args.variants:
        raise ValueError("--variants compares the motor-angle readings too, which do nothing on --system pdc")
    case = _check_cases(args, fixed, values, omegas, history_values)
    if args.engine == "mujoco":
        from pd_mujoco import build_model

        try:
            build_model(case.params, case.system, contact=contact)
        except RuntimeError as e:
            raise ValueError(f"--contact: MuJoCo cannot run these settings: {e}") from None
    out = claim_folder(out, force=args.force)
    checks.check_disk(
        len(values) * max(1, len(omegas)) * (args.periods + 1) * CSV_BYTES_PER_ROW,
        out.path.parent,
        f"{len(values) * max(1, len(omegas))} values of {args.periods} sampled periods",
        "sample fewer values or periods",
    )  # a refusal releases the claim (run_main)
    with staged_folder(out) as tmp:
        kw = dict(
            engine=args.engine,
            excitation_mode=args.excitation,
            normal_force=args.normal_force,
            system=args.system,
            n_transient=args.transient,
            n_periods=args.periods,
            continuation=args.continuation,
            lyapunov=args.lyapunov,
            workers=args.threads,
            contact=contact,
        )
        if args.map:
            with progress_bar(total=len(values) * len(omegas), desc="map", delay=1.0, quiet=args.quiet) as bar:
                res = bif.parameter_map(values, omegas, fixed=fixed, progress=bar.update, **kw)
            atomic_write(
                tmp / "map.npz",
                lambda t: np.savez(
                    t,
                    h=res["h"],
                    omega=res["omega"],
                    period=res["period"],
                    progression=res["progression"],
                    classes=res["classes"].astype(str),
                ),
            )
            plot_map(res, tmp / "map.png")
            settings = {**kw, "fixed": fixed, "contact": contact and dataclasses.asdict(contact)}
            record = Map(
                provenance=provenance("bifurcation.py", argv),
                settings=settings,
                h=res["h"].tolist(),
                omega=res["omega"].tolist(),
                period=res["period"].tolist(),
                classes=res["classes"].astype(str).tolist(),
            )
            write_summary(tmp, record)
        else:
            runs = len(bif.engine_variants(args.engine)) if compare else 1
            desc = f"{args.param} sweep"
            with progress_bar(total=len(values) * runs, desc=desc, delay=1.0, quiet=args.quiet) as bar:
                d = bif.orbit_diagram(args.param, values, fixed=fixed, progress=bar.update, **kw)
                table = None
                if compare:
                    others = {k: v for k, v in kw.items() if k not in ("excitation_mode", "normal_force")}
                    table = bif.variant_windows(args.param, values, done=d, fixed=fixed, progress=bar.update, **others)
            _write_diagram(d, table, tmp, args, history_values, contact, argv)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
