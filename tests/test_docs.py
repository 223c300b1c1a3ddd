"""The documentation site builds strictly, the tutorial notebook runs, and the results
pages are what scripts/report.py makes of the saved runs, with the runs' own numbers."""

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from _doc_commands import INSTEAD, commands, indented_commands, replacement, run_page

from pd_mujoco.studies.record import load

ROOT = Path(__file__).resolve().parent.parent
RUNS = sorted(p for p in (ROOT / "docs" / "runs").iterdir() if p.is_dir())


@pytest.mark.slow
def test_mkdocs_build_strict_passes_and_fails_on_a_broken_reference(tmp_path):
    """The site builds with --strict (no network); the same site with one broken link does not."""
    done = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(tmp_path / "site")],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
        env={**_env(), "NO_MKDOCS_2_WARNING": "1"},
    )
    assert done.returncode == 0, done.stderr[-3000:]
    site = tmp_path / "site"
    assert (site / "tutorial" / "index.html").is_file()
    commands = (site / "commands" / "index.html").read_text()
    for script in (
        "run_cycle.py",
        "crossval.py",
        "bifurcation.py",
        "optimize_gait.py",
        "atlas.py",
        "render_video.py",
        "report.py",
    ):
        assert f"usage: {script}" in commands, script  # each parser's own --help, generated
    api = (site / "api" / "index.html").read_text()
    assert 'id="pd_mujoco.envs.suite.load"' in api and 'id="pd_mujoco.studies.report.build_pages"' in api
    private = sorted(set(re.findall(r'id="(pd_mujoco[\w.]*\._[a-z]\w*)"', api)))
    assert not private, f"the API page documents private names: {private[:10]}"  # filters: public
    # a broken link in a copy of the docs fails the strict build
    copy = tmp_path / "copy"
    shutil.copytree(ROOT, copy, ignore=shutil.ignore_patterns(".venv", ".git", "site", "runs", "__pycache__"))
    with open(copy / "docs" / "model.md", "a") as f:
        f.write("\nSee [the missing page](no_such_page.md).\n")
    broken = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(tmp_path / "s2")],
        cwd=copy,
        capture_output=True,
        text=True,
        timeout=300,
        env={**_env(), "NO_MKDOCS_2_WARNING": "1"},
    )
    assert broken.returncode != 0 and "no_such_page.md" in broken.stderr


def _env():
    import os

    return {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}


def test_api_reference_covers_every_public_module():
    modules = {"pd_mujoco"}
    for p in (ROOT / "pd_mujoco").rglob("*.py"):
        rel = p.relative_to(ROOT).with_suffix("")
        if not any(part.startswith("_") for part in rel.parts[1:]):
            modules.add(".".join(rel.parts))
        elif rel.name == "__init__" and len(rel.parts) > 2:
            modules.add(".".join(rel.parts[:-1]))
    documented = set(re.findall(r"^::: (\S+)$", (ROOT / "docs" / "api.md").read_text(), re.MULTILINE))
    assert modules <= documented, f"not in docs/api.md: {sorted(modules - documented)}"


@pytest.mark.slow
@pytest.mark.parametrize("first", ["mujoco", "pd_mujoco"])
def test_tutorial_notebook_executes_headless_whatever_the_import_order(first, monkeypatch):
    """The tutorial runs in a kernel with no display and no MUJOCO_GL, as a new user's
    headless machine has it, with `import mujoco` before `import pd_mujoco` (as written: its
    own mujoco.Renderer cell must still draw, on EGL) and after it."""
    import nbclient
    import nbformat

    nb = nbformat.read(ROOT / "docs" / "tutorial.ipynb", as_version=4)
    imports = nb.cells[1].source.splitlines()
    ours = next(i for i, line in enumerate(imports) if line.startswith("import pd_mujoco"))
    assert imports.index("import mujoco") < ours  # the notebook as written imports mujoco first
    if first == "pd_mujoco":
        nb.cells[1].source = "import pd_mujoco\n" + nb.cells[1].source
    for cell in nb.cells:
        if cell.cell_type == "code":
            cell.outputs = []
    for name in ("MUJOCO_GL", "PYOPENGL_PLATFORM", "DISPLAY", "WAYLAND_DISPLAY"):
        monkeypatch.delenv(name, raising=False)
    nbclient.NotebookClient(
        nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(ROOT / "docs")}}
    ).execute()
    text = "".join(o.get("text", "") for c in nb.cells if c.cell_type == "code" for o in c.outputs)
    assert "distance" in text and "reward_forward" in text
    shown = [o["data"] for c in nb.cells if c.cell_type == "code" for o in c.outputs if "data" in o]
    assert any("<video" in d.get("text/html", "") for d in shown)  # mediapy showed the rendered run
    assert any("<img" in d.get("text/html", "") or "image/png" in d for d in shown)  # the scene's still


