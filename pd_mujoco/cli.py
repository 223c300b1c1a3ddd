"""What the command-line scripts share, so that every script fails the same way.

- `OneLineParser`: argparse whose errors are one line on stderr, exit status 2.
- `run_main(prog, main)`: a script's entry point. A `ValueError` (the package's "bad
  input" error, also raised at run time, e.g. by a run that diverges) becomes one line
  `prog: error: ...` and exit status 2; an `OSError` (disk full, ...) one line and exit
  status 1; Ctrl-C or SIGTERM one line `prog: interrupted; ...` saying what was kept, exit
  status 130 (also when the interrupt surfaces as another error first, e.g. ffmpeg, which
  the terminal's Ctrl-C reached too, closing its pipe); a reader that closed stdout
  (`| head -1`) nothing, exit status 141. No traceback in any of these.
- `claim_folder(out, force=...)`: takes a result folder at the start of a run. It refuses
  (ValueError, one line) a regular file, a symbolic link, `/`, the home folder, the
  current folder or one above it, a parent that cannot be created or written, an existing
  folder without `force`, an existing folder that is not a result folder (no `MARKER`
  file: `staged_folder` writes one into every result folder) even with `force`, and a
  folder another run is writing now (a lock `.<name>.lock` beside it, held with `flock`
  while the run lasts, so two runs started at once with the same folder cannot both
  write it). What a run killed outright left beside the folder is tidied up by the next
  claim (`_recover`). `claim_file` is the same for one output file (a video, a plot).
- `staged_folder(claim)`: writes the folder whole or not at all.
- `note_written(path)`, `warn(prog, message)`: what the interrupt line reports as kept, and
  one-line warnings; `progress_bar`: tqdm on stderr, as lines when that is a file.
- `json_text(obj)`: strict JSON (a non-finite number is null), for every JSON we write.
- `name_values(flag, items)`: the one parser of repeated `NAME=VALUE` flags; on it
  `param_overrides` (`--param`: `Params.paper()` changed, within `checks.RANGES`) and
  `contact_settings` (`--contact`: overrides of the MuJoCo contact settings).

A script's shape:

    def main(argv=None) -> int:
        args = parser.parse_args(argv)
        out = claim_folder(args.out, force=args.force)     # before the long run
        ...                                                  # the run
        with staged_folder(out) as tmp:
            ...                                              # write into tmp
        return 0

    if __name__ == "__main__":
        sys.exit(run_main("script.py", main))
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import errno
import fcntl
import json
import math
import os
import shutil
import signal
import sys
import tempfile
import threading
from pathlib import Path

from . import checks
from .model import CONTACT_PRESETS, ContactSettings
from .params import Params

__all__ = ["OneLineParser", "CONTACT_FIELDS", "MARKER", "name_values", "param_overrides", "contact_settings",
           "claim_folder", "claim_file", "is_result_folder", "write_marker", "put_in_place", "FolderClaim",
           "staged_folder", "run_main", "note_written", "warn", "progress_bar", "json_text", "EXIT_USAGE", "EXIT_INTERRUPTED", "EXIT_PIPE"]

#: Exit status of a refused input (argparse's), of a run ended by Ctrl-C (128 + SIGINT) or
#: SIGTERM, and of a run whose reader closed the pipe (128 + SIGPIPE, as the shell reports it).
EXIT_USAGE, EXIT_INTERRUPTED, EXIT_PIPE = 2, 130, 141

#: The file in every result folder and atlas store this package writes; `--force` replaces
#: only a folder that holds it (or an empty one).
MARKER = ".pd_mujoco-result"

#: The `ContactSettings` fields `--contact` may set (and `preset`, which picks the base settings).
CONTACT_FIELDS = tuple(f.name for f in dataclasses.fields(ContactSettings))

#: Outputs finished in this process (what an interrupted run reports as kept), in order.
_written: list[str] = []
#: Folder claims not yet released (released by `run_main` whatever happens).
_claims: list["FolderClaim"] = []


class OneLineParser(argparse.ArgumentParser):
    """`argparse.ArgumentParser` that reports a bad flag as one line on stderr, exit status 2
    (argparse's default prints the whole usage first)."""

    def error(self, message):
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")


def name_values(flag: str, items, *, names=None, kind=float) -> dict:
    """The repeated `flag NAME=VALUE` items as {NAME: VALUE}, VALUE converted, later items winning.

    Args:
        flag: the flag, for the messages (e.g. "--param").
        items: the strings given to it.
        names: the NAMEs allowed (None: any, left for the caller to check).
        kind: the VALUE's type (float, int, str, ...), or a mapping from NAME to type.

    Raises:
        ValueError: `flag 'item': expected NAME=VALUE[ with NAME one of ...]`, or
            `flag 'item': 'value' is not a number` (an int, ...).
    """
    out = {}
    for item in items:
        name, sep, value = item.partition("=")
        name = name.strip()
        if not sep or (names is not None and name not in names):
            allowed = "" if names is None else f" with NAME one of {', '.join(names)}"
            raise ValueError(f"{flag} {item!r}: expected NAME=VALUE{allowed}")
        convert = kind[name] if isinstance(kind, dict) else kind
        try:
            out[name] = convert(value)
        except ValueError:
            what = "number" if convert is float else convert.__name__
            raise ValueError(f"{flag} {item!r}: {value!r} is not a {what}") from None
    return out


def param_overrides(items) -> Params:
    """`Params.paper()` with `--param` NAME=VALUE changes (dimensional or Eq. 6 names, see
    `Params.replace`), each field and Eq. 6 group within `checks.RANGES` (a robot the engines
    cannot represent is refused with the reason before any model is built)."""
    params = Params.paper().replace(**name_values("--param", items))
    checks.check_params(params)
    return params


def contact_settings(items) -> ContactSettings:
    """`ContactSettings()` with `--contact` NAME=VALUE overrides applied (types from the defaults).

    `preset=NAME` (one of `CONTACT_PRESETS`) starts from that preset instead of the default,
    wherever it appears; the other items override its fields. A tuple field takes comma-
    separated numbers, e.g. `solimp=0.9,0.95,0.001,0.5,2`; a flag true or false.

    Raises:
        ValueError: an unknown NAME or preset, a VALUE of the wrong type, or settings MuJoCo refuses.
    """
    changes = {}
    base = ContactSettings()
    for item in items:
        name, sep, value = item.partition("=")
        if sep and name == "preset":
            if value not in CONTACT_PRESETS:
                raise ValueError(f"--contact {item!r}: unknown preset {value!r}; known: {', '.join(CONTACT_PRESETS)}")
            base = ContactSettings.preset(value)
            continue
        if not sep or name not in CONTACT_FIELDS:
            raise ValueError(f"--contact {item!r}: expected NAME=VALUE with NAME one of preset, {', '.join(CONTACT_FIELDS)}")
        kind = type(getattr(base, name))
        try:
            if kind is tuple:
                changes[name] = tuple(float(v) for v in value.split(","))
            elif kind is bool:
                changes[name] = {"true": True, "false": False}[value.lower()]
            else:
                changes[name] = kind(value)
        except (ValueError, KeyError):
            what = {tuple: "comma-separated list of numbers", bool: "true or false"}.get(kind, kind.__name__)
            raise ValueError(f"--contact {item!r}: {value!r} is not a {what}") from None
        numbers = changes[name] if kind is tuple else (changes[name],) if kind is float else ()
        if not all(math.isfinite(v) for v in numbers):
            raise ValueError(f"--contact {item!r}: {value!r} holds a number that is not finite")
    return dataclasses.replace(base, **changes)


def json_text(obj, indent: int | None = 1) -> str:
    """`obj` as strict JSON (no NaN or Infinity, which JSON does not have): a non-finite
    number becomes null; numpy scalars and arrays become numbers and lists."""
    return json.dumps(_strict(obj), indent=indent, allow_nan=False)


def _strict(obj):
    if isinstance(obj, dict):
        return {k: _strict(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_strict(v) for v in obj]
    if hasattr(obj, "tolist") and not isinstance(obj, (str, bytes)):  # numpy arrays and scalars
        return _strict(obj.tolist())
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


# --- one-line endings ----------------------------------------------------------------------

def _one_line(text) -> str:
    return " ".join(str(text).split())


def warn(prog: str, message: str) -> None:
    """Print `prog: warning: message` as one line on stderr."""
    print(f"{prog}: warning: {_one_line(message)}", file=sys.stderr, flush=True)


class _LogLines:
    """A stream for tqdm that turns its carriage-return redraws into separate lines (for a
    log file, where the redraws would make one endless line)."""

    def __init__(self, stream):
        self.stream = stream

    def write(self, text: str) -> None:
        for piece in text.split("\r"):
            if piece.strip():
                self.stream.write(piece.rstrip() + "\n")

    def flush(self) -> None:
        self.stream.flush()


def progress_bar(**kw):
    """A tqdm progress bar (keywords: tqdm's) on stderr. On a terminal it redraws in place;
    into a file or a pipe it writes one line at most every 30 s, and the last state."""
    from tqdm import tqdm

    if sys.stderr.isatty():
        return tqdm(file=sys.stderr, **kw)
    return tqdm(file=_LogLines(sys.stderr), **{"mininterval": 30.0, **kw})


def note_written(path) -> None:
    """Record that `path` is finished, for the interrupt line (`staged_folder` does this itself)."""
    _written.append(str(path))


def _interrupted_line(prog: str) -> str:
    if not _written:
        return f"{prog}: interrupted; nothing written"
    return f"{prog}: interrupted; kept {', '.join(_written)} (complete); nothing else written"


def run_main(prog: str, main, argv=None) -> int:
    """Run a script's `main(argv) -> int` and return its exit status (see the module docstring).

    Whatever happens, claimed folders are released and half-written ones removed first.
    SIGTERM is taken like Ctrl-C. An error raised after an interrupt arrived (e.g. ffmpeg,
    which got the same Ctrl-C from the terminal, closed its pipe) counts as the interrupt.
    A reader that closed stdout early (`... | head -1`) ends the run quietly.
    """
    del _written[:]
    _interrupts[:] = []
    restore = _catch_interrupts()
    try:
        try:
            status = main(argv)
        finally:
            with _no_interrupt():
                _release_all()
        if _interrupts and status != EXIT_INTERRUPTED:  # swallowed (raised in a finalizer: "Exception ignored")
            return _interrupted(prog)
        return status
    except KeyboardInterrupt:
        return _interrupted(prog)
    except BrokenPipeError:
        with contextlib.suppress(OSError):  # no second error when Python flushes stdout at exit
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_PIPE
    except (ValueError, OSError, RuntimeError) as err:
        if _interrupts:
            return _interrupted(prog)
        if isinstance(err, RuntimeError):
            raise
        print(f"{prog}: error: {_one_line(err)}", file=sys.stderr, flush=True)
        return EXIT_USAGE if isinstance(err, ValueError) else 1
    finally:
        restore()
        _interrupts.clear()


#: Signals received by `run_main`'s handler during this run.
_interrupts: list[int] = []


def _catch_interrupts():
    """SIGINT and SIGTERM raise KeyboardInterrupt (and are noted); returns the undo. A SIGINT
    that was ignored when the process started (a background job) stays ignored."""
    if threading.current_thread() is not threading.main_thread():
        return lambda: None

    def handler(signum, frame):
        _interrupts.append(signum)
        raise KeyboardInterrupt

    previous = {}
    for sig in (signal.SIGINT, signal.SIGTERM):
        if signal.getsignal(sig) is not signal.SIG_IGN:
            previous[sig] = signal.signal(sig, handler)

    def restore():
        for sig, h in previous.items():
            signal.signal(sig, h)
    return restore


def _interrupted(prog: str) -> int:
    print(_interrupted_line(prog), file=sys.stderr, flush=True)
    return EXIT_INTERRUPTED


@contextlib.contextmanager
def _no_interrupt():
    """Let a cleanup finish: Ctrl-C is ignored inside (main thread only; elsewhere a no-op)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


# --- result folders --------------------------------------------------------------------------

@dataclasses.dataclass(eq=False)
class FolderClaim(os.PathLike):
    """A result folder this run has taken (see `claim_folder`); use it as a path.

    Attributes:
        path: the folder (absolute).
        shown: the folder as the user gave it (for messages).
        replace: whether it existed when claimed (with force): `staged_folder` replaces it.
    """

    path: Path
    shown: str
    replace: bool
    _lock_fd: int | None
    _lock_path: Path
    _made: list

    def __fspath__(self) -> str:
        return str(self.path)

    def __str__(self) -> str:
        return self.shown

    def release(self, written: bool = False) -> None:
        """Give the folder up: drop the lock, and unless `written`, remove the parent folders
        the claim created (if still empty). Calling it again does nothing."""
        if self._lock_fd is None:
            return
        with contextlib.suppress(OSError):
            self._lock_path.unlink()
        os.close(self._lock_fd)
        self._lock_fd = None
        if not written:
            for folder in reversed(self._made):
                with contextlib.suppress(OSError):
                    folder.rmdir()
        if self in _claims:
            _claims.remove(self)


def _release_all() -> None:
    for claim in list(_claims):
        claim.release()


def _lock(lock_path: Path, flag: str, shown: str) -> int:
    """An exclusive `flock` on lock_path (created), or ValueError if another process holds it."""
    while True:
        try:
            fd = os.open(lock_path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as err:
            raise ValueError(f"{flag} {shown!r}: cannot write in folder {str(lock_path.parent)!r}: "
                             f"{err.strerror}") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            owner = os.read(fd, 32).decode(errors="replace").strip() or "?"
            os.close(fd)
            raise ValueError(f"{flag} {shown!r} exists or is being written: another run (pid {owner}) is "
                             f"writing it now; wait for it or choose another {flag}") from None
        try:
            same = os.stat(lock_path).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            same = False
        if same:  # else its holder removed it between our open and our lock: try again
            os.ftruncate(fd, 0)
            os.write(fd, f"{os.getpid()}\n".encode())
            return fd
        os.close(fd)


def is_result_folder(path) -> bool:
    """Whether `path` is a folder this package wrote (it holds the `MARKER` file)."""
    path = Path(path)
    return path.is_dir() and not path.is_symlink() and (path / MARKER).is_file()


def _refuse_precious(path: Path, flag: str, shown: str) -> None:
    """Refuse, as a result folder, `/`, the home folder, the current folder or one above it."""
    real, cwd = path.resolve(), Path.cwd().resolve()
    what = {Path(real.anchor): "the root folder", Path.home().resolve(): "the home folder",
            cwd: "the current folder"}.get(real)
    if what is None and real in cwd.parents:
        what = "a folder above the current one"
    if what is not None:
        raise ValueError(f"{flag} {shown!r} is {what}; a run writes a new folder of its own: "
                         f"choose another {flag}")


def claim_folder(out, *, force: bool = False, flag: str = "--out", resume: bool = False) -> FolderClaim:
    """Take the result folder `out` for this run, before the run starts.

    Refuses, with one `ValueError` naming `flag` and the path: a regular file or a symbolic
    link at `out` (with or without force); `/`, the home folder, the current folder or a
    folder above it; a parent that is not a folder, cannot be created or cannot be
    written; an existing `out` without `force` (or `resume`); with `force`, an existing
    folder that is neither empty nor a result folder (`is_result_folder`); an `out`
    another run is writing now. Missing parent folders are created (and removed again if
    nothing gets written). The claim is held until `staged_folder` finishes with it, its
    `release`, or the end of `run_main`.

    resume: an existing folder is to be continued in place (the atlas store of a resumed
    run): it is claimed (locked) as it is, and `replace` is False.
    """
    shown = str(out)
    path = Path(os.path.abspath(out))
    if path.is_symlink():
        raise ValueError(f"{flag} {shown!r} is a symbolic link (to {os.readlink(path)!r}); "
                         "give the folder itself")
    if path.exists() and not path.is_dir():
        raise ValueError(f"{flag} {shown!r} is a file, not a folder; choose another {flag}")
    _refuse_precious(path, flag, shown)
    missing = []
    parent = path.parent
    while not parent.exists():
        if parent.is_symlink():
            raise ValueError(f"{flag} {shown!r}: {str(parent)!r} is a broken symbolic link")
        missing.append(parent)
        parent = parent.parent
    if not parent.is_dir():
        raise ValueError(f"{flag} {shown!r}: {str(parent)!r} is a file, not a folder")
    made = []
    try:
        for folder in reversed(missing):
            try:
                folder.mkdir()
            except OSError as err:
                raise ValueError(f"{flag} {shown!r}: cannot create folder {str(folder)!r}: {err.strerror}") from None
            made.append(folder)
        lock_path = path.parent / f".{path.name}.lock"
        fd = _lock(lock_path, flag, shown)
    except BaseException:
        for folder in reversed(made):
            with contextlib.suppress(OSError):
                folder.rmdir()
        raise
    _recover(path)
    claim = FolderClaim(path, shown, path.is_dir() and not resume, fd, lock_path, made)
    _claims.append(claim)
    if claim.replace:
        ours = is_result_folder(path)
        if not (ours or not any(path.iterdir())):
            claim.release()
            raise ValueError(f"{flag} {shown!r} exists and is not a pd_mujoco result folder (it has no {MARKER} "
                             f"file); it is never replaced: choose another {flag}")
        if not force:
            claim.release()
            raise ValueError(f"{flag} {shown!r} exists; pass --force to replace it")
    return claim


def claim_file(out, *, force: bool = False, flag: str = "--out", suffix: str | None = None) -> FolderClaim:
    """Take the output file `out` (a video, a plot) for this run, before the run starts.

    The file's counterpart of `claim_folder`: refuses, with one `ValueError` naming `flag`
    and the path, a name not ending in `suffix`, a symbolic link (dangling or not), a
    folder, a parent folder that does not exist or cannot be written, an existing file
    without `force`, and a file another run is writing now (the same `.<name>.lock`).
    The caller writes the file under a temporary name and renames it (`replace` says
    whether a file was there when claimed).
    """
    shown = str(out)
    path = Path(os.path.abspath(out))
    if suffix is not None and path.suffix.lower() != suffix:
        raise ValueError(f"{flag} {shown!r}: expected a {suffix} file")
    if path.is_symlink():
        raise ValueError(f"{flag} {shown!r} is a symbolic link (to {os.readlink(path)!r}); give the file itself")
    if path.is_dir():
        raise ValueError(f"{flag} {shown!r} is a folder, not a file; choose another {flag}")
    if not path.parent.is_dir():
        raise ValueError(f"{flag} {shown!r}: folder {str(path.parent)!r} does not exist")
    lock_path = path.parent / f".{path.name}.lock"
    claim = FolderClaim(path, shown, path.exists(), _lock(lock_path, flag, shown), lock_path, [])
    _claims.append(claim)
    if claim.replace and not force:
        claim.release()
        raise ValueError(f"{flag} {shown!r} exists; pass --force to replace it")
    return claim


def _recover(path: Path) -> None:
    """Tidy what a run killed outright (no cleanup) left beside `path`; call with the lock held.

    Its staging folders `.<name>.tmp-*` are removed; an old folder `.<name>.old-*` set aside
    for a replacement that never happened goes back to `path` if `path` is missing."""
    for entry in path.parent.iterdir():
        if entry.name.startswith(f".{path.name}.old-") and entry.is_dir():
            if path.exists() or path.is_symlink():
                shutil.rmtree(entry, ignore_errors=True)
            else:
                os.replace(entry, path)
        elif entry.name.startswith(f".{path.name}.tmp-") and entry.is_dir():
            shutil.rmtree(entry, ignore_errors=True)


@contextlib.contextmanager
def staged_folder(out):
    """Write a result folder whole or not at all.

    `out` is a `FolderClaim` (see `claim_folder`), or a path, which is then claimed here
    with force (the caller has refused an existing folder already). Yields a new hidden
    folder beside it to write into. When the block ends normally the folder takes the
    permissions of a plain `mkdir` and becomes `out`, replacing the old folder only if the
    claim said so (the old one is renamed aside first and removed last, so no moment has
    neither); when the block raises (or is interrupted), the new folder is removed and
    `out` is left as it was. Either way the claim is released.

    Raises:
        ValueError: `out` appeared during the run although it did not exist when claimed
            (something that does not take the lock wrote it); the new folder is removed.
    """
    claim = out if isinstance(out, FolderClaim) else claim_folder(out, force=True)
    path = claim.path
    written = False
    try:
        try:
            tmp = Path(tempfile.mkdtemp(prefix=f".{path.name}.tmp-", dir=path.parent))
        except OSError as err:
            raise ValueError(f"{claim.shown!r}: cannot write in folder {str(path.parent)!r}: {err.strerror}") from None
        try:
            yield tmp
            if _interrupts:  # an interrupt that was swallowed on the way: publish nothing
                raise KeyboardInterrupt
            with _no_interrupt():
                umask = os.umask(0)
                os.umask(umask)
                os.chmod(tmp, 0o777 & ~umask)  # mkdtemp makes it private (0700)
                write_marker(tmp)
                put_in_place(tmp, claim)
                written = True
        finally:
            with _no_interrupt():
                if tmp.exists():
                    shutil.rmtree(tmp, ignore_errors=True)
    finally:
        claim.release(written=written)
    note_written(claim.shown)


def write_marker(folder) -> None:
    """Mark `folder` as a result folder of this package (see `MARKER`)."""
    (Path(folder) / MARKER).write_text("pd_mujoco result folder: --force may replace it\n")


def put_in_place(tmp: Path, claim: FolderClaim) -> None:
    """Rename the finished folder `tmp` to the claimed path, replacing the old folder if the
    claim says so (renamed aside first, removed last: no moment has neither)."""
    path = claim.path
    old = None
    if claim.replace and path.is_dir() and not path.is_symlink():
        old = Path(tempfile.mkdtemp(prefix=f".{path.name}.old-", dir=path.parent))
        os.replace(path, old)  # onto the empty placeholder
    try:
        os.rename(tmp, path)  # fails if something else put a non-empty folder or a file there
    except OSError as err:
        if old is not None:
            os.replace(old, path)
        if err.errno in (errno.ENOTEMPTY, errno.EEXIST, errno.ENOTDIR, errno.EISDIR):
            raise ValueError(f"{claim.shown!r} appeared while this run was writing it (another program?); "
                             "left it as it is, this run's results were not kept") from None
        raise
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
