"""pd_mujoco.cli: one-line argument errors, and result folders written whole or not at all."""

import os

import pytest

from pd_mujoco.cli import OneLineParser, staged_folder


def test_parser_error_is_one_line_with_status_2(capsys):
    ap = OneLineParser(prog="x.py")
    ap.add_argument("--n", type=int)
    with pytest.raises(SystemExit) as e:
        ap.parse_args(["--n", "many"])
    assert e.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "many" in err[0]


def test_staged_folder_appears_whole_with_mkdir_permissions(tmp_path):
    out = tmp_path / "sub" / "result"
    with staged_folder(out) as tmp:
        assert not out.exists()
        (tmp / "a.txt").write_text("a")
    assert (out / "a.txt").read_text() == "a"
    os.mkdir(tmp_path / "plain")
    assert out.stat().st_mode & 0o777 == (tmp_path / "plain").stat().st_mode & 0o777
    assert sorted(p.name for p in out.parent.iterdir()) == ["result"]


def test_staged_folder_leaves_nothing_and_keeps_the_old_folder_on_error(tmp_path):
    out = tmp_path / "result"
    out.mkdir()
    (out / "old.txt").write_text("old")
    with pytest.raises(RuntimeError):
        with staged_folder(out) as tmp:
            (tmp / "half.txt").write_text("half")
            raise RuntimeError("failed half-way")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["result"]
    assert sorted(p.name for p in out.iterdir()) == ["old.txt"]
