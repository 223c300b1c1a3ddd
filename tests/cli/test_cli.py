"""pd_mujoco.cli: one-line argument errors, result folders claimed before a run and written whole
or not at all, and the one-line endings of a script (bad input, Ctrl-C)."""

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from pd_mujoco import Params, checks
from pd_mujoco.cli.exits import EXIT_INTERRUPTED, interrupted_resumable, run_main
from pd_mujoco.cli.parsing import (
    OneLineParser,
    add_cluster_flags,
    add_run_folder_flags,
    cluster_workers,
    contact_settings,
    name_values,
    param_overrides,
    run_folder,
)
from pd_mujoco.engines.mujoco.model import ContactSettings
from pd_mujoco.folders import MARKER, claim_file, claim_folder, is_result_folder, staged_folder


def test_parser_error_is_one_line_with_status_2(capsys):
    ap = OneLineParser(prog="x.py")
    ap.add_argument("--n", type=int)
    with pytest.raises(SystemExit) as e:
        ap.parse_args(["--n", "many"])
    assert e.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "many" in err[0]


def test_name_values_converts_and_names_the_bad_item():
    assert name_values("--x", ["a=1", " b=2.5"]) == {"a": 1.0, "b": 2.5}
    with pytest.raises(ValueError, match=r"^--x 'a=3': a is given twice \('a=1' before\); give it once$"):
        name_values("--x", ["a=1", " b=2.5", "a=3"])  # which one was meant?
    assert name_values("--at", ["h=1.5", "mode=torque"], kind=str) == {"h": "1.5", "mode": "torque"}
    with pytest.raises(ValueError, match=r"^--x 'a': expected NAME=VALUE$"):
        name_values("--x", ["a"])
    with pytest.raises(ValueError, match=r"^--x 'c=1': expected NAME=VALUE with NAME one of a, b$"):
        name_values("--x", ["c=1"], names=("a", "b"))
    with pytest.raises(ValueError, match=r"^--x 'a=one': 'one' is not a number$"):
        name_values("--x", ["a=one"])


def test_param_overrides_apply_on_the_paper_values():
    assert param_overrides(["mu=0.02", "rho=2.0"]) == Params.paper().replace(mu=0.02, rho=2.0)
    with pytest.raises(ValueError, match="'q'"):
        param_overrides(["q=1"])
    kinds = {"n": int, "t": float}
    assert name_values("--c", ["n=3", "t=1e-3"], names=kinds, kind=kinds) == {"n": 3, "t": 1e-3}
    with pytest.raises(ValueError, match=r"^--c 'n=2.5': '2.5' is not a int$"):
        name_values("--c", ["n=2.5"], names=kinds, kind=kinds)
    assert contact_settings([]) == ContactSettings()


def test_cluster_flags_size_a_local_cluster_and_refuse_workers_beside_a_scheduler(monkeypatch):
    monkeypatch.delenv("DASK_SCHEDULER_ADDRESS", raising=False)
    ap = OneLineParser(prog="x.py")
    add_cluster_flags(ap)
    assert cluster_workers(ap.parse_args([])) == checks.cores()
    assert cluster_workers(ap.parse_args(["--workers", "1"])) == 1
    assert cluster_workers(ap.parse_args(["--scheduler", "tcp://h:8786"])) is None
    monkeypatch.setenv("DASK_SCHEDULER_ADDRESS", "tcp://h:8786")
    assert cluster_workers(ap.parse_args([])) is None
    with pytest.raises(ValueError, match="^--workers sets the size of a local cluster; the cluster at --scheduler"):
        cluster_workers(ap.parse_args(["--workers", "1"]))


def test_run_folder_is_out_or_runs_name_and_the_local_time(monkeypatch):
    ap = OneLineParser(prog="x.py")
    add_run_folder_flags(ap, "x", "replace it")
    assert run_folder(ap.parse_args(["--out", "here"]), "x") == Path("here")
    monkeypatch.setattr(time, "strftime", lambda fmt: fmt.replace("%Y%m%d-%H%M%S", "20260102-030405"))
    assert run_folder(ap.parse_args(["--force"]), "x") == Path("runs/x-20260102-030405")


def test_an_interrupted_resumable_run_says_what_it_kept(capsys):
    assert interrupted_resumable("x.py", "o", replaced=True, new="store", kept="chunks") == EXIT_INTERRUPTED
    assert interrupted_resumable("x.py", "o", replaced=False, new="store", kept="chunks") == EXIT_INTERRUPTED
    assert capsys.readouterr().err.splitlines() == [
        "x.py: interrupted; o is left as it was (the new store was not kept)",
        "x.py: interrupted; the chunks written are kept: continue with the same command and --resume",
    ]


