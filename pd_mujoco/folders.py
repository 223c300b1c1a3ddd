"""Result folders and files: claimed (locked, marked as ours) before a run, staged and put in
place whole, without a Ctrl-C in between; `--force` reaches only our own result folders."""

from __future__ import annotations

import contextlib
import dataclasses
import errno
import fcntl
import os
import shutil
import signal
import tempfile
import threading
from collections.abc import Iterator
from pathlib import Path

from .io import atomic_write

__all__ = [
    "MARKER",
    "claim_folder",
    "claim_file",
    "is_result_folder",
    "write_marker",
    "put_in_place",
    "FolderClaim",
    "staged_folder",
    "note_written",
    "package_entries",
    "carry_user_entries",
]


#: The file in every result folder and atlas store this package writes; `--force` replaces
#: only a folder that holds it (or an empty one).
MARKER = ".pd_mujoco-result"


#: Outputs finished in this process (what an interrupted run reports as kept), in order.
_written: list[str] = []


#: Folder claims not yet released (released by `run_main` whatever happens).
_claims: list[FolderClaim] = []


def note_written(path: str | Path) -> None:
    """Record that `path` is finished, for the interrupt line (`staged_folder` does this itself)."""
    _written.append(str(path))


#: Signals received by `run_main`'s handler during this run.
_interrupts: list[int] = []


