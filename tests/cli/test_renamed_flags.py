"""The old flag names that still work with a warning line (cli.parsing.warn_renamed_flag)."""


def test_the_old_flag_names_still_work_with_a_warning_line(tmp_path, capsys):
    from pd_mujoco.cli import bifurcation, optimize_gait

    assert optimize_gait.main(["--max-torque", "-1", "--out", str(tmp_path / "o")]) == 2
    warning, error = capsys.readouterr().err.splitlines()
    assert warning == "optimize_gait.py: warning: --max-torque is deprecated; use --torque-limit"
    assert error.startswith("optimize_gait.py: error: --torque-limit = -1.0")
    assert bifurcation.main(["--workers", "0", "--out", str(tmp_path / "b")]) == 2
    warning, error = capsys.readouterr().err.splitlines()
    assert "--workers is deprecated here (it sets threads, not processes); use --threads" in warning
    assert error == "bifurcation.py: error: --threads must be an integer >= 1, got 0"
    assert not list(tmp_path.iterdir())
