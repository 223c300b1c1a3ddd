"""Parameter atlas of the open-loop robot on Dask, stored in Zarr: run, plot, info.

Examples:
    python scripts/atlas.py run --axis h=0.15:2.1:40 --axis nu=0:0.6:13 --fixed omega=1.7 --out runs/a.zarr
    python scripts/atlas.py run ... --out runs/a.zarr --resume        # after an interruption
    python scripts/atlas.py run ... --scheduler tcp://HOST:8786        # on a running Dask cluster
    python scripts/atlas.py plot runs/a.zarr --x h --y nu --at omega=1.7 --out runs/a_h_nu.png
    python scripts/atlas.py plot runs/a.zarr --x nu --y h --share --out runs/a_shares.png
    python scripts/atlas.py info runs/a.zarr
    python scripts/atlas.py check --at h=1.5 omega=0.9 nu=0.05
    python scripts/atlas.py check --at h=1.5 --engines mujoco --contact preset=precise

`run` computes on a local Dask cluster (one worker process per core, `--workers`), or on the
cluster at `--scheduler` / DASK_SCHEDULER_ADDRESS. The store is refused if it exists, unless
`--resume` (continue it: only chunks not yet written are computed, and chunks marked done
whose files are missing or unreadable are computed again) or `--force` (replace it: only a
store this package wrote). A store is locked while a run writes it: a second run on it is
refused. With `--force` the new store is computed beside the old one, which stays whole
until the new one is complete (Ctrl-C, SIGTERM or a crash leave the old store as it was).
Bad input, a worker count above the cores, or a grid whose store would not fit on
the disk: one line on stderr, exit status 2, and no store is created. Ctrl-C (or SIGTERM):
one line, exit status 130, the chunks written kept for --resume (a new store).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

import matplotlib

from pd_mujoco import checks
from pd_mujoco.analysis import settle as S
from pd_mujoco.atlas.compute import engine_check
from pd_mujoco.atlas.plots import plot_shares, plot_slice
from pd_mujoco.atlas.spec import AXES, DEFAULT_CHUNK_POINTS, AtlasSpec, parse_axis, parse_fixed
from pd_mujoco.atlas.store import atlas_info, check_intact, claim_store, open_atlas, run_atlas
from pd_mujoco.cli.exits import command, interrupted_resumable, progress_bar, warn
from pd_mujoco.cli.parsing import (
    CONTACT_FIELDS,
    OneLineParser,
    add_cluster_flags,
    add_name_values,
    cluster_workers,
    contact_settings,
    name_values,
)
from pd_mujoco.engines import ENGINES
from pd_mujoco.executor import dask_client
from pd_mujoco.folders import claim_file
from pd_mujoco.io import atomic_path
from pd_mujoco.studies.atlas import Atlas
from pd_mujoco.studies.record import json_text

matplotlib.use("Agg")  # a command writes files and never opens a window

PROG = "atlas.py"


def parse(argv: list[str] | None) -> argparse.Namespace:
    ap = OneLineParser(prog=PROG, description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="command", required=True, parser_class=OneLineParser)
    r = sub.add_parser("run", help="compute an atlas into a Zarr store")
    add_name_values(
        r,
        "--axis",
        metavar="NAME=START:STOP:NUM|NAME=V1,V2,...",
        help=f"a swept axis, NUM points with both ends (or listed values); NAME one of {', '.join(AXES)}",
    )
    add_name_values(r, "--fixed", help="a parameter no axis sweeps (default: paper values, h = 1, omega = 1.7)")
    _settle_arguments(r)
    r.add_argument(
        "--engine",
        choices=("kernel", "mujoco"),
        default="kernel",
        help="kernel: the numba kernel of the exact model; mujoco: MuJoCo rollouts",
    )
    r.add_argument("--steps-per-period", type=int, default=None, help="the kernel's RK4 steps per period (default 256)")
    r.add_argument(
        "--starts", type=int, default=1, help="initial states per point: the paper's start plus K-1 seeded random ones"
    )
    r.add_argument("--seed", type=int, default=0, help="seed of the extra starts")
    r.add_argument("--chunk-points", type=int, default=DEFAULT_CHUNK_POINTS, help="grid points per task and Zarr chunk")
    add_cluster_flags(r)
    r.add_argument(
        "--connect-timeout", type=float, default=10.0, metavar="SECONDS", help="how long to try to reach --scheduler"
    )
    r.add_argument("--out", required=True, help="the Zarr store (a folder)")
    g = r.add_mutually_exclusive_group()
    g.add_argument("--resume", action="store_true", help="continue an interrupted store: only missing chunks")
    g.add_argument("--force", action="store_true", help="replace an existing store")
    r.add_argument("--quiet", action="store_true", help="no progress bar (none either when stderr is not a terminal)")
    p = sub.add_parser("plot", help="heat maps of class and progression over a 2-D slice")
    p.add_argument("store")
    p.add_argument("--x", required=True)
    p.add_argument("--y", required=True)
    add_name_values(p, "--at", help="values of the other axes")
    p.add_argument(
        "--share",
        action="store_true",
        help="shares of non-period-1 and of lift-off over the axes not in --at, instead of one slice",
    )
    p.add_argument("--out", required=True, help="the PNG")
    p.add_argument("--force", action="store_true", help="replace an existing PNG")
    i = sub.add_parser("info", help="axes, points done, class counts")
    i.add_argument("store")
    i.add_argument("--json", action="store_true", help="print it as JSON")
    c = sub.add_parser(
        "check", help="one point on the kernel, on MuJoCo and on the exact ODE (engines kernel, mujoco, exact)"
    )
    add_name_values(c, "--at", help="the point (the rest: paper values)")
    _settle_arguments(c)
    c.add_argument("--engines", default="kernel,mujoco,exact", help="comma-separated engines to run the point on")
    add_name_values(
        c, "--contact", help="the mujoco engine's ContactSettings: override a field: " + ", ".join(CONTACT_FIELDS)
    )
    return ap.parse_args(argv)


def _settle_arguments(p) -> None:
    """The settle-then-decide options (`pd_mujoco.analysis.settle`), for run and check."""
    p.add_argument("--transient", type=int, default=S.DEFAULT_TRANSIENT, help="excitation periods discarded")
    p.add_argument(
        "--periods",
        type=int,
        default=S.DEFAULT_BLOCK,
        help="excitation periods per classification block (blocks go on until the point is decided)",
    )
    p.add_argument(
        "--max-periods",
        type=int,
        default=S.DEFAULT_MAX_PERIODS,
        help="the cap on periods after the transient; a point undecided there is 'unsettled'",
    )
    p.add_argument(
        "--lyapunov",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="the largest Lyapunov exponent per block (without it nothing is chaotic or quasi-periodic)",
    )


def _check_settle_flags(args) -> None:
    """--transient, --periods (the atlas's block: its own row) and --max-periods in range."""
    checks.in_range("--transient", args.transient)
    checks.in_range("--periods (atlas)", args.periods, label="--periods")
    checks.in_range("--max-periods", args.max_periods)


def _spec(args) -> AtlasSpec:
    _check_settle_flags(args)
    if args.steps_per_period is None:
        args.steps_per_period = 256
    elif args.engine == "mujoco":
        raise ValueError("--steps-per-period sets the kernel's step; --engine mujoco steps at its contact timestep")
    for flag in ("--steps-per-period", "--starts", "--seed", "--chunk-points"):
        checks.in_range(flag, getattr(args, flag[2:].replace("-", "_")))
    axes = [parse_axis(a) for a in args.axis]
    fixed: dict = {}
    for item in args.fixed:
        name, value = parse_fixed(item)
        if name in fixed:
            raise ValueError(f"--fixed {item!r}: {name} is given twice ({name}={fixed[name]!r} before); give it once")
        fixed[name] = value
    checks.no_conflicts("--fixed", fixed)
    points = 1
    for _, values in axes:
        points *= len(values)
    checks.in_range("atlas points", points, label="--axis: the grid's points")
    return AtlasSpec(
        axes=tuple(axes),
        fixed=fixed,
        engine=args.engine,
        n_transient=args.transient,
        n_periods=args.periods,
        max_periods=args.max_periods,
        lyapunov=args.lyapunov,
        starts=args.starts,
        seed=args.seed,
        steps_per_period=args.steps_per_period,
        chunk_points=args.chunk_points,
    )


#: Store bytes per grid point, uncompressed: the variables of `pd_mujoco.atlas` (theta_section's
#: 16 floats most of it), and per chunk: what the client and scheduler hold per task.
STORE_BYTES_PER_POINT, BYTES_PER_CHUNK = 180, 64 * 2**10


def _check_resources(spec: AtlasSpec, args) -> None:
    """Refuse, from the flags alone, a run whose store does not fit on the disk or whose
    tasks do not fit in memory, and local workers beyond the cores."""
    checks.check_disk(
        spec.size * STORE_BYTES_PER_POINT,
        Path(args.out).parent,
        f"--axis: an atlas of {spec.size} points",
        "sweep fewer points",
    )
    checks.check_memory(
        spec.n_chunks * BYTES_PER_CHUNK,
        f"--axis / --chunk-points: {spec.n_chunks} tasks",
        "sweep fewer points or raise --chunk-points",
    )
    workers = cluster_workers(args)
    if workers is not None and spec.engine == "kernel":  # at least the transient and one block per point and start
        periods = spec.n_transient + spec.n_periods
        steps = spec.size * spec.starts * periods * spec.steps_per_period * (2 if spec.lyapunov else 1)
        checks.check_duration(
            checks.estimate_seconds(steps, workers),
            f"--axis / --transient / --periods: {spec.size * spec.starts} runs of at least {periods} periods",
            "sweep fewer points or periods, or run on a cluster (--scheduler)",
        )
    checks.in_range("--connect-timeout", args.connect_timeout)


def _run(args) -> int:
    spec = _spec(args)
    claim = claim_store(spec, args.out, resume=args.resume, force=args.force)  # released by run_main if refused
    _check_resources(spec, args)
    bar: Any = None
    try:
        with dask_client(
            args.workers, args.scheduler, timeout_s=args.connect_timeout, log=lambda s: print(s, file=sys.stderr)
        ) as client:

            def start(done, total):
                nonlocal bar
                bar = progress_bar(total=total, initial=done, unit="pt", desc="atlas", smoothing=0.1, quiet=args.quiet)

            run_atlas(
                spec,
                claim,
                client=client,
                resume=args.resume,
                force=args.force,
                progress=lambda n: bar.update(n),
                start=start,
                warn=lambda s: warn(PROG, s),
            )
    except KeyboardInterrupt:
        if bar is not None:
            bar.close()
        return interrupted_resumable(PROG, args.out, replaced=claim.replace, new="store", kept="chunks")
    finally:
        if bar is not None:
            bar.close()
    print(f"wrote {args.out} ({spec.size} points)")
    return 0


def _plot(args) -> int:
    at = name_values("--at", args.at, kind=str)
    claim = claim_file(args.out, force=args.force, suffix=".png")
    check_intact(args.store)
    ds = open_atlas(args.store)
    try:
        with atomic_path(claim.path) as tmp:
            if args.share:
                shares = plot_shares(ds, args.x, args.y, at, tmp)
                counts = {f"largest share {k}": f"{float(v.max()):.2f}" for k, v in shares.items()}
            else:
                counts = plot_slice(ds, args.x, args.y, at, tmp)
    finally:
        claim.release()
    print(f"wrote {args.out}: " + ", ".join(f"{k} {v}" for k, v in counts.items()))
    return 0


def _info(args) -> int:
    info = atlas_info(args.store)
    if args.json:
        print(json_text(Atlas.from_dict(info, where=repr(str(args.store)))))
        return 0
    print(
        f"{args.store}: {info['done_points']} of {info['points']} points done "
        f"({info['done_chunks']} of {info['chunks']} chunks)"
    )
    for name, values in info["axes"].items():
        shown = ", ".join(map(str, values)) if len(values) <= 8 else f"{values[0]} .. {values[-1]}"
        print(f"  axis {name}: {len(values)} values: {shown}")
    print("  fixed: " + ", ".join(f"{k} = {v}" for k, v in info["fixed"].items()))
    s = info["settings"]
    print(
        f"  engine {s['engine']}, {s['n_transient']} transient periods, then blocks of {s['n_periods']} up to "
        f"{s['max_periods']}, lyapunov {s['lyapunov']}, starts {s['starts']}, chunk {s['chunk_points']} points"
    )
    print("  classes: " + (", ".join(f"{k} {v}" for k, v in info["classes"].items()) or "none yet"))
    lift, used = info["liftoff"], info["periods_used"]
    if lift["settled"] is not None:
        print(
            f"  lift-off: settled orbit leaves the floor {100 * lift['settled']:.1f} %; lifts off at start-up only, "
            f"then settles on the floor {100 * lift['startup']:.1f} %"
        )
        print(f"  periods per point: mean {used['mean']:.0f}, max {used['max']}")
    return 0


def _check(args) -> int:
    point = dict(parse_fixed(item, "--at") for item in args.at)
    _check_settle_flags(args)
    engines = [e.strip() for e in args.engines.split(",")]
    bad = [e for e in engines if e not in ENGINES]
    if bad:
        raise ValueError(f"--engines: {bad[0]!r} is not one of {', '.join(ENGINES)}")
    if args.contact and "mujoco" not in engines:
        raise ValueError(
            "--contact sets MuJoCo's contact; --engines has no mujoco (the others have exact Coulomb contact)"
        )
    contact = contact_settings(args.contact)
    AtlasSpec(
        axes=tuple([(n, (v,)) for n, v in point.items()] or [("h", (1.0,))]),
        n_transient=args.transient,
        n_periods=args.periods,
        max_periods=args.max_periods,
        engine="mujoco" if "mujoco" in engines else "kernel",
    )
    res = engine_check(
        point,
        n_transient=args.transient,
        n_periods=args.periods,
        max_periods=args.max_periods,
        lyapunov=args.lyapunov,
        engines=engines,
        contact=contact,
    )
    print(
        " ".join(f"{k}={v}" for k, v in point.items()) + f", {args.transient} transient periods, blocks of "
        f"{args.periods} up to {args.max_periods}"
    )
    print(
        f"{'engine':8s}{'class':>16s}{'lyapunov':>11s}{'progression':>13s}{'min N/mg':>10s}{'periods':>8s}  "
        "theta at last sections"
    )
    for e, r in res.items():
        print(
            f"{e:8s}{r['label']:>16s}{r['lyapunov']:11.4f}{r['progression']:13.3e}{r['min_normal_force']:10.3f}"
            f"{r['periods_used']:8d}  " + " ".join(f"{t:.4f}" for t in r["theta_section"])
        )
    return 0


@command(PROG)
def main(argv: list[str] | None = None) -> int:
    """The command; run it through `cli.exits.run_main` (one line and exit status 2 for bad input,
    130 for Ctrl-C or SIGTERM), as scripts/atlas.py does."""
    args = parse(argv)
    return {"run": _run, "plot": _plot, "info": _info, "check": _check}[args.command](args)


if __name__ == "__main__":
    sys.exit(main())
