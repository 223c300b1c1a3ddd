"""Which joint to build: the joint's stiffness k and damping c co-designed with the gait.

Examples:
    python scripts/codesign.py --out runs/cd                 # both designs, 0.45 N m, a 6 x 6 map
    python scripts/codesign.py --out runs/cd --resume        # after an interruption
    python scripts/codesign.py --out runs/full --grid 25 --budget 150 \\
        --torque-limit 0.1 0.2 0.3 0.45 0.6 --mass-factors 0.7 1.3 --length-factors 0.7 1.3
    python scripts/codesign.py --out runs/cd --scheduler tcp://HOST:8786

The joint map (`pd_mujoco.design.joint_map`) at --map-torque-limit: each design's best
robust speed over a --grid x --grid logarithmic (k, c) grid from the paper's joint / --span
to x --span, each cell two searches of --budget evaluations warm-started from its
neighbours, stored in DIR/map.zarr (Zarr, dimensions design, k, c). Then the co-designed
joint at every --torque-limit (`pd_mujoco.design.codesign`: k, c and the gait searched
together, --codesign-budget evaluations per start), at each --mass-factors and
--length-factors pendulum at the map's bound (the resonance rule's table), the k = c = 0
corner against the PDC, the speed-cost fronts (--front-budget, 0: none) and each bound's
answer replayed in MuJoCo from rest (--no-mujoco: not). DIR gets summary.json, the gait
files and map.png / front.png; `scripts/report.py DIR` makes its results page.

Work runs on a local Dask cluster (--workers, one per core at most) or at --scheduler. A
resource estimate is printed before the work starts, and a run beyond the machine (the
workers, memory, disk, or a week) is refused. DIR is refused if it exists, unless --resume
(the map's cells not yet written are computed, then the rest) or --force (replace it: only
a folder this package wrote; the new one is built beside it and takes its place whole).
Bad input: one line on stderr, exit status 2. Ctrl-C: exit status 130, the map's cells
written kept for --resume (not with --force).
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
from pathlib import Path
from typing import Any

from pd_mujoco import checks
from pd_mujoco.cli.exits import command, interrupted_resumable, progress_bar
from pd_mujoco.cli.parsing import OneLineParser, add_cluster_flags, cluster_workers
from pd_mujoco.design.joint_map import MAP_DESIGNS, JointMapSpec, compute_map, create_store, done_cells, stored_spec
from pd_mujoco.executor import dask_client
from pd_mujoco.folders import _no_interrupt, claim_folder, put_in_place, write_marker
from pd_mujoco.params import Params
from pd_mujoco.provenance import provenance
from pd_mujoco.studies.codesign import CodesignStudy, run_codesign
from pd_mujoco.studies.record import write_summary

PROG = "codesign.py"


#: Assessments per second of one worker, by design (robust problems: five evaluations each;
#: measured on this machine's cores, `benchmarks/bench_codesign.py`), and the store's bytes
#: per cell (one chunk file per variable).
RATES = {"viscoelastic": 700.0, "series": 300.0}
STORE_BYTES_PER_CELL = 10 * 4096


def parse(argv: list[str] | None) -> argparse.Namespace:
    ap = OneLineParser(prog=PROG, description=__doc__.split("\n")[0])
    ap.add_argument("--out", required=True, help="the result folder")
    ap.add_argument("--designs", nargs="+", choices=MAP_DESIGNS, default=list(MAP_DESIGNS))
    ap.add_argument(
        "--torque-limit",
        nargs="*",
        type=float,
        default=[0.45],
        help="bounds to co-design at [N m] (none: only the factors)",
    )
    ap.add_argument("--map-torque-limit", type=float, default=0.45, help="the map's bound [N m] (default 0.45)")
    ap.add_argument("--grid", type=int, default=6, help="values of k and of c on the map (default 6)")
    ap.add_argument("--span", type=float, default=20.0, help="k, c from paper / span to paper x span (default 20)")
    ap.add_argument("--budget", type=int, default=100, help="evaluations per map-cell search (default 100)")
    ap.add_argument("--codesign-budget", type=int, default=300, help="evaluations per co-design start (default 300)")
    ap.add_argument("--front-budget", type=int, default=400, help="evaluations per speed-cost front (0: none)")
    ap.add_argument(
        "--mass-factors", nargs="*", type=float, default=[], help="pendulum masses x these, at the map's bound"
    )
    ap.add_argument(
        "--length-factors", nargs="*", type=float, default=[], help="rod lengths x these, at the map's bound"
    )
    ap.add_argument("--seed", type=int, default=0)
    add_cluster_flags(ap)
    ap.add_argument("--no-mujoco", action="store_true", help="skip the MuJoCo replays")
    ap.add_argument("--map-only", action="store_true", help="the map alone: no co-design, corner, fronts or replays")
    ap.add_argument(
        "--map-seconds",
        type=float,
        default=None,
        help="start no map cell after this long [s]; the summary then covers the cells done (--resume goes on)",
    )
    group = ap.add_mutually_exclusive_group()
    group.add_argument("--resume", action="store_true", help="continue DIR's map, then the rest")
    group.add_argument("--force", action="store_true", help="replace DIR (a folder this package wrote)")
    ap.add_argument("--quiet", action="store_true", help="no progress bar")
    return ap.parse_args(argv)


def _spec(args) -> JointMapSpec:
    for flag, values in (
        ("--torque-limit", args.torque_limit),
        ("--mass-factors", args.mass_factors),
        ("--length-factors", args.length_factors),
    ):
        for v in values:
            checks.positive(**{flag: v})
    checks.integer(**{"--codesign-budget": args.codesign_budget}, minimum=2)
    checks.integer(**{"--front-budget": args.front_budget}, minimum=0)
    checks.integer(**{"--grid": args.grid}, minimum=2, maximum=64)
    checks.integer(**{"--budget": args.budget}, minimum=10)
    if args.map_seconds is not None:
        checks.positive(**{"--map-seconds": args.map_seconds})
    return JointMapSpec(
        tuple(args.designs), args.map_torque_limit, args.grid, args.span, args.budget, args.seed, Params.paper()
    )


def _estimate(spec: JointMapSpec, args, workers: int, done: int = 0) -> str:
    """One line: the work left (`done` map cells written already) and its least duration on
    `workers` (at `RATES`, the workers kept busy); refuses what the machine cannot take."""
    n = spec.cells**2 - done / len(spec.designs)
    evals = {d: int(2 * n * spec.budget) for d in spec.designs}
    seconds = sum(evals[d] / RATES[d] for d in spec.designs) / workers
    cells = {"cells": int(n * len(spec.designs)), "evaluations": sum(evals.values()), "seconds": seconds}
    others = len(args.torque_limit) + len(args.mass_factors) + len(args.length_factors)
    rest = sum(3 * others * args.codesign_budget / RATES[d] for d in spec.designs) / workers
    rest += sum(2 * args.front_budget / RATES[d] for d in spec.designs) / workers
    checks.check_disk(
        spec.cells**2 * len(spec.designs) * STORE_BYTES_PER_CELL,
        Path(args.out).absolute().parent,
        f"--grid {spec.cells}: a map of {cells['cells']} cells",
        "use a smaller --grid",
    )
    checks.check_duration(
        cells["seconds"] + rest,
        f"--grid {spec.cells} / --budget {spec.budget}",
        "use a smaller --grid or --budget, or run on a cluster (--scheduler)",
    )
    return (
        f"estimate: {cells['cells']} map cells to compute, {cells['evaluations']:,} evaluations, at least "
        f"{checks.format_duration(cells['seconds'] + rest)} on {workers} worker(s) (MuJoCo replays besides)"
    )


@command(PROG)
def main(argv: list[str] | None = None) -> int:
    """The command (module docstring); run through `cli.exits.run_main` by scripts/codesign.py."""
    args = parse(argv)
    spec = _spec(args)
    workers = cluster_workers(args)  # None: the cluster at --scheduler, with workers of its own
    claim = claim_folder(args.out, force=args.force, resume=args.resume)
    store = claim.path / "map.zarr"
    if args.resume:
        if not store.is_dir():
            raise ValueError(f"--resume: no joint map at {store}")
        old = stored_spec(store).to_dict()
        for key, value in spec.to_dict().items():
            if old.get(key) != value:
                raise ValueError(f"--resume: {store} was made with other {key} ({old.get(key)!r} there, {value!r} now)")
    done = len(done_cells(store, spec)) if args.resume else 0
    print(_estimate(spec, args, 1 if workers is None else workers, done), file=sys.stderr, flush=True)
    written = False
    bar: Any = None
    folder = claim.path
    try:
        if not args.resume:
            folder = claim.staging()
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(folder, 0o777 & ~umask)  # mkdtemp makes it private (0700)
            create_store(folder / "map.zarr", spec)
            write_marker(folder)
            if not claim.replace:  # a new folder goes in place at once, so that --resume can continue it
                with _no_interrupt():
                    put_in_place(folder, claim)
                folder = claim.path
        with dask_client(workers, args.scheduler, log=lambda s: print(s, file=sys.stderr)) as client:
            bar = progress_bar(total=spec.cells**2 * len(spec.designs), unit="cell", desc="map", quiet=args.quiet)
            done = compute_map(
                spec,
                folder / "map.zarr",
                client=client,
                seconds=args.map_seconds,
                progress=lambda n, total: bar.update(n - bar.n),
            )
            bar.close()
            print(f"map: {done} of {bar.total} cells done", file=sys.stderr, flush=True)
            record = run_codesign(
                spec,
                folder / "map.zarr",
                folder,
                [] if args.map_only else args.torque_limit,
                budget=args.codesign_budget,
                front_budget=0 if args.map_only else args.front_budget,
                mass_factors=[] if args.map_only else args.mass_factors,
                length_factors=[] if args.map_only else args.length_factors,
                client=client,
                check=not args.no_mujoco,
                corner=not args.map_only,
                log=lambda s: print(s, file=sys.stderr, flush=True),
            )
        record = CodesignStudy(**{**record.__dict__, "provenance": provenance(PROG, argv)})
        write_summary(folder, record)
        if claim.replace:
            with _no_interrupt():
                write_marker(folder)
                put_in_place(folder, claim)
        written = True
    except KeyboardInterrupt:
        if bar is not None:
            bar.close()
        return interrupted_resumable(PROG, args.out, replaced=claim.replace, new="run", kept="map's cells")
    finally:
        if folder != claim.path:  # --force, not put in place: the new run is dropped
            shutil.rmtree(folder, ignore_errors=True)
        claim.release(written=written or not claim.replace)
    _report(record, os.fspath(args.out))
    return 0


def _report(record: CodesignStudy, out: str) -> None:
    for a in record.answers:
        s, p = a.get("speed_m_per_s"), a.get("paper_joint_start_speed_m_per_s")
        gain = f"{s / p:.3f} x the paper's joint" if s and p else "no paper's-joint start"
        speed = (
            "none feasible" if s is None else f"{100 * s:.3f} cm/s at k {a['k']:.4g} N m/rad, c {a['c']:.4g} N m s/rad"
        )
        print(f"{a['design']:12s} {a['torque_limit_Nm']:g} N m{a['tag']}: {speed}, {gain}")
    print(f"wrote {out}")