def test_results_pages_are_the_report_of_the_saved_runs(tmp_path):
    """The committed pages equal what report.py makes of docs/runs now (so they cannot go stale)."""
    studies = {"crossval", "section_v", "dynamics_h", "dynamics_omega", "gait_study", "atlas", "track_speed"}
    assert {r.name for r in RUNS} >= studies
    out = tmp_path / "results"
    done = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "report.py"), *map(str, RUNS), "--out", str(out)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
        env=_env(),
    )
    assert done.returncode == 0, done.stderr
    pages = sorted(p.name for p in out.glob("*.md"))
    assert pages == ["atlas.md", "codesign.md", "crossval.md", "dynamics.md", "gaits.md", "section_v.md", "speed.md"]
    # the same text except the relative paths of the runs (a different output folder)
    for name in pages:
        fresh = (out / name).read_text().replace(str(Path("..") / ".."), "")
        committed = (ROOT / "docs" / "results" / name).read_text()
        norm = lambda s: re.sub(r"\(?`?[./\w-]*runs/(\w+)", r"runs/\1", s)
        assert norm(fresh) == norm(committed), f"docs/results/{name} is stale: rerun make docs"


def _rows(page: str, first_cell: str) -> list[list[str]]:
    return [
        [c.strip() for c in re.split(r"(?<!\\)\|", line.strip())[1:-1]]
        for line in page.splitlines()
        if line.startswith(f"| {first_cell}")
    ]


def _close(cell: str, value: float, digits: int = 3) -> bool:
    return abs(float(cell) - value) <= 0.5 * 10 ** (-digits + 1) * max(abs(value), 1e-300) * 1.0001


