"""pd_mujoco.studies: each study's summary record reads back as itself (every saved run in
docs/runs, and records the commands build now), a summary without a known kind is refused
in one message, and the results pages of docs/runs are docs/results byte for byte."""

import dataclasses
import json
import math
import os
from pathlib import Path

import numpy as np
import pytest

from pd_mujoco.studies.atlas import Atlas
from pd_mujoco.studies.codesign import CodesignStudy
from pd_mujoco.studies.crossval import Crossval
from pd_mujoco.studies.dynamics import Map, Sweep
from pd_mujoco.studies.gaits import GaitStudy
from pd_mujoco.studies.record import KINDS, SUMMARY_FILES, Record, json_text, load, write_summary
from pd_mujoco.studies.report import build_pages
from pd_mujoco.studies.section_v import SectionV
from pd_mujoco.studies.speed import TrackSpeed

ROOT = Path(__file__).resolve().parents[2]
RUNS = sorted(p for p in (ROOT / "docs" / "runs").iterdir() if p.is_dir())


def _round_trips(record, d: dict) -> None:
    """`record` is summary `d` key for key (in order), and reads back as itself from its
    dict and from its JSON text."""
    assert record.to_dict() == d and list(record.to_dict()) == list(d)
    assert type(record).from_dict(record.to_dict()) == record
    assert type(record).from_dict(json.loads(json_text(record))) == record


def test_a_record_class_is_named_by_its_class_keywords():
    """kind, page, intro, file and schema_version become its class attributes (defaults: no
    page, no intro, summary.json, version 1); a second class of one kind is refused."""
    try:

        @dataclasses.dataclass(frozen=True, kw_only=True)
        class Probe(Record, kind="probe", file="probe.json", schema_version=2):
            provenance: dict | None

        assert (Probe.KIND, Probe.FILE, Probe.SCHEMA_VERSION) == ("probe", "probe.json", 2)
        assert Probe.PAGE is None and Probe.INTRO == ""
        assert KINDS["probe"] is Probe
        assert Probe.from_dict({"kind": "probe", "schema_version": 2, "provenance": None}) == Probe(provenance=None)
        with pytest.raises(ValueError, match="'schema_version' 1; this package reads probe version 2"):
            Probe.from_dict({"kind": "probe", "provenance": None})
        with pytest.raises(TypeError, match="two record classes for kind 'probe': Probe, Again"):

            class Again(Record, kind="probe"):
                pass

    finally:
        KINDS.pop("probe", None)
    assert (Map.PAGE, Map.INTRO, Map.FILE, Map.SCHEMA_VERSION) == (None, "", "summary.json", 1)
    assert (Crossval.FILE, SectionV.FILE) == ("crossval.json", "summary.json") and SectionV.INTRO


@pytest.mark.parametrize("run", RUNS, ids=lambda p: p.name)
def test_a_saved_run_loads_as_the_kind_it_declares_and_round_trips(run):
    (name,) = [n for n in SUMMARY_FILES if (run / n).is_file()]
    d = json.loads((run / name).read_text())
    loaded = load(run)
    assert loaded.path == run and loaded.kind == d["kind"] and type(loaded.record) is KINDS[d["kind"]]
    assert loaded.record.FILE == name
    _round_trips(loaded.record, d)


def test_every_study_with_a_page_has_saved_runs_of_its_kind():
    kinds = {load(run).kind for run in RUNS}
    assert (
        kinds
        == {k for k, c in KINDS.items() if c.PAGE}
        == {
            Crossval.KIND,
            SectionV.KIND,
            Sweep.KIND,
            GaitStudy.KIND,
            Atlas.KIND,
            TrackSpeed.KIND,
            CodesignStudy.KIND,
        }
    )


def test_the_pages_of_docs_runs_are_docs_results_byte_for_byte(tmp_path):
    (tmp_path / "docs").mkdir()
    (tmp_path / "docs" / "runs").symlink_to(ROOT / "docs" / "runs")  # the same relative links
    out = tmp_path / "docs" / "results"
    written = build_pages([tmp_path / "docs" / "runs" / r.name for r in RUNS], out)
    committed = sorted(p.name for p in (ROOT / "docs" / "results").glob("*.md"))
    assert sorted(p.name for p in written) == committed
    for name in committed:
        assert (out / name).read_bytes() == (ROOT / "docs" / "results" / name).read_bytes(), name