def test_staged_folder_appears_whole_with_mkdir_permissions(tmp_path):
    out = tmp_path / "sub" / "result"
    with staged_folder(out) as tmp:
        assert not out.exists()
        (tmp / "a.txt").write_text("a")
    assert (out / "a.txt").read_text() == "a"
    os.mkdir(tmp_path / "plain")
    assert out.stat().st_mode & 0o777 == (tmp_path / "plain").stat().st_mode & 0o777
    assert sorted(p.name for p in out.parent.iterdir()) == ["result"]
    assert sorted(p.name for p in out.iterdir()) == [MARKER, "a.txt"]


def test_staged_folder_leaves_nothing_and_keeps_the_old_folder_on_error(tmp_path):
    out = tmp_path / "result"
    out.mkdir()
    (out / MARKER).write_text("")
    (out / "old.txt").write_text("old")
    with pytest.raises(RuntimeError):
        with staged_folder(out) as tmp:
            (tmp / "half.txt").write_text("half")
            raise RuntimeError("failed half-way")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["result"]
    assert sorted(p.name for p in out.iterdir()) == [MARKER, "old.txt"]


# --- claim_folder: taking --out before the run -------------------------------------------------


def _entries(folder):
    return sorted(p.name for p in folder.iterdir())


def test_claim_refuses_files_symlinks_existing_folders_and_unwritable_parents(tmp_path):
    (tmp_path / "afile").write_text("x")
    (tmp_path / "real").mkdir()
    (tmp_path / "link").symlink_to("real")
    (tmp_path / "dangling").symlink_to("nowhere")
    cases = [
        ("afile", True, "is a file, not a folder"),
        ("link", True, "is a symbolic link"),
        ("dangling", False, "is a symbolic link"),
        ("real", False, "exists; pass --force"),
        ("afile/sub", False, "is a file, not a folder"),
        ("/proc/pd_x/run", False, "cannot create folder"),
        ("/proc/run", False, "cannot write in folder '/proc'"),
    ]
    for out, force, message in cases:
        with pytest.raises(ValueError, match=message):
            claim_folder(tmp_path / out if not out.startswith("/") else out, force=force)
    assert _entries(tmp_path) == ["afile", "dangling", "link", "real"]
    claim_folder(tmp_path / "real", force=True).release()
    assert _entries(tmp_path) == ["afile", "dangling", "link", "real"]


def test_a_claimed_folder_cannot_be_claimed_again_until_released(tmp_path):
    first = claim_folder(tmp_path / "run")
    with pytest.raises(ValueError, match=rf"exists or is being written: another run \(pid {os.getpid()}\)"):
        claim_folder(tmp_path / "run", force=True)
    assert _entries(tmp_path) == [".run.lock"]
    first.release()
    assert _entries(tmp_path) == []
    claim_folder(tmp_path / "run").release()


def test_a_lock_held_by_another_process_refuses_and_a_dead_ones_lock_does_not(tmp_path):
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sys; from pd_mujoco.folders import claim_folder; "
            "c = claim_folder(sys.argv[1]); print('held', flush=True); sys.stdin.read()",
            str(tmp_path / "run"),
        ],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(ValueError, match=rf"another run \(pid {holder.pid}\)"):
            claim_folder(tmp_path / "run")
    finally:
        holder.kill()  # dies without releasing: its lock file stays, its flock goes
        holder.wait()
    assert (tmp_path / ".run.lock").exists()
    with staged_folder(claim_folder(tmp_path / "run")) as tmp:
        (tmp / "a.txt").write_text("a")
    assert _entries(tmp_path) == ["run"]


def test_parents_the_claim_made_are_removed_when_nothing_is_written(tmp_path):
    claim_folder(tmp_path / "a" / "b" / "run").release()
    assert _entries(tmp_path) == []
    with pytest.raises(RuntimeError):
        with staged_folder(claim_folder(tmp_path / "a" / "b" / "run")):
            raise RuntimeError("failed")
    assert _entries(tmp_path) == []


def test_force_replaces_only_a_result_folder_and_leaves_nothing_aside(tmp_path):
    out = tmp_path / "run"
    with staged_folder(claim_folder(out)) as tmp:
        (tmp / "old.txt").write_text("old")
    assert is_result_folder(out) and _entries(out) == [MARKER, "old.txt"]
    with staged_folder(claim_folder(out, force=True)) as tmp:
        (tmp / "new.txt").write_text("new")
    assert _entries(tmp_path) == ["run"] and _entries(out) == [MARKER, "new.txt"]
    theirs = tmp_path / "theirs"
    theirs.mkdir()
    (theirs / "precious.txt").write_text("a user's file")
    with pytest.raises(ValueError, match=r"^--out '.*theirs' exists and is not a pd_mujoco result folder"):
        claim_folder(theirs, force=True)
    assert _entries(theirs) == ["precious.txt"]
    (tmp_path / "empty").mkdir()  # nothing to lose
    claim_folder(tmp_path / "empty", force=True).release()


