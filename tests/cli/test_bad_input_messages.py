"""Issue 34 item 12's rest and issue 32 item 5: one line for what used to be a traceback or
numpy's text (the exact engine's step-size failure, damaged CSVs), the command's own name
(`pd-run-cycle` or `run_cycle.py`) in usage lines, errors and provenance, and every option's
default in `--help`."""

import json
import subprocess
import sys
from pathlib import Path

import pytest
from test_bad_input import SCRIPTS, _run_here, _snapshot

from pd_mujoco import Params
from pd_mujoco.cli.parsing import OneLineParser
from pd_mujoco.engines import exact
from pd_mujoco.engines.setup import RunSetup
from pd_mujoco.provenance import command_name, provenance
from pd_mujoco.trajectory import CSV_COLUMNS

BIN = Path(sys.executable).parent
COMMANDS = sorted(p.stem for p in SCRIPTS.glob("*.py") if not p.stem.startswith("_"))
SUBCOMMANDS = {"atlas": [["run"], ["plot"], ["info"], ["check"]], "optimize_gait": [["check"], ["library"]]}


def _failing_solver(monkeypatch):
    """DOP853 as it ends when its step falls below the spacing of t (status -1, its message)."""
    real = exact.solve_ivp

    def solve_ivp(*args, **kw):
        sol = real(*args, **kw)
        sol.status, sol.message = -1, "Required step size is less than spacing between numbers."
        return sol

    monkeypatch.setattr(exact, "solve_ivp", solve_ivp)


def test_the_exact_engines_step_size_failure_is_a_value_error_naming_the_time(monkeypatch):
    _failing_solver(monkeypatch)
    with pytest.raises(exact.IntegrationFailed, match=r"^the exact engine cannot integrate past t = [0-9.e-]+ s: Req"):
        exact.simulate_reference(RunSetup(Params.paper(), system="pdc", duration=0.1))
    assert issubclass(exact.IntegrationFailed, ValueError)


def test_run_cycle_on_the_exact_engines_failure_is_one_line_exit_2(tmp_path, monkeypatch, capsys):
    _failing_solver(monkeypatch)
    monkeypatch.chdir(tmp_path)
    rc, err = _run_here("run_cycle", ["--engine", "exact", "--cycles", "1", "--quiet", "--out", "new"], capsys)
    assert rc == 2 and len(err.splitlines()) == 1, err[-2000:]
    assert err.startswith("run_cycle.py: error: ") and "cannot integrate past t = " in err
    assert list(tmp_path.iterdir()) == []  # no folder, no staging folder, no lock