# --- records the commands build now ---------------------------------------------------------
def _command_record(folder: Path, kind: type):
    """The command's summary in `folder` loaded, checked to round-trip, and rewritten by the
    one writer to the same bytes."""
    loaded = load(folder)
    assert type(loaded.record) is kind
    text = (folder / kind.FILE).read_text()
    _round_trips(loaded.record, json.loads(text))
    again = folder.parent / f"{folder.name}_again"
    again.mkdir()
    assert write_summary(again, loaded.record).read_text() == text
    return loaded.record


@pytest.mark.slow
def test_section_v_record_of_a_fresh_run(tmp_path):
    from pd_mujoco.cli.run_cycle import main

    assert main(["--cycles", "1", "--quiet", "--out", str(tmp_path / "run")]) == 0
    r = _command_record(tmp_path / "run", SectionV)
    assert set(r.systems) == {"pdc", "viscoelastic"} and r.same_profile is True and r.claimed is None
    assert "claimed" not in r.to_dict() and "replay_vs_claim" not in r.to_dict()  # left out while None
    v, p = r.systems["viscoelastic"], r.systems["pdc"]
    assert math.isclose(r.relative_improvements["energy"], (p["energy_J"] - v["energy_J"]) / v["energy_J"])


def test_dynamics_records_of_a_fresh_sweep_and_map(tmp_path):
    from pd_mujoco.cli.bifurcation import main

    short = ["--transient", "5", "--periods", "5"]
    assert main(["--param", "h", "--num", "3", "--lyapunov", *short, "--out", str(tmp_path / "sweep")]) == 0
    sweep = _command_record(tmp_path / "sweep", Sweep)
    values = [v["value"] for v in sweep.values]
    assert len(values) == 3 and values == sorted(values) and sweep.settings["param"] == "h"
    assert sum(w["count"] for w in sweep.windows) == len(sweep.values) == 3
    assert all("lyapunov_exponent" in v for v in sweep.values)
    assert main(["--map", "--num", "2", "--omega-num", "2", *short, "--out", str(tmp_path / "map")]) == 0
    grid = _command_record(tmp_path / "map", Map)
    assert "class" in grid.to_dict() and np.shape(grid.classes) == (len(grid.h), len(grid.omega)) == (2, 2)
    with pytest.raises(ValueError, match="no results page for runs of kind 'bifurcation_map'"):
        build_pages([tmp_path / "map"], tmp_path / "pages")
    assert not (tmp_path / "pages").exists()


@pytest.mark.slow
def test_atlas_record_of_a_fresh_store(tmp_path, capsys):
    from pd_mujoco.cli.atlas import main

    store = tmp_path / "a.zarr"
    axes = ["--axis", "h=0.6,1.0", "--axis", "nu=0,0.4"]
    assert main(["run", *axes, "--periods", "10", "--max-periods", "20", "--workers", "1", "--out", str(store)]) == 0
    capsys.readouterr()
    assert main(["info", str(store), "--json"]) == 0
    (tmp_path / "atlas").mkdir()
    (tmp_path / "atlas" / "summary.json").write_text(capsys.readouterr().out)
    r = _command_record(tmp_path / "atlas", Atlas)
    assert r.points == r.done_points == 4 and sum(r.classes.values()) == 4 and r.provenance is None


@pytest.mark.slow
def test_crossval_record_of_a_fresh_run(tmp_path):
    from pd_mujoco.analysis.crossval import SCENARIOS
    from pd_mujoco.cli.crossval import main

    assert main(["--periods", "1", "--out", str(tmp_path / "cv")]) in (0, 1)  # 1: a scenario missed its bounds
    r = _command_record(tmp_path / "cv", Crossval)
    assert list(r.scenarios) == [s.name for s in SCENARIOS] and r.periods == 1