def test_force_never_takes_root_home_cwd_or_a_folder_above_it(tmp_path, monkeypatch):
    work = tmp_path / "home" / "work"
    work.mkdir(parents=True)
    (work / MARKER).write_text("")  # even marked
    monkeypatch.chdir(work)
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    for out, what in (
        (".", "the current folder"),
        (str(work), "the current folder"),
        ("..", "the home folder"),
        (str(tmp_path), "a folder above the current one"),
        ("/", "the root folder"),
    ):
        with pytest.raises(ValueError, match=rf"^--out '{re.escape(out)}' is {what}; "):
            claim_folder(out, force=True)
    assert _entries(work) == [MARKER]


def test_claim_file_refuses_links_folders_existing_files_and_locks(tmp_path):
    (tmp_path / "old.mp4").write_bytes(b"old")
    (tmp_path / "dangling.mp4").symlink_to("nowhere.mp4")
    (tmp_path / "dir.mp4").mkdir()
    for name, force, message in (
        ("old.mp4", False, "exists; pass --force"),
        ("dangling.mp4", True, "symbolic link"),
        ("dir.mp4", True, "is a folder"),
        ("v.avi", True, "expected a .mp4 file"),
        ("no/v.mp4", True, "does not exist"),
    ):
        with pytest.raises(ValueError, match=message):
            claim_file(tmp_path / name, force=force, flag="--video", suffix=".mp4")
    claim = claim_file(tmp_path / "old.mp4", force=True, suffix=".mp4")
    assert claim.replace
    with pytest.raises(ValueError, match=r"another run \(pid"):
        claim_file(tmp_path / "old.mp4", force=True, suffix=".mp4")
    claim.release()
    assert _entries(tmp_path) == ["dangling.mp4", "dir.mp4", "old.mp4"]


def test_a_folder_that_appeared_during_the_run_is_not_replaced(tmp_path):
    out = tmp_path / "run"
    claim = claim_folder(out)
    out.mkdir()  # written meanwhile by something that does not take the lock
    (out / "theirs.txt").write_text("theirs")
    with pytest.raises(ValueError, match="appeared while this run was writing it"):
        with staged_folder(claim) as tmp:
            (tmp / "ours.txt").write_text("ours")
    assert _entries(tmp_path) == ["run"] and _entries(out) == ["theirs.txt"]


def test_what_a_killed_run_left_is_tidied_and_an_old_folder_set_aside_comes_back(tmp_path):
    (tmp_path / ".run.tmp-abc").mkdir()  # a half-written staging folder
    (tmp_path / ".run.old-def").mkdir()  # the old result, set aside for a replacement that never happened
    (tmp_path / ".run.old-def" / "old.txt").write_text("old")
    (tmp_path / ".run.old-def" / MARKER).write_text("")
    claim = claim_folder(tmp_path / "run", force=True)
    assert claim.replace and _entries(tmp_path) == [".run.lock", "run"]
    assert _entries(tmp_path / "run") == [MARKER, "old.txt"]
    claim.release()


# --- run_main: how a script ends -------------------------------------------------------------


def test_run_main_turns_value_errors_and_ctrl_c_into_one_line(tmp_path, capsys):
    def bad(argv):
        raise ValueError("--num must be >= 1,\ngot 0")

    assert run_main("x.py", bad) == 2
    assert capsys.readouterr().err == "x.py: error: --num must be >= 1, got 0\n"

    def interrupted_in_the_run(argv):
        claim_folder(tmp_path / "a" / "run")
        raise KeyboardInterrupt

    assert run_main("x.py", interrupted_in_the_run) == 130
    assert capsys.readouterr().err == "x.py: interrupted; nothing written\n"
    assert _entries(tmp_path) == []  # the claim (lock, parent folders) is released

    def interrupted_while_writing(argv):
        with staged_folder(claim_folder(tmp_path / "first")) as tmp:
            (tmp / "a.txt").write_text("a")
        with staged_folder(claim_folder(tmp_path / "second")) as tmp:
            (tmp / "half.txt").write_text("half")
            raise KeyboardInterrupt

    assert run_main("x.py", interrupted_while_writing) == 130
    assert capsys.readouterr().err == f"x.py: interrupted; kept {tmp_path / 'first'} (complete); nothing else written\n"
    assert _entries(tmp_path) == ["first"]

    def disk_full(argv):
        raise OSError(28, "No space left on device")

    assert run_main("x.py", disk_full) == 1
    assert capsys.readouterr().err.count("\n") == 1


