"""Flag names that changed: the torque bound's old flag is gone (refused in one line), and
bifurcation.py's --workers still works with a warning line (cli.parsing.warn_renamed_flag)."""

import pytest


def test_the_torque_bounds_old_flag_is_refused_in_one_line(tmp_path, capsys):
    from pd_mujoco.cli import optimize_gait

    with pytest.raises(SystemExit) as exit_:
        optimize_gait.main(["--max-torque", "0.3", "--out", str(tmp_path / "o")])
    assert exit_.value.code == 2
    (error,) = capsys.readouterr().err.splitlines()
    assert error == "optimize_gait.py: error: unrecognized arguments: --max-torque 0.3"
    assert not list(tmp_path.iterdir())


def test_bifurcations_workers_flag_still_works_with_a_warning_line(tmp_path, capsys):
    from pd_mujoco.cli import bifurcation

    assert bifurcation.main(["--workers", "0", "--out", str(tmp_path / "b")]) == 2
    warning, error = capsys.readouterr().err.splitlines()
    assert "--workers is deprecated here (it sets threads, not processes); use --threads" in warning
    assert error == "bifurcation.py: error: --threads must be an integer >= 1, got 0"
    assert not list(tmp_path.iterdir())
