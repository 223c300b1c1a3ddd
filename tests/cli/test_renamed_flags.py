"""Flag names that changed are gone, refused in one line: the torque bound's old flag, and
bifurcation.py's --workers (it set threads, not processes: --threads)."""

import pytest


def test_the_torque_bounds_old_flag_is_refused_in_one_line(tmp_path, capsys):
    from pd_mujoco.cli import optimize_gait

    with pytest.raises(SystemExit) as exit_:
        optimize_gait.main(["--max-torque", "0.3", "--out", str(tmp_path / "o")])
    assert exit_.value.code == 2
    (error,) = capsys.readouterr().err.splitlines()
    assert error == "optimize_gait.py: error: unrecognized arguments: --max-torque 0.3"
    assert not list(tmp_path.iterdir())


def test_bifurcations_old_workers_flag_is_refused_in_one_line(tmp_path, capsys):
    from pd_mujoco.cli import bifurcation

    with pytest.raises(SystemExit) as exit_:
        bifurcation.main(["--workers", "2", "--out", str(tmp_path / "b")])
    assert exit_.value.code == 2
    (error,) = capsys.readouterr().err.splitlines()
    assert "unrecognized arguments: --workers 2" in error
    assert not list(tmp_path.iterdir())