def test_contact_settings_take_presets_and_tuples():
    from pd_mujoco.cli.parsing import contact_settings
    from pd_mujoco.engines.mujoco.model import ContactSettings

    assert contact_settings([]) == ContactSettings()
    assert contact_settings(["preset=precise"]) == ContactSettings.precise()
    assert contact_settings(["preset=default"]) == ContactSettings()
    # the preset is the base wherever it appears; the other items override its fields
    c = contact_settings(["impratio=20", "preset=precise", "solimp=0.8,0.9,0.002,0.5,2"])
    assert c.impratio == 20 and c.solimp == (0.8, 0.9, 0.002, 0.5, 2.0)
    assert (c.timestep, c.friction_damping) == (
        ContactSettings.precise().timestep,
        ContactSettings.precise().friction_damping,
    )
    assert contact_settings(["noslip_iterations=3"]).noslip_iterations == 3
    assert contact_settings(["diagexact=true"]).diagexact is True
    for bad, word in (
        (["preset=bogus"], "bogus"),
        (["solimp=a,b"], "numbers"),
        (["solimp=0.9"], "solimp"),
        (["preset"], "NAME=VALUE"),
        (["diagexact=maybe"], "true or false"),
    ):
        with pytest.raises(ValueError, match=word):
            contact_settings(bad)


def test_run_main_takes_sigterm_like_ctrl_c_and_a_closed_pipe_quietly(capsys):
    def terminated(argv):
        os.kill(os.getpid(), signal.SIGTERM)
        raise AssertionError("not interrupted")

    assert run_main("x.py", terminated) == 130
    assert capsys.readouterr().err == "x.py: interrupted; nothing written\n"
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL  # given back

    def ffmpeg_died_of_the_same_ctrl_c(argv):
        try:
            os.kill(os.getpid(), signal.SIGINT)
        except KeyboardInterrupt:
            raise RuntimeError("Error writing to ffmpeg") from None

    assert run_main("x.py", ffmpeg_died_of_the_same_ctrl_c) == 130
    assert capsys.readouterr().err == "x.py: interrupted; nothing written\n"

    def reader_went_away(argv):
        raise BrokenPipeError(32, "Broken pipe")

    saved = os.dup(1)
    try:
        assert run_main("x.py", reader_went_away) == 141
    finally:
        os.dup2(saved, 1)
        os.close(saved)
    assert capsys.readouterr().err == ""


def test_param_overrides_refuse_a_robot_the_engines_cannot_represent():
    for item, words in (
        ("g=1e5", "--param g = 100000.0 is out of range"),
        ("M=1e-9", "--param M"),
        ("m=1e308", "--param m"),
        ("c=100", "--param nu"),
    ):
        with pytest.raises(ValueError, match=re.escape(words)):
            param_overrides([item])


def test_name_value_flags_take_one_or_more_items_a_use_and_repeat():
    from pd_mujoco.cli.parsing import add_name_values

    ap = OneLineParser(prog="x.py")
    add_name_values(ap, "--at")
    one = ap.parse_args(["--at", "h=1", "nu=0.1", "--at", "mu=2"]).at
    assert name_values("--at", one) == {"h": 1.0, "nu": 0.1, "mu": 2.0}
    assert ap.parse_args([]).at == []


def test_a_command_ends_through_run_main_when_called_as_the_installed_command_does(capsys):
    from pd_mujoco.cli.exits import command

    @command("x.py")
    def main(argv=None) -> int:
        raise ValueError(f"bad {argv}")

    assert main(["--n", "1"]) == 2
    assert capsys.readouterr().err == "x.py: error: bad ['--n', '1']\n"
    with pytest.raises(ValueError):
        main.__wrapped__([])


_GC_CTRL_C = """
import gc, signal, sys, time
from pd_mujoco.cli.exits import run_main

def main(argv):
    pressed = []

    def callback(phase, info):  # like Dask's GC diagnosis: the Ctrl-C lands in a gc callback
        # once: under load the resend can end main() before the callback is removed, and a
        # Ctrl-C raised by the collection at exit (SIGINT's default action again) kills it (-2)
        if phase == "start" and not pressed:
            pressed.append(True)
            signal.raise_signal(signal.SIGINT)  # its handler runs here, before raise_signal returns
    gc.callbacks.append(callback)
    try:
        gc.collect()
    finally:
        gc.callbacks.remove(callback)
    end = time.monotonic() + 60
    while time.monotonic() < end:  # the resend lands here (however loaded the machine)
        time.sleep(0.01)
    print("not interrupted")
    return 0

sys.exit(run_main("x.py", main, []))
"""


@pytest.mark.slow
def test_a_ctrl_c_swallowed_by_a_gc_callback_still_ends_the_run_in_one_line():
    done = subprocess.run([sys.executable, "-c", _GC_CTRL_C], capture_output=True, text=True, timeout=60)
    assert done.returncode == 130 and done.stdout == ""
    assert done.stderr.splitlines() == ["x.py: interrupted; nothing written"]