def test_page_numbers_equal_their_summary():
    """Read back from the generated pages, the numbers are the summaries' (to the printed digits)."""
    crossval = json.loads((ROOT / "docs" / "runs" / "crossval" / "crossval.json").read_text())
    page = (ROOT / "docs" / "results" / "crossval.md").read_text().split("## With")[1]
    for name, s in crossval["scenarios"].items():
        (row,) = _rows(page, f"`{name}`")[:1]
        assert _close(row[1], s["max_abs_theta_err_rad"]) and _close(row[2], 1e3 * s["max_abs_x_err_m"])
        assert _close(row[3], 1e3 * s["x_err_bound_m"]) and row[7] == ("yes" if s["passed"] else "**no**")
    assert crossval["provenance"]["commit"] in page and crossval["provenance"]["command"] in page
    section_v = json.loads((ROOT / "docs" / "runs" / "section_v" / "summary.json").read_text())
    page = (ROOT / "docs" / "results" / "section_v.md").read_text()
    (row,) = _rows(page, "distance [cm]")
    systems = list(section_v["systems"])
    for i, system in enumerate(systems):
        assert _close(row[1 + i], 100 * section_v["systems"][system]["distance_m"])
        assert _close(row[1 + len(systems) + i], 100 * section_v["paper"][system]["distance_10_cycles_m"])
    (row,) = _rows(page, "energy, integral")
    assert all(_close(row[1 + i], section_v["systems"][s]["energy_J"]) for i, s in enumerate(systems))
    dyn = json.loads((ROOT / "docs" / "runs" / "dynamics_h" / "summary.json").read_text())
    page = (ROOT / "docs" / "results" / "dynamics.md").read_text().split("## Sweep of")[1]
    table = [r for r in _rows(page, "") if r[0] in {w["class"] for w in dyn["windows"]}]
    assert [(r[0], int(r[3])) for r in table] == [(w["class"], w["count"]) for w in dyn["windows"]]
    assert all(_close(r[1], w["start"], 4) and _close(r[2], w["stop"], 4) for r, w in zip(table, dyn["windows"]))
    gaits = (ROOT / "docs" / "results" / "gaits.md").read_text()
    for run in ("gait_study", "gait_study_from_rest", "gait_study_robust"):  # one section per saved run
        gait = json.loads((ROOT / "docs" / "runs" / run / "summary.json").read_text())
        st = gait["settings"]
        title = f"## eq8 gaits, {'robust ' if st['robust'] else ''}{st['objective']} objective, {st['rules']} rules"
        page = gaits.split(title)[1].split("\n## ")[0]
        designs = list(gait["designs"])
        for c in gait["comparison"]:
            (row,) = _rows(page, f"{c['torque_limit_Nm']:g} N m")
            for i, d in enumerate(designs):
                v = c["settled_speed_m_per_s"][d]
                cell = row[1 + i]
                if v is None:
                    assert cell == "none found"
                else:
                    assert (
                        _close(cell.removesuffix(" (n.c.)"), 100 * v) and cell.endswith("(n.c.)") != c["converged"][d]
                    )
            assert _close(row[-1], c["speed_ratio_vs_pdc"]["viscoelastic"])
        # the evidence table (ten columns; the robustness table below it has the same first two)
        answers = {(r[0], r[1]): r for r in _rows(page, "") if r[0] in designs and len(r) == 10}
        for d in designs:
            for lv in gait["designs"][d]["levels"]:
                row = answers[(d, f"{lv['torque_limit_Nm']:g} N m")]
                if lv["best"] is None:
                    assert row[2] == "none found"
                    continue
                assert row[2].endswith(", n.c.") != lv["converged"]
                assert row[3] == f"{lv['refine_rounds']} / {lv['evaluations']}"
                assert int(row[4].split(" / ")[2]) == lv["best"]["cycles_to_99"]
                assert _close(row[4].split(" / ")[1], lv["best"]["observed_contraction"], 2)
                replays = [lv["mujoco_check"], *lv["best"]["mujoco_members"].values()]
                peak = max(c["peak_torque_from_rest_Nm"] for c in replays) / lv["torque_limit_Nm"]
                assert abs(float(row[9]) - peak) <= 5e-5
                assert row[6].endswith("(all feasible)") == all(
                    m["feasible"] for m in lv["best"]["robustness"].values()
                )
        assert gait["provenance"]["command"] in page
    from pd_mujoco.design.problem import CONVERGED_TOLERANCE

    for objective, runs in (
        ("settled", ("gait_study", "gait_study_seed1")),
        ("from-rest", ("gait_study_from_rest", "gait_study_from_rest_seed1")),
        ("robust settled", ("gait_study_robust", "gait_study_robust_seed1")),
    ):  # the two seeds side by side: each cell, the faster, and whether they agree
        seeds = [json.loads((ROOT / "docs" / "runs" / r / "summary.json").read_text()) for r in runs]
        page = gaits.split(f"## The same study with seeds 0 and 1, {objective} objective")[1].split("\n## ")[0]
        rows = {(r[0], r[1]): r for r in _rows(page, "") if r[0] in seeds[0]["designs"]}
        for d, v in seeds[0]["designs"].items():
            for a, b in zip(v["levels"], seeds[1]["designs"][d]["levels"]):
                row = rows[(d, f"{a['torque_limit_Nm']:g} N m")]
                speeds = [lv["best"]["objective_speed_m_per_s"] if lv["best"] else None for lv in (a, b)]
                for cell, speed in zip(row[2:4], speeds):
                    assert cell == "none found" if speed is None else _close(cell.removesuffix(" (n.c.)"), 100 * speed)
                if None not in speeds:
                    assert _close(row[5], 100 * max(speeds))
                    agree = abs(speeds[0] - speeds[1]) <= CONVERGED_TOLERANCE[d] * max(speeds)
                    assert row[6] == ("yes" if agree else "**no**")
    atlas = json.loads((ROOT / "docs" / "runs" / "atlas" / "summary.json").read_text())
    page = (ROOT / "docs" / "results" / "atlas.md").read_text()
    for name, n in atlas["classes"].items():
        (row,) = _rows(page, f"{name} |")
        assert int(row[1]) == n and _close(row[2], 100 * n / atlas["done_points"])
    assert sum(atlas["classes"].values()) == atlas["done_points"]


