"""Do the atlas's labels survive a 5 x longer run? The acceptance check of the atlas defaults.

For each (rho, nu) plane (default: (0.5, 0.6), (1, 0.1), (1.8, 0.02)), the (h, omega) plane
over h in [0.15, 2.1] and omega in [0.15, 3.1] (24 x 24) is computed at the CLI defaults
(`AtlasSpec()`'s: transient, block, cap, exponents on). Every point not labelled period-1
is then rerun with the transient and the cap both 5 x longer (same start, same rules
otherwise), and its label compared: period-k must keep its k. Printed per plane and over all:
- kept / total of the non-period-1 labels on the floor (period-k > 1, quasi-periodic,
  chaotic, unsettled, diverged), the share that must be >= 95 %;
- the same for "left-floor" (the settled orbit leaves the floor), apart;
- chaotic kept; quasi-periodic points whose exponent interval excludes zero (must be 0);
- mean periods per point at the defaults.

    python benchmarks/bench_atlas_labels.py [--n 24] [--factor 5] [--planes 0.5:0.6,1:0.1,1.8:0.02]
    python benchmarks/bench_atlas_labels.py --store runs/atlas4d.zarr [--factor 5]

With `--store`, the same check over every non-period-1 point of a computed atlas (its own
settings, x factor), instead of the planes.
"""

import math
import time

import numpy as np
from _common import parser, tee_output

from pd_mujoco.analysis.bifurcation import PAPER_RANGES, make_case
from pd_mujoco.atlas.compute import _settle_runs, compute_chunk, warm_kernel
from pd_mujoco.atlas.slices import point_labels
from pd_mujoco.atlas.spec import AXES, LABELS, NUMERIC_AXES, AtlasSpec
from pd_mujoco.atlas.store import _stored_spec, open_atlas


def label(r) -> str:
    return f"period-{r.period}" if r.cls == "periodic" else r.cls


def plane(rho: float, nu: float, n: int, factor: int) -> dict:
    axes = [("h", tuple(np.linspace(*PAPER_RANGES["h"], n))), ("omega", tuple(np.linspace(*PAPER_RANGES["omega"], n)))]
    spec = AtlasSpec(axes=axes, fixed={"rho": rho, "nu": nu}, chunk_points=n * n)
    t0 = time.process_time()
    out = compute_chunk(spec, 0)
    cpu = time.process_time() - t0
    labels = np.array(LABELS, dtype=object)[out["class"]]
    per = out["period"]
    labels = np.where(labels == "periodic", np.char.add("period-", per.astype(str)), labels).astype(str)
    idx = np.argwhere(labels != "period-1")
    cases = [make_case({"h": axes[0][1][i], "omega": axes[1][1][j], "rho": rho, "nu": nu}) for i, j in idx]
    longer = AtlasSpec(
        axes=axes,
        fixed={"rho": rho, "nu": nu},
        n_transient=spec.n_transient * factor,
        max_periods=spec.max_periods * factor,
    )
    y0 = np.repeat(spec.start_states()[:1], len(cases), 0)
    res = _settle_runs(longer, cases, y0) if cases else []
    rows = []
    for (i, j), r in zip(idx, res):
        rows.append((labels[i, j], label(r), out["lyapunov_lo"][i, j], out["lyapunov_hi"][i, j]))
    return {"rows": rows, "labels": labels, "periods_used": out["periods_used"], "cpu": cpu}


