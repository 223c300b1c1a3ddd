"""Cross-validate MuJoCo against the exact Coulomb reference ODE on a fixed scenario set.

    crossval.py --out DIR [--periods N] [--contact NAME=VALUE ...] [--force]

--contact replaces one field of MuJoCo's `pd_mujoco.engines.mujoco.model.ContactSettings` (e.g.
`--contact friction_damping=1000`), or picks a preset (`--contact preset=overdamped`, the
old default), so the measurements behind the default settings can be rerun.

Writes DIR/crossval.json (per scenario: errors, x range, final positions, stick fractions,
the `"paper"` normal-force difference, passed) and DIR/crossval.png (overlaid time
histories and errors). The folder appears whole or not at all; an existing DIR is refused
unless --force. Bad flags, contact settings the model cannot compile or run with, and a
run that diverges end with one line on stderr and exit status 2; Ctrl-C with one line and
exit status 130. A scenario whose MuJoCo base leaves the floor gets a warning line (and
`liftoff_mujoco` in crossval.json). Exit status 1 if a scenario misses its bounds (see
`pd_mujoco.analysis.crossval`).
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

from pd_mujoco import checks
from pd_mujoco.analysis import crossval
from pd_mujoco.cli.exits import command, warn
from pd_mujoco.cli.parsing import CONTACT_FIELDS, OneLineParser, add_name_values, contact_settings
from pd_mujoco.folders import claim_folder, staged_folder
from pd_mujoco.provenance import provenance
from pd_mujoco.studies.crossval import Crossval, write_folder

matplotlib.use("Agg")  # a command writes files and never opens a window


def _parse(argv):
    ap = OneLineParser(prog="crossval.py", description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, required=True, help="result folder to create")
    ap.add_argument("--periods", type=float, default=10.0, help="excitation periods per scenario (> 0)")
    add_name_values(ap, "--contact", help="override a ContactSettings field: " + ", ".join(CONTACT_FIELDS))
    ap.add_argument("--force", action="store_true", help="replace an existing --out folder")
    args = ap.parse_args(argv)
    args.contact = contact_settings(args.contact)
    checks.in_range("--periods (crossval)", args.periods, label="--periods")
    args.models = crossval.check_settings(args.periods, contact=args.contact)
    args.out = claim_folder(args.out, force=args.force)  # creates missing parents, as every command does
    return args


@command("crossval.py")
def main(argv: list[str] | None = None) -> int:
    args = _parse(argv)
    results = [crossval.run_scenario(sc, args.periods, args.contact, args.models[sc.name]) for sc in crossval.SCENARIOS]
    for r in results:
        lift = r.summary["liftoff_mujoco"]
        if lift["intervals_s"]:
            warn(
                "crossval.py",
                f"{r.scenario.name}: MuJoCo's base left the floor {len(lift['intervals_s'])} time(s), "
                f"{lift['time_off_floor_s']:.4g} s in all, first at t = {lift['intervals_s'][0][0]:.4g} s "
                "(the reference cannot; see liftoff_mujoco in crossval.json)",
            )
    out = args.out
    with staged_folder(out) as tmp:
        record = Crossval.of(results, args.periods, args.contact, provenance("crossval.py", argv))
        write_folder(tmp, record, results)
    for r in results:
        s = r.summary
        print(
            f"{r.scenario.name:16s} theta err {s['max_abs_theta_err_rad']:.2e} rad  "
            f"x err {1e3 * s['max_abs_x_err_m']:.3f} mm"
            f" (bound {1e3 * s['x_err_bound_m']:.3f})  stick {s['stick_fraction_mujoco']:.3f}/"
            f"{s['stick_fraction_reference']:.3f}  {'passed' if s['passed'] else 'FAILED'}"
        )
    print(f"wrote {out.path}")
    return 0 if record.passed else 1


if __name__ == "__main__":
    sys.exit(main())
