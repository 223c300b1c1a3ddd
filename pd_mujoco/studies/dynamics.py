"""The paper's Section IV dynamics (`scripts/bifurcation.py`): the records of a sweep and
of an (h, omega) map (summary.json), and the sweeps' results page (dynamics.md)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..analysis import PAPER_WINDOWS, diagram_windows
from .pages import figure, flags, num, provenance_block, table
from .record import Record, Run, named

__all__ = ["Sweep", "Map", "windows_text", "sweep_values"]


def windows_text(windows: list) -> str:
    """Class windows as one line: "period-1 on [0.15, 1.42] (190 values); ..."."""
    return "; ".join(
        f"{w['class']} on [{num(w['start'], 4)}, {num(w['stop'], 4)}] ({w['count']} values)" for w in windows
    )


def sweep_values(diagram: Any, lyapunov: bool) -> list[dict]:
    """One row per value of an `orbit_diagram`: the value, its class, period, drift and mean
    progression per period [l] (and its largest Lyapunov exponent [1/tau] if `lyapunov`)."""
    rows = []
    for i, v in enumerate(diagram.values):
        row = {
            "value": float(v),
            "class": diagram.classes[i]["class"],
            "period": diagram.classes[i]["period"],
            "drifting": diagram.classes[i]["drifting"],
            "mean_progression_per_period": float(diagram.progression[i]),
        }
        if lyapunov:
            row["lyapunov_exponent"] = float(diagram.lyapunov[i])
        rows.append(row)
    return rows


#: The page's opening paragraphs (`page`), line for line.
_INTRO = """\
`scripts/bifurcation.py` sweeps one parameter of the open-loop robot and classifies the
stroboscopic section at each value (period-k, quasi-periodic or chaotic, or the base
leaving the floor; `pd_mujoco.analysis`). The paper's windows are those it reports; it
does not say which value it held fixed in each sweep.
"""


@dataclass(frozen=True, kw_only=True)
class Sweep(
    Record, kind="bifurcation", page=("dynamics.md", "Nonlinear dynamics (the paper's Section IV)"), intro=_INTRO
):
    """An orbit diagram over one parameter.

    Fields: provenance; settings (the sweep's: param, engine, excitation_mode,
    normal_force, n_transient, n_periods, fixed, ...); values (`sweep_values`: a diverged
    value's numbers null); windows (`diagram_windows`: class, start, stop, count);
    paper_windows (the paper's, `PAPER_WINDOWS`, or None); variants (the same sweep under
    every reading of the paper, or None)."""

    provenance: dict | None
    settings: dict
    values: list
    windows: list
    paper_windows: dict | None
    variants: list | None

    @classmethod
    def of(cls, diagram: Any, variants: list | None, lyapunov: bool, provenance: dict) -> Sweep:
        """The record of an `orbit_diagram` and its `variant_windows` table (or None)."""
        return cls(
            provenance=provenance,
            settings=diagram.settings,
            values=sweep_values(diagram, lyapunov),
            windows=diagram_windows(diagram),
            paper_windows=PAPER_WINDOWS.get(diagram.param),
            variants=variants,
        )

    def section(self, run: Run, here: Path) -> list[str]:
        lines: list[str] = []
        st = self.settings
        param = st.get("param") or flags(self.provenance, "--param")[0]
        lines += [f"## Sweep of {param}: {len(self.values)} values", ""]
        lines += provenance_block(self.provenance, run.path)
        fixed = ", ".join(f"{k} = {num(v)}" for k, v in (st.get("fixed") or {}).items()) or "the paper's values"
        lines += [
            f"Engine {st.get('engine')}, excitation {st.get('excitation_mode')}, normal force "
            f"{st.get('normal_force')}; {num(st.get('n_transient'))} transient and {num(st.get('n_periods'))} "
            f"sampled periods; fixed: {fixed}.",
            "",
        ]
        lines += table(
            ["class", "from", "to", "values"],
            [[w["class"], num(w["start"], 4), num(w["stop"], 4), num(w["count"])] for w in self.windows],
        )
        if self.paper_windows:
            lines += [
                "The paper: "
                + "; ".join(
                    f"{k} on [{num(v[0], 4)}, {num(v[1], 4)}]"
                    for k, v in self.paper_windows.items()
                    if isinstance(v, list)
                )
                + ".",
                "",
            ]
        exps = [v["lyapunov_exponent"] for v in self.values if v.get("lyapunov_exponent") is not None]
        prog = [abs(v["mean_progression_per_period"]) for v in self.values]
        facts = [f"largest |mean progression| {num(max(prog))} l per period"]
        if exps:
            facts.insert(0, f"largest Lyapunov exponent over the sweep {num(max(exps))} per unit tau")
        lines += ["Over the sweep: " + "; ".join(facts) + ".", ""]
        if self.variants:
            lines += ["The same sweep under every reading of the paper (excitation x normal force):", ""]
            lines += table(
                ["excitation", "normal force", "windows found"],
                [[v["excitation_mode"], v["normal_force"], windows_text(v["windows"])] for v in self.variants],
            )
        lines += figure(
            run,
            "bifurcation.png",
            here,
            f"Orbit diagram over {param}: each value is coloured by its class (the legend counts them). "
            "In the lower panel one dot per value is a period-1 orbit and a spread of dots is not; "
            "progression inside the grey band is oscillation in place.",
            alt=f"orbit diagram over {param}",
        )
        return lines


@dataclass(frozen=True, kw_only=True)
class Map(Record, kind="bifurcation_map"):
    """An (h, omega) map (`bifurcation.py --map`; no results page).

    Fields: provenance; settings; h, omega (the axes); period (per (h, omega): the
    period-k, or 0); class (per (h, omega): the class name, field `classes`)."""

    provenance: dict | None
    settings: dict
    h: list
    omega: list
    period: list
    classes: list = named("class")
