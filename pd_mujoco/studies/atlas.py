"""The parameter atlas (`scripts/atlas.py`): its record (`atlas.py info --json STORE`, a
run folder's summary.json beside the atlas' figures) and its results page (atlas.md)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from .pages import figure, num, provenance_block, table
from .record import Record, Run, optional

__all__ = ["Atlas", "atlas_rows"]


def atlas_rows(record: Atlas) -> list[list[str]]:
    """One row per class, most points first: its points and its share of the done points [%]."""
    done = record.done_points
    return [
        [name, num(n), num(100 * n / done) if done else "-"]
        for name, n in sorted(record.classes.items(), key=lambda kv: -kv[1])
    ]


#: The page's opening paragraphs (`page`), line for line.
_INTRO = """\
`scripts/atlas.py run` classifies the settled motion at every point of a grid over
(h, omega, rho, nu) (`pd_mujoco.atlas`); each run folder holds the store's
`atlas.py info --json` (`summary.json`) and its figures.

Against the paper: the paper reports a window of chaos at its parameters (rho 1.8,
nu 0.6); the class counts below show how little non-period-1 motion stays on the floor
once orbits have settled, and where it lives instead (low rho or nu). The point-by-point
comparison with the paper's windows, checked on three engines: the studies page.
"""


@dataclass(frozen=True, kw_only=True)
class Atlas(Record, kind="atlas", page=("atlas.md", "Parameter atlas: where non-period-1 motion lives"), intro=_INTRO):
    """A Zarr atlas store's state (`pd_mujoco.atlas.store.atlas_info`, which `atlas.py info
    --json` prints as this record).

    Fields: provenance (added by hand to a saved run: `atlas.py` records none in the
    store); axes ({name: values}); fixed; settings; versions; points, done_points; chunks,
    done_chunks; classes ({label: points among the done ones}); liftoff (shares of the done
    points, `liftoff_shares`); periods_used ({mean, max} over the done points)."""

    provenance: dict | None = optional()
    axes: dict
    fixed: dict
    settings: dict
    versions: dict
    points: int
    done_points: int
    chunks: int
    done_chunks: int
    classes: dict
    liftoff: dict
    periods_used: dict

    def section(self, run: Run, here: Path) -> list[str]:
        lines: list[str] = []
        axes = ", ".join(f"{k} ({len(v)} values, {num(min(v))} to {num(max(v))})" for k, v in self.axes.items())
        lines += [f"## {' x '.join(str(len(v)) for v in self.axes.values())} = {num(self.points)} points", ""]
        lines += provenance_block(self.provenance, run.path)
        pu = self.periods_used or {}
        lines += [
            f"Axes: {axes}. {num(self.done_points)} of {num(self.points)} points done; "
            f"{num(pu.get('mean'))} periods per point on average (max {num(pu.get('max'))}).",
            "",
        ]
        lines += table(["class", "points", "share [%]"], atlas_rows(self))
        for f in run.figures():
            lines += figure(run, f.name, here, _caption(f.stem), alt=f.stem.replace("_", " "))
        return lines


def _caption(stem: str) -> str:
    """What to look at in an atlas figure, from its file name (`atlas.py plot --out`)."""
    if stem.startswith("shares_"):
        return (
            f"Shares over the other axes ({stem.removeprefix('shares_').replace('_', ', ')} plane): where the "
            "settled orbit is not period-1 (left), where it leaves the floor (middle), and where the base lifts "
            "off at start-up only (right); each cell is annotated with its share."
        )
    return (
        f"The slice {stem.replace('_', ' ')}: the class of each point's settled orbit (left; a dot marks a "
        "lift-off at start-up only) and its mean progression per period (right; white is none)."
    )
