"""The gait library built from saved gait studies (`optimize_gait.py library --out gaits
RUN...`): the faster answer of the runs (two seeds) for each design, bound and objective,
each gait file with its study's provenance. `pd_mujoco.design.library` reads the library;
this writes it, reading each run through its record (`pd_mujoco.studies.record.load`)."""

from __future__ import annotations

import json
from pathlib import Path

from ...design.library import library_file_name
from ...io import atomic_write
from ..record import load
from .record import GaitStudy

__all__ = ["build_library", "STUDY_KEYS"]

#: The study settings each library gait carries in its provenance ("study").
STUDY_KEYS = ("objective", "seed", "robust", "budget_per_answer", "bounds_Nm")


def build_library(runs: list[Path], out: Path) -> list[Path]:
    """Write the library into the folder `out` from saved study folders (`optimize_gait.py`
    result folders: summary.json and the gait files): for each design, bound and objective
    ("settled", "from-rest", or "robust" for a robust run), the faster answer of the runs
    that share it (two seeds: the study's answer), with the study's provenance and
    settings. A folder that holds no gait study is refused (ValueError naming it). Returns
    the files written."""
    best: dict[tuple, tuple] = {}
    for run in runs:
        record = load(run).record
        if not isinstance(record, GaitStudy):
            raise ValueError(f"{str(run)!r} is not a gait study folder (its summary's kind is {record.KIND!r})")
        st = record.settings
        objective = "robust" if st.get("robust") else st["objective"]
        for design, v in record.designs.items():
            for lv in v["levels"]:
                b = lv["best"]
                if b is None:
                    continue
                key = (design, float(lv["torque_limit_Nm"]), objective)
                if key not in best or b["objective_speed_m_per_s"] > best[key][0]:
                    best[key] = (b["objective_speed_m_per_s"], Path(run) / b["gait_file"], record.provenance, st)
    written = []
    for (design, bound, objective), (_, path, prov, st) in sorted(best.items()):
        d = json.loads(path.read_text())
        d["provenance"] = {
            **(prov or {}),
            "study": {k: st.get(k) for k in STUDY_KEYS},
            "source": f"{path.parent.name}/{path.name}",
        }
        target = Path(out) / library_file_name(design, bound, objective)
        atomic_write(target, json.dumps(d, indent=2, allow_nan=False) + "\n")
        written.append(target)
    return written