def store_rows(path: str, factor: int) -> tuple[list, np.ndarray]:
    """The check over the non-period-1 points of the atlas at `path`: (rows, periods_used)."""
    ds = open_atlas(path).load()
    spec = _stored_spec(path)
    labels = point_labels(ds)
    done = ds["done"].values
    idx = np.argwhere((labels != "period-1") & done)
    base = {n: spec.fixed.get(n) for n in AXES}
    cases = []
    for pos in idx:
        p = dict(base)
        p.update({d: ds[d].values[i].item() for d, i in zip(spec.dims, pos)})
        p = {n: (p[n] if p[n] is not None else AtlasSpec(axes=[("h", (1.0,))]).values_of(n)[0]) for n in AXES}
        cases.append(
            make_case(
                {n: float(p[n]) for n in NUMERIC_AXES}, excitation_mode=p["excitation"], normal_force=p["normal_force"]
            )
        )
    longer = AtlasSpec(
        axes=spec.axes,
        fixed=spec.fixed,
        n_transient=spec.n_transient * factor,
        n_periods=spec.n_periods,
        max_periods=spec.max_periods * factor,
        steps_per_period=spec.steps_per_period,
    )
    res = _settle_runs(longer, cases, np.repeat(spec.start_states()[:1], len(cases), 0)) if cases else []
    lo, hi = ds["lyapunov_lo"].values, ds["lyapunov_hi"].values
    rows = [(labels[tuple(pos)], label(r), lo[tuple(pos)], hi[tuple(pos)]) for pos, r in zip(idx, res)]
    return rows, ds["periods_used"].values[done]


def summary(name: str, rows, used=None) -> None:
    floor = [r for r in rows if r[0] != "left-floor"]
    kept = sum(a == b for a, b, *_ in floor)
    left = [r for r in rows if r[0] == "left-floor"]
    chaos = [r for r in rows if r[0] == "chaotic"]
    qp = [r for r in rows if r[0] == "quasi-periodic"]
    qp_bad = sum(not (lo <= 0 <= hi) for _, _, lo, hi in qp)
    share = kept / len(floor) if floor else math.nan
    text = (
        f"{name}: non-period-1 on the floor kept {kept} / {len(floor)} = {100 * share:.1f} % (target >= 95 %); "
        f"left-floor kept {sum(a == b for a, b, *_ in left)} / {len(left)}; chaotic kept "
        f"{sum(a == b for a, b, *_ in chaos)} / {len(chaos)}; quasi-periodic {len(qp)}, interval excluding 0: "
        f"{qp_bad}"
    )
    if used is not None:
        text += f"; mean periods per point {np.mean(used):.0f}"
    print(text, flush=True)
    counts = {}
    for a, b, *_ in floor:
        counts.setdefault(a, [0, 0])
        counts[a][0] += 1
        counts[a][1] += a == b
    print("   by label (kept / total): " + ", ".join(f"{k} {v[1]}/{v[0]}" for k, v in sorted(counts.items())))
    changed = {}
    for a, b, *_ in floor:
        if a != b:
            changed[(a, b)] = changed.get((a, b), 0) + 1
    if changed:
        print("   changed: " + ", ".join(f"{a} -> {b} ({c})" for (a, b), c in sorted(changed.items())))


def main():
    ap = parser(__doc__)
    ap.add_argument("--n", type=int, default=24, help="grid points per axis")
    ap.add_argument("--factor", type=int, default=5, help="how much longer the check run is")
    ap.add_argument("--planes", default="0.5:0.6,1:0.1,1.8:0.02", help="rho:nu,...")
    ap.add_argument("--store", default=None, help="check the non-period-1 points of this atlas instead")
    args = ap.parse_args()
    tee_output("bench_atlas_labels", not args.no_save)
    warm_kernel()
    if args.store:
        t0 = time.time()
        rows, used = store_rows(args.store, args.factor)
        summary(f"{args.store} x {args.factor} ({time.time() - t0:.0f} s)", rows, used)
        return
    d = AtlasSpec(axes=[("h", (1.0,))])
    print(
        f"defaults: {d.n_transient} transient periods, blocks of {d.n_periods} up to {d.max_periods}, exponents "
        f"{d.lyapunov}; check run: x {args.factor} transient and cap; grid {args.n} x {args.n}",
        flush=True,
    )
    every, used = [], []
    for item in args.planes.split(","):
        rho, nu = (float(v) for v in item.split(":"))
        t0 = time.time()
        res = plane(rho, nu, args.n, args.factor)
        every += res["rows"]
        used += list(res["periods_used"].reshape(-1))
        summary(
            f"rho {rho:g}, nu {nu:g} ({time.time() - t0:.0f} s; defaults {res['cpu']:.0f} CPU s)",
            res["rows"],
            res["periods_used"],
        )
    summary("all planes", every, used)


if __name__ == "__main__":
    main()
