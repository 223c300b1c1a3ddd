"""The cross-validation study (`scripts/crossval.py`): its record (`crossval.json`), its
result folder (`write_folder`: the record and crossval.png) and its results page
(crossval.md)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..analysis import crossval
from .pages import figure, flags, num, provenance_block, table
from .record import Record, Run, write_summary

__all__ = ["Crossval", "CROSSVAL_COLUMNS", "crossval_row", "write_folder"]

CROSSVAL_COLUMNS = [
    "scenario",
    "theta err [rad]",
    "x err [mm]",
    "x bound [mm]",
    "stick fraction MuJoCo / reference",
    "N err, 99th pct. [N]",
    "steps off the floor",
    "passed",
]


def crossval_row(name: str, s: dict) -> list[str]:
    """One scenario's row of the cross-validation table (`CROSSVAL_COLUMNS`)."""
    return [
        f"`{name}`",
        num(s["max_abs_theta_err_rad"]),
        num(1e3 * s["max_abs_x_err_m"]),
        num(1e3 * s["x_err_bound_m"]),
        f"{num(s['stick_fraction_mujoco'])} / {num(s['stick_fraction_reference'])}",
        num(s["normal_force_err_closed_form_p99_N"]),
        num(s["steps_off_floor_mujoco"]),
        "yes" if s["passed"] else "**no**",
    ]


#: The page's opening paragraphs (`page`), line for line.
_INTRO = """\
Each scenario runs on MuJoCo and on the exact stick-slip reference ODE
(`pd_mujoco.engines.exact`, newtonian normal force) from the same start. A scenario passes
when theta stays within the theta bound, x within its bound (max(0.1 mm, 0.5 % of the
x range), `pd_mujoco.analysis.crossval.x_bound_m`), and MuJoCo's base keeps the floor at every
step where the reference's does. The normal-force column compares MuJoCo's contact force
with the closed form on MuJoCo's own motion (reported, not asserted). The scenarios and
why each was chosen: `pd_mujoco.analysis.crossval`.
"""


@dataclass(frozen=True, kw_only=True)
class Crossval(
    Record,
    kind="crossval",
    page=("crossval.md", "Cross-validation: MuJoCo against the exact reference"),
    file="crossval.json",
    intro=_INTRO,
):
    """MuJoCo against the exact reference on `pd_mujoco.analysis.crossval.SCENARIOS`.

    Fields: provenance (`pd_mujoco.provenance.provenance`), periods (excitation periods
    per excited scenario), theta_bound_rad [rad], contact (MuJoCo's `ContactSettings` as a
    dict), scenarios ({name: `ScenarioResult.summary`}: errors [rad, m], the x bound [m],
    stick fractions, the normal-force error [N], lift-off, the paper variant, passed)."""

    provenance: dict | None
    periods: float
    theta_bound_rad: float
    contact: dict
    scenarios: dict[str, Any]

    @classmethod
    def of(cls, results: list, periods: float, contact: Any, provenance: dict) -> Crossval:
        """The record of `crossval.run_scenario`'s results at `periods` with MuJoCo's
        `contact` settings (a `ContactSettings`)."""
        return cls(
            provenance=provenance,
            periods=periods,
            theta_bound_rad=crossval.THETA_BOUND_RAD,
            contact=dataclasses.asdict(contact),
            scenarios={r.scenario.name: r.summary for r in results},
        )

    @property
    def passed(self) -> bool:
        """Whether every scenario met its bounds."""
        return all(s["passed"] for s in self.scenarios.values())

    def section(self, run: Run, here: Path) -> list[str]:
        lines: list[str] = []
        contact = flags(self.provenance, "--contact")
        label = "contact " + ", ".join(f"`{c}`" for c in contact) if contact else "the default contact"
        scen = self.scenarios
        passed = sum(1 for v in scen.values() if v["passed"])
        lines += [f"## With {label}", ""]
        lines += provenance_block(self.provenance, run.path)
        lines += [
            f"{num(self.periods)} excitation periods per excited scenario; theta bound "
            f"{num(self.theta_bound_rad)} rad. {passed} of {len(scen)} scenarios meet the bounds.",
            "",
        ]
        lines += table(CROSSVAL_COLUMNS, [crossval_row(name, v) for name, v in scen.items()])
        rows = []
        for name, v in scen.items():
            pv = v.get("paper_variant", {})
            if "error" in pv:
                rows.append([f"`{name}`", num(1e3 * v["final_x_reference_m"]), "-", pv["error"]])
            else:
                rows.append(
                    [
                        f"`{name}`",
                        num(1e3 * v["final_x_reference_m"]),
                        num(1e3 * pv["final_x_reference_m"]),
                        num(1e3 * pv["max_abs_x_diff_m"]),
                    ]
                )
        lines += ["The `paper` normal-force variant (SPEC), on the exact engine, beside the newtonian one:", ""]
        lines += table(["scenario", "final x, newtonian [mm]", "final x, paper [mm]", "max x difference [mm]"], rows)
        lines += figure(
            run,
            "crossval.png",
            here,
            "One row per scenario: theta and x on MuJoCo (dashed) and the exact reference (solid), which "
            "should coincide, and (right) each error over its bound: a curve that leaves the dashed lines "
            "at +-1 misses its bound.",
            alt="time histories and errors, MuJoCo against the reference",
        )
        return lines


def write_folder(folder: Path, record: Crossval, results: list) -> None:
    """Write the study's files into an existing, empty `folder`: `record` (crossval.json)
    and crossval.png, the time histories and errors of `results` (`crossval.run_scenario`'s,
    the runs `record` was made of)."""
    write_summary(folder, record)
    crossval.plot_crossval(results, Path(folder) / "crossval.png")
