"""optimize_gait.py --resume DIR (issue 32, item 5): a study interrupted after some stages of
searches, resumed, writes the summary.json of the uninterrupted study (apart from the
provenance's date and the wall time), without running the kept stages again."""

import json

import pytest

from pd_mujoco.cli import optimize_gait
from pd_mujoco.cli.resume import journal_path
from pd_mujoco.design import study

#: A tiny study: one design, one bound, two period starts, 24 evaluations an answer.
TINY = ["--design", "pdc", "--budget", "24", "--periods", "0.9", "--cycles", "2", "--workers", "1"]
TINY += ["--no-library", "--quiet", "--restarts", "2"]


def _summary(folder) -> dict:
    s = json.loads((folder / "summary.json").read_text())
    del s["provenance"]["date"], s["settings"]["wall_time_s"]
    return s


def _counting(monkeypatch, calls, stop_at=None):
    """run_searches, counting its stages (a KeyboardInterrupt at stage `stop_at`, 1-based)."""
    real = study.run_searches

    def run_searches(jobs, **kw):
        calls.append(len(jobs))
        if len(calls) == stop_at:
            raise KeyboardInterrupt  # Ctrl-C in this stage
        return real(jobs, **kw)

    monkeypatch.setattr(study, "run_searches", run_searches)


@pytest.mark.slow
def test_an_interrupted_study_resumes_to_the_uninterrupted_summary(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    stages, cut_calls, resumed_calls = [], [], []
    with monkeypatch.context() as m:
        _counting(m, stages)
        assert optimize_gait.main([*TINY, "--out", "whole"]) == 0
    assert len(stages) >= 2  # up the bound, then refinement
    with monkeypatch.context() as m:
        _counting(m, cut_calls, stop_at=2)
        capsys.readouterr()
        assert optimize_gait.main([*TINY, "--out", "cut"]) == 130
    err = capsys.readouterr().err
    assert "--resume cut" in err and len(err.splitlines()) == 1, err
    assert not (tmp_path / "cut").exists() and journal_path(tmp_path / "cut").is_dir()
    assert optimize_gait.main([*TINY, "--out", "cut"]) == 2  # a fresh run would drop the kept stage
    assert "continue it with --resume 'cut'" in capsys.readouterr().err
    assert optimize_gait.main(["--resume", "cut", "--seed", "3"]) == 2  # the study's flags are its own
    with monkeypatch.context() as m:
        _counting(m, resumed_calls)
        assert optimize_gait.main(["--resume", "cut"]) == 0
    assert resumed_calls == stages[1:]  # the kept first stage is not run again
    whole, cut = _summary(tmp_path / "whole"), _summary(tmp_path / "cut")
    assert cut["provenance"]["command"] == whole["provenance"]["command"].replace("--out whole", "--out cut")
    cut["provenance"]["command"] = whole["provenance"]["command"]
    assert cut == whole
    assert not journal_path(tmp_path / "cut").exists()
    assert optimize_gait.main(["--resume", "cut"]) == 2  # finished: nothing to resume