def test_report_refuses_a_folder_without_a_run_and_writes_nothing(tmp_path):
    (tmp_path / "empty").mkdir()
    done = subprocess.run(
        [
            sys.executable,
            str(ROOT / "scripts" / "report.py"),
            str(RUNS[0]),
            str(tmp_path / "empty"),
            "--out",
            str(tmp_path / "out"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
        env=_env(),
    )
    assert done.returncode == 2 and done.stderr.count("\n") == 1 and "is not a run folder" in done.stderr
    assert not (tmp_path / "out").exists()
    unknown = tmp_path / "unknown"
    unknown.mkdir()
    (unknown / "summary.json").write_text(json.dumps({"kind": "nothing"}))
    with pytest.raises(ValueError, match="declares the unknown kind 'nothing'"):
        load(unknown)


def test_readme_gait_table_is_the_faster_of_both_seeds():
    """The README's gait table: per objective, design and bound, the faster of the two saved
    seeds' answers, marked n.c. where the seeds disagree beyond the convergence tolerance."""
    from pd_mujoco.design.problem import CONVERGED_TOLERANCE

    readme = (ROOT / "README.md").read_text()
    table = [r for r in _rows(readme.replace("\n  |", "\n|"), "") if r and r[0].replace(".", "").isdigit()]
    assert len(table) == 5
    for col, runs in (
        (1, ("gait_study", "gait_study_seed1")),
        (2, ("gait_study_from_rest", "gait_study_from_rest_seed1")),
        (3, ("gait_study_robust", "gait_study_robust_seed1")),
    ):
        seeds = [json.loads((ROOT / "docs" / "runs" / r / "summary.json").read_text()) for r in runs]
        for row in table:
            cells = row[col].split(" / ")
            for cell, (d, v) in zip(cells, seeds[0]["designs"].items()):
                (a,) = [lv for lv in v["levels"] if f"{lv['torque_limit_Nm']:g}" == row[0]]
                (b,) = [lv for lv in seeds[1]["designs"][d]["levels"] if f"{lv['torque_limit_Nm']:g}" == row[0]]
                speeds = [lv["best"]["objective_speed_m_per_s"] for lv in (a, b) if lv["best"]]
                if not speeds:
                    assert cell == "none found"
                    continue
                agree = len(speeds) == 2 and abs(speeds[0] - speeds[1]) <= CONVERGED_TOLERANCE[d] * max(speeds)
                assert cell.startswith("n.c. (") != agree, (row[0], d, cell)
                assert _close(cell.removeprefix("n.c. (").removesuffix(")"), 100 * max(speeds)), (row[0], d, cell)


PAGES = sorted((ROOT / "docs").glob("*.md"))


@pytest.mark.slow
@pytest.mark.parametrize("page", [p.name for p in PAGES if commands(p.read_text())])
def test_every_command_line_of_a_page_runs_as_typed(page, tmp_path):
    """Each command line of a docs page (the rule: tests/_doc_commands.py), run as typed, in
    order, in a sandbox that looks like a fresh clone with the venv active; each under a time
    cap. The few that take hours or need a display or a cluster run their stated stand-in."""
    failures = run_page(page, (ROOT / "docs" / page).read_text(), tmp_path)
    assert not failures, "\n".join(failures)


def test_every_command_is_in_a_bash_block_and_every_stand_in_is_used():
    texts = {p.name: p.read_text() for p in PAGES} | {"README.md": (ROOT / "README.md").read_text()}
    hidden = {name: indented_commands(text) for name, text in texts.items() if indented_commands(text)}
    assert not hidden, f"commands in indented blocks (put them in ```bash blocks): {hidden}"
    lines = [c for text in texts.values() for c in commands(text)]
    unused = [pattern for pattern, _, _ in INSTEAD if not any(re.search(pattern, c) for c in lines)]
    assert not unused, f"stand-ins that no command needs any more (remove them): {unused}"
    assert not [c for c in lines if re.search(r"\bDIR\b|GAIT\.json|FIG\.png|XYZ", c) and not replacement(c)]