@contextlib.contextmanager
def _no_interrupt():
    """Let a cleanup or a swap finish: Ctrl-C and SIGTERM are ignored inside (main thread
    only; elsewhere a no-op)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous: dict = {}
    try:
        for sig in (signal.SIGINT, signal.SIGTERM):
            previous[sig] = signal.signal(sig, signal.SIG_IGN)  # given back below, whatever happens
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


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
    _staging: list = dataclasses.field(default_factory=list)

    def __fspath__(self) -> str:
        return str(self.path)

    def __str__(self) -> str:
        return self.shown

    def staging(self) -> Path:
        """A new hidden folder `.<name>.tmp-*` beside the claimed path to build the result in;
        removed (if still there) when the claim is released, whatever happened."""
        try:
            tmp = Path(tempfile.mkdtemp(prefix=f".{self.path.name}.tmp-", dir=self.path.parent))
        except OSError as err:
            where = str(self.path.parent)
            raise ValueError(f"{self.shown!r}: cannot write in folder {where!r}: {err.strerror}") from None
        self._staging.append(tmp)
        return tmp

    def release(self, written: bool = False) -> None:
        """Give the folder up: remove its staging folders, drop the lock, and unless
        `written`, remove the parent folders the claim created (if still empty). Calling it
        again does nothing."""
        if self._lock_fd is None:
            return
        for tmp in self._staging:
            shutil.rmtree(tmp, ignore_errors=True)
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
            raise ValueError(
                f"{flag} {shown!r}: cannot write in folder {str(lock_path.parent)!r}: {err.strerror}"
            ) from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            owner = os.read(fd, 32).decode(errors="replace").strip() or "?"
            os.close(fd)
            raise ValueError(
                f"{flag} {shown!r} exists or is being written: another run (pid {owner}) is "
                f"writing it now; wait for it or choose another {flag}"
            ) from None
        try:
            same = os.stat(lock_path).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            same = False
        if same:  # else its holder removed it between our open and our lock: try again
            os.ftruncate(fd, 0)
            os.write(fd, f"{os.getpid()}\n".encode())
            return fd
        os.close(fd)


def is_result_folder(path: str | Path) -> bool:
    """Whether `path` is a folder this package wrote (it holds the `MARKER` file)."""
    path = Path(path)
    return path.is_dir() and not path.is_symlink() and (path / MARKER).is_file()


def _refuse_precious(path: Path, flag: str, shown: str) -> None:
    """Refuse, as a result folder, `/`, the home folder, the current folder or one above it."""
    real, cwd = path.resolve(), Path.cwd().resolve()
    what = {
        Path(real.anchor): "the root folder",
        Path.home().resolve(): "the home folder",
        cwd: "the current folder",
    }.get(real)
    if what is None and real in cwd.parents:
        what = "a folder above the current one"
    if what is not None:
        raise ValueError(f"{flag} {shown!r} is {what}; a run writes a new folder of its own: choose another {flag}")


#: Bytes the hidden names beside a result (`.<name>.tmp-XXXXXXXX`, `.<name>.lock`, an atomic
#: write's `.<stem>.<pid>-<n>.tmp<suffix>`) add to its name.
_HIDDEN_NAME_BYTES = 32


def _check_name(path: Path, flag: str, shown: str) -> None:
    """Refuse an empty name, and a name too long for the folder's file system once the
    hidden names beside it are made from it (the file system's NAME_MAX)."""
    if not shown.strip():
        raise ValueError(f"{flag} {shown!r}: an empty name; give a path")
    where = path.parent
    while not where.exists():
        where = where.parent
    try:
        most = os.pathconf(where, "PC_NAME_MAX")
    except (OSError, ValueError):
        most = 255
    longest = max(len(part.encode()) for part in path.parts)
    if longest + _HIDDEN_NAME_BYTES > most:
        raise ValueError(
            f"{flag}: a name of {longest} bytes is too long (at most {most - _HIDDEN_NAME_BYTES} here: the "
            f"file system's {most} less room for the hidden names a run makes beside it); choose a shorter {flag}"
        )


def claim_folder(
    out: str | os.PathLike, *, force: bool = False, flag: str = "--out", resume: bool = False
) -> FolderClaim:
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
    _check_name(path, flag, shown)
    if path.is_symlink():
        raise ValueError(f"{flag} {shown!r} is a symbolic link (to {os.readlink(path)!r}); give the folder itself")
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
            raise ValueError(
                f"{flag} {shown!r} exists and is not a pd_mujoco result folder (it has no {MARKER} "
                f"file); it is never replaced: choose another {flag}"
            )
        if not force:
            claim.release()
            raise ValueError(f"{flag} {shown!r} exists; pass --force to replace it")
    return claim


def claim_file(
    out: str | os.PathLike, *, force: bool = False, flag: str = "--out", suffix: str | None = None
) -> FolderClaim:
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
    _check_name(path, flag, shown)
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
    for a replacement goes back to `path` if `path` is missing (the replacement never
    happened), else the entries the user added to it are carried into `path` (see
    `carry_user_entries`) and it is removed."""
    for entry in path.parent.iterdir():
        if entry.name.startswith(f".{path.name}.old-") and entry.is_dir():
            if path.is_dir() and not path.is_symlink():
                carry_user_entries(entry, path)
                shutil.rmtree(entry, ignore_errors=True)
            elif not (path.exists() or path.is_symlink()):
                os.replace(entry, path)
        elif entry.name.startswith(f".{path.name}.tmp-") and entry.is_dir():
            shutil.rmtree(entry, ignore_errors=True)


@contextlib.contextmanager
def staged_folder(out: FolderClaim | str | os.PathLike) -> Iterator[Path]:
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
    written = False
    try:
        tmp = claim.staging()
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


#: The marker's first line; the lines after it name the entries this package wrote.
_MARKER_HEAD = "pd_mujoco result folder: --force may replace it"
_MARKER_ENTRY = "wrote: "


def write_marker(folder: str | Path) -> None:
    """Mark `folder` as a result folder of this package (see `MARKER`), listing the entries
    it holds now as written by the package (what `--force` may remove)."""
    folder = Path(folder)
    names = sorted(e.name for e in folder.iterdir() if e.name != MARKER)
    atomic_write(folder / MARKER, "".join(f"{line}\n" for line in [_MARKER_HEAD, *(_MARKER_ENTRY + n for n in names)]))


def package_entries(folder: str | Path) -> set[str] | None:
    """The names of the entries of result folder `folder` that the package wrote (its
    marker's list), or None for a marker without a list (written before lists were kept:
    every entry counts as the package's)."""
    marker = Path(folder) / MARKER
    if not marker.is_file():  # an empty folder taken with --force
        return None
    lines = marker.read_text(errors="replace").splitlines()
    names = {line[len(_MARKER_ENTRY) :] for line in lines[1:] if line.startswith(_MARKER_ENTRY)}
    return names or None


def carry_user_entries(old: Path, new: Path) -> list[str]:
    """Move the entries of the old result folder `old` that the package did not write (a
    user's notes) into its replacement `new`, so that `--force` loses none of them; an
    entry whose name the new folder uses already is moved as `<name>.kept` (`.kept2`, ...).
    Returns the names as they are in `new`."""
    ours = package_entries(old)
    if ours is None:
        return []
    moved = []
    for entry in sorted(old.iterdir(), key=lambda e: e.name):
        if entry.name == MARKER or entry.name in ours:
            continue
        name, n = entry.name, 1
        while (new / name).exists() or (new / name).is_symlink():
            n += 1
            name = f"{entry.name}.kept" + ("" if n == 2 else str(n - 1))
        os.replace(entry, new / name)
        moved.append(name)
    return moved


def put_in_place(tmp: Path, claim: FolderClaim) -> None:
    """Rename the finished folder `tmp` to the claimed path, replacing the old folder if the
    claim says so (renamed aside first, removed last: no moment has neither; what the user
    had added to it is carried into the new one, `carry_user_entries`)."""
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
            raise ValueError(
                f"{claim.shown!r} appeared while this run was writing it (another program?); "
                "left it as it is, this run's results were not kept"
            ) from None
        raise
    if old is not None:
        carry_user_entries(old, path)
        shutil.rmtree(old, ignore_errors=True)
