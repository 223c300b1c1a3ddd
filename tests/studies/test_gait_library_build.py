"""The shipped gait library (gaits/) is what `build_library` makes of the saved study runs
(docs/runs/gait_study*), file for file."""

from __future__ import annotations

import filecmp
from pathlib import Path

import pytest

from pd_mujoco.studies.gaits.library import build_library

ROOT = Path(__file__).resolve().parents[2]


def test_the_shipped_library_is_rebuilt_byte_for_byte_from_the_saved_runs(tmp_path):
    runs = sorted(ROOT.glob("docs/runs/gait_study*"))
    written = build_library(runs, tmp_path)
    shipped = sorted((ROOT / "gaits").glob("gait_*.json"))
    assert sorted(p.name for p in written) == [p.name for p in shipped]
    assert all(filecmp.cmp(p, ROOT / "gaits" / p.name, shallow=False) for p in written)


def test_a_folder_of_another_study_is_refused_by_name():
    with pytest.raises(ValueError, match="section_v.*is not a gait study folder"):
        build_library([ROOT / "docs" / "runs" / "section_v"], Path("unused"))
