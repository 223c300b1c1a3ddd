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


def test_contact_settings_take_presets_and_tuples():
    from pd_mujoco.cli import contact_settings
    from pd_mujoco.model import ContactSettings

    assert contact_settings([]) == ContactSettings()
    assert contact_settings(["preset=precise"]) == ContactSettings.precise()
    assert contact_settings(["preset=default"]) == ContactSettings()
    # the preset is the base wherever it appears; the other items override its fields
    c = contact_settings(["impratio=20", "preset=precise", "solimp=0.8,0.9,0.002,0.5,2"])
    assert c.impratio == 20 and c.friction_damping == 2000 and c.solimp == (0.8, 0.9, 0.002, 0.5, 2.0)
    assert contact_settings(["noslip_iterations=3"]).noslip_iterations == 3
    assert contact_settings(["diagexact=true"]).diagexact is True
    for bad, word in (["preset=bogus"], "bogus"), (["solimp=a,b"], "numbers"), (["solimp=0.9"], "solimp"), \
                     (["preset"], "NAME=VALUE"), (["diagexact=maybe"], "true or false"):
        with pytest.raises(ValueError, match=word):
            contact_settings(bad)