#: Damaged trajectory tables (lines of the CSV after the header) and the message's piece.
_COLUMNS = list(CSV_COLUMNS.values())
_ROW = ",".join(["0.5"] * len(_COLUMNS))
DAMAGED = {
    "no rows": ([",".join(_COLUMNS)], "a header and no rows of numbers"),
    "empty file": ([], "no header line"),
    "a word in a row": ([",".join(_COLUMNS), _ROW, _ROW.replace("0.5", "abc", 2)], "line 3, column 't_s': 'abc'"),
    "a cut row": ([",".join(_COLUMNS), _ROW, _ROW[: len(_ROW) // 2]], "line 3 has 6 fields, the header 11"),
    "one column": ([",".join(_COLUMNS), "0.5"], "line 2 has 1 fields"),
}


@pytest.mark.parametrize("damage", DAMAGED)
def test_a_damaged_trajectory_csv_is_one_line_naming_file_line_and_column(tmp_path, monkeypatch, capsys, damage):
    lines, piece = DAMAGED[damage]
    run = tmp_path / "run"
    run.mkdir()
    (run / "summary.json").write_text(json.dumps({"params": Params.paper().as_dict()}))
    for system in ("viscoelastic", "pdc"):
        (run / f"trajectory_{system}.csv").write_text("".join(f"{line}\n" for line in lines))
    monkeypatch.chdir(tmp_path)
    before = _snapshot(tmp_path)
    rc, err = _run_here("render_video", ["--run", "run", "--out", "v.mp4"], capsys)
    assert rc == 2 and len(err.splitlines()) == 1, err  # no numpy UserWarning line before it
    assert "trajectory_viscoelastic.csv" in err and piece in err, err
    assert "usecols" not in err and "float64" not in err  # numpy's own wording
    assert _snapshot(tmp_path) == before


def test_command_name_is_the_entry_point_only_when_that_runs(monkeypatch):
    monkeypatch.setattr(sys, "argv", ["/venv/bin/pd-run-cycle", "--cycles", "1"])
    assert command_name("run_cycle.py") == "pd-run-cycle"
    assert command_name("optimize_gait.py check") == "optimize_gait.py check"  # another command's entry point
    assert provenance("run_cycle.py", ["--cycles", "1"])["command"] == "pd-run-cycle --cycles 1"
    monkeypatch.setattr(sys, "argv", ["/venv/bin/pd-optimize-gait", "check"])
    assert command_name("optimize_gait.py check") == "pd-optimize-gait check"
    monkeypatch.setattr(sys, "argv", ["scripts/run_cycle.py"])
    assert command_name("run_cycle.py") == "run_cycle.py"
    assert provenance("run_cycle.py", ["--cycles", "1"])["command"] == "python scripts/run_cycle.py --cycles 1"


@pytest.mark.slow
@pytest.mark.parametrize("name", COMMANDS)
def test_each_installed_command_says_its_own_name_in_usage(tmp_path, name):
    entry = "pd-" + name.replace("_", "-")
    usage = subprocess.run([str(BIN / entry), "--help"], capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert usage.returncode == 0 and usage.stdout.startswith(f"usage: {entry} "), usage.stdout[:200]
    assert f"{name}.py" not in usage.stdout.split("\n\n")[0]  # the usage lines name one program


@pytest.mark.slow
def test_the_installed_command_and_the_script_each_say_their_own_name_in_errors(tmp_path):
    for argv0, called in (
        ([str(BIN / "pd-crossval")], "pd-crossval"),
        ([sys.executable, str(SCRIPTS / "crossval.py")], "crossval.py"),
    ):
        bad = subprocess.run(
            [*argv0, "--periods", "0", "--out", "x"], capture_output=True, text=True, timeout=120, cwd=tmp_path
        )
        assert bad.returncode == 2 and bad.stderr.startswith(f"{called}: error: --periods"), bad.stderr
        assert len(bad.stderr.splitlines()) == 1 and list(tmp_path.iterdir()) == []


def _option_blocks(help_text: str) -> dict:
    """{option string: the text of its entry} of an argparse --help."""
    blocks, current = {}, None
    for line in help_text.splitlines():
        words = line.split()
        if line.startswith("  -") and words:
            current = words[0].rstrip(",")
            blocks[current] = line
            for word in words[1:]:
                if word.startswith("--"):
                    blocks[word.rstrip(",")] = line
        elif current and line.startswith("      "):
            blocks[current] += " " + line.strip()
        else:
            current = None
    return blocks


@pytest.mark.parametrize("name", COMMANDS)
def test_every_option_with_a_default_shows_it_in_help(monkeypatch, capsys, name):
    """Each command's (and sub-command's) --help: an option whose default is a value says
    'default' in its entry."""
    seen = []
    real = OneLineParser.print_help

    def print_help(self, file=None):
        seen.append(self)
        real(self, file)

    monkeypatch.setattr(OneLineParser, "print_help", print_help)
    monkeypatch.setenv("COLUMNS", "100")
    for words in [[], *SUBCOMMANDS.get(name, [])]:
        rc, _ = _run_here(name, [*words, "--help"], capsys)
        assert rc == 0
    assert seen
    for parser in seen:
        blocks = _option_blocks(parser.format_help())
        for action in parser._actions:
            default = action.default
            if not action.option_strings or default in (None, False, [], "==SUPPRESS==") or action.nargs == 0:
                continue
            entry = blocks[action.option_strings[-1]]
            assert "default" in entry.lower(), (parser.prog, entry)
