"""pd_mujoco.io.atomic_write: a file appears whole or not at all, with no temporary left behind."""

import os

import numpy as np
import pytest

from pd_mujoco.io import atomic_path, atomic_write


def test_text_bytes_and_writers_land_whole_with_plain_permissions(tmp_path):
    assert atomic_write(tmp_path / "a.json", '{"x": 1}\n').read_text() == '{"x": 1}\n'
    assert atomic_write(tmp_path / "b.bin", b"\x00\x01").read_bytes() == b"\x00\x01"
    table = np.arange(6.0).reshape(3, 2)
    atomic_write(tmp_path / "c.csv", lambda tmp: np.savetxt(tmp, table, delimiter=","))
    np.testing.assert_array_equal(np.loadtxt(tmp_path / "c.csv", delimiter=","), table)
    umask = os.umask(0)
    os.umask(umask)
    assert (tmp_path / "a.json").stat().st_mode & 0o777 == 0o666 & ~umask
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.json", "b.bin", "c.csv"]


def test_the_writer_sees_a_name_with_the_same_suffix_in_the_same_folder(tmp_path):
    seen = []
    atomic_write(tmp_path / "fig.png", lambda tmp: (seen.append(tmp), tmp.write_bytes(b"png")))
    assert seen[0].parent == tmp_path and seen[0].suffix == ".png" and seen[0].name.startswith(".")


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path):
    path = atomic_write(tmp_path / "s.json", "old\n")

    def half_then_fail(tmp):
        tmp.write_text("ne")
        raise OSError("disk full")

    with pytest.raises(OSError, match="disk full"):
        atomic_write(path, half_then_fail)
    with pytest.raises(KeyboardInterrupt):
        with atomic_path(path) as tmp:
            tmp.write_text("new")
            raise KeyboardInterrupt
    assert path.read_text() == "old\n" and [p.name for p in tmp_path.iterdir()] == ["s.json"]
    with pytest.raises(TypeError, match="content must be"):
        atomic_write(path, 3)
