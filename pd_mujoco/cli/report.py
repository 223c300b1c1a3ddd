"""Results pages (markdown) generated from saved runs, one page per kind of run.

    python scripts/report.py docs/runs/* --out docs/results

Each RUN_DIR is a folder a script wrote (summary.json, or crossval.json), or a copy of its
summary and figures (docs/runs/<study>/). Every number on a page comes from a summary,
with the command, commit, date and machine that produced it (`pd_mujoco.studies.report`). A folder
that holds no run, or a run no page exists for, ends with one line on stderr and exit
status 2, before any page is written.

--out is a result folder like every command's: refused if it exists (unless --force, and
then only one this package wrote), written whole into a hidden folder beside it and
renamed into place.
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

from pd_mujoco.cli.exits import command
from pd_mujoco.cli.parsing import OneLineParser
from pd_mujoco.folders import claim_folder, staged_folder
from pd_mujoco.studies.report import build_pages, read_runs

matplotlib.use("Agg")  # a command writes files and never opens a window


def _parse(argv):
    ap = OneLineParser(prog="report.py", description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", type=Path, metavar="RUN_DIR", help="saved run folders")
    ap.add_argument("--out", required=True, help="folder for the pages (the project's: docs/results)")
    ap.add_argument("--force", action="store_true", help="replace an existing --out")
    return ap, ap.parse_args(argv)


@command("report.py")
def main(argv: list[str] | None = None) -> int:
    _, args = _parse(argv)
    runs = read_runs(args.runs)  # refused before the folder is claimed
    out = claim_folder(args.out, force=args.force)
    with staged_folder(out) as tmp:  # beside --out: the pages' relative links are the same
        pages = build_pages(runs, tmp)
    for p in pages:
        print(f"wrote {Path(args.out) / p.name}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