@pytest.mark.slow
def test_gait_study_record_of_a_fresh_study(tmp_path):
    from pd_mujoco.cli.optimize_gait import main

    flags = [
        "--design",
        "pdc",
        "--torque-limit",
        "0.3",
        "--budget",
        "12",
        "--restarts",
        "2",
        "--periods",
        "0.9",
        "--cycles",
        "2",
    ]
    assert main([*flags, "--workers", "1", "--no-library", "--quiet", "--out", str(tmp_path / "g")]) == 0
    r = _command_record(tmp_path / "g", GaitStudy)
    assert list(r.designs) == ["pdc"] and [c["torque_limit_Nm"] for c in r.comparison] == [0.3]


# --- refusals -------------------------------------------------------------------------------
def _folder(tmp_path, summary, name="summary.json") -> Path:
    folder = tmp_path / "run"
    folder.mkdir(exist_ok=True)
    (folder / name).write_text(json.dumps(summary))
    return folder


@pytest.mark.parametrize(
    "summary, words",
    [
        ({"systems": {}}, "the summary has no 'kind'"),
        ({"kind": "nothing"}, "the summary declares the unknown kind 'nothing'"),
        ({"kind": ["run_cycle"]}, "the summary declares the unknown kind ['run_cycle']"),
    ],
)
def test_a_summary_without_a_known_kind_is_refused_in_one_message_naming_it(tmp_path, summary, words):
    folder = _folder(tmp_path, summary)
    with pytest.raises(ValueError) as e:
        load(folder)
    message = str(e.value)
    assert words in message and str(folder / "summary.json") in message and "\n" not in message
    assert "known kinds: " + ", ".join(sorted(KINDS)) in message


def _saved(name: str) -> dict:
    run = ROOT / "docs" / "runs" / name
    return json.loads((run / next(n for n in SUMMARY_FILES if (run / n).is_file())).read_text())


@pytest.mark.parametrize(
    "change, words",
    [
        (lambda d: d.pop("systems"), "a run_cycle summary without the key 'systems'"),
        (lambda d: d.update(extra=1), "unknown key 'extra' in a run_cycle summary"),
        (lambda d: d.update(engine=3), "key 'engine' is of the wrong type: 3"),
        (lambda d: d.update(systems=[]), "key 'systems' is of the wrong type"),
        (lambda d: d.update(same_profile="yes"), "key 'same_profile' is of the wrong type"),
        (lambda d: d.update(schema_version=2), "'schema_version' 2; this package reads run_cycle version 1"),
    ],
)
def test_a_record_with_a_key_missing_unknown_or_of_the_wrong_type_is_refused(tmp_path, change, words):
    d = _saved("section_v")
    change(d)
    folder = _folder(tmp_path, d)
    with pytest.raises(ValueError, match="^'" + str(folder / "summary.json").replace(".", r"\.") + "'") as e:
        load(folder)
    assert words in str(e.value)


def test_from_dict_refuses_another_kind():
    with pytest.raises(ValueError, match="'kind' is 'atlas', not 'run_cycle'"):
        SectionV.from_dict(_saved("atlas"))


def test_an_optional_key_is_written_only_when_set():
    d = _saved("section_v")
    assert "claimed" not in d
    r = SectionV.from_dict(d)
    assert r.claimed is None and "claimed" not in r.to_dict()
    claimed = {"torque_limit_Nm": 0.3}
    with_claim = SectionV.from_dict({**d, "claimed": claimed})
    assert with_claim.to_dict()["claimed"] == claimed and with_claim != r


def test_json_text_is_strict_and_nulls_what_json_cannot_hold():
    text = json_text({"a": math.nan, "b": [1.5, np.float64(np.inf)], "c": np.arange(2), "d": np.int16(3)})
    assert json.loads(text) == {"a": None, "b": [1.5, None], "c": [0, 1], "d": 3}
    assert "NaN" not in text and "Infinity" not in text


def test_write_summary_writes_the_record_under_its_file_name(tmp_path):
    r = load(ROOT / "docs" / "runs" / "crossval").record
    path = write_summary(tmp_path, r)
    assert path == tmp_path / "crossval.json" and path.read_text().endswith("}\n")
    assert load(tmp_path).record == r
    assert os.listdir(tmp_path) == ["crossval.json"]
