"""One atomic write for every file the package writes (CSV, JSON, PNG, mp4).

    atomic_write(path, text)                               # str: UTF-8 text
    atomic_write(path, data)                               # bytes
    atomic_write(path, lambda tmp: fig.savefig(tmp))       # a writer that takes a path
    with atomic_path(path) as tmp: ...                     # the same, as a block

The content goes to a temporary file in the same folder as `path` (a hidden name that keeps
`path`'s suffix, so writers that choose the format by the suffix, matplotlib or ffmpeg, see
the right one), which `os.replace` then renames onto `path`: a reader sees the old file or
the whole new one, never part of one. When writing fails (or is interrupted) the temporary
file is removed and `path` is left as it was. The file gets the permissions of a plain
`open(path, "w")` (the umask's).
"""

from __future__ import annotations

import itertools
import os
import stat
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

__all__ = ["atomic_write", "atomic_path", "temporary_name", "read_input", "INPUT_BYTES"]

#: The largest input file (a profile, a gait, a summary) the package reads [bytes].
INPUT_BYTES = 64 * 2**20

_serial = itertools.count()


def temporary_name(path: str | Path) -> Path:
    """The hidden temporary file beside `path` that `atomic_path` writes into."""
    path = Path(path)
    return path.with_name(f".{path.stem}.{os.getpid()}-{next(_serial)}.tmp{path.suffix}")


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside `path`; when the block ends normally, rename it onto `path`.

    The block must create the file at the yielded path. On an exception the temporary file
    is removed and the exception propagates.
    """
    path = Path(path)
    tmp = temporary_name(path)
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def atomic_write(path: str | Path, content: str | bytes | Callable[[Path], object]) -> Path:
    """Write `content` to `path` whole or not at all; return `path` (as a Path).

    content: str (written as UTF-8 text), bytes, or a callable that writes the file at the
    temporary path it is given (e.g. `lambda tmp: np.savetxt(tmp, table)`).
    """
    path = Path(path)
    with atomic_path(path) as tmp:
        if isinstance(content, str):
            tmp.write_text(content, encoding="utf-8")
        elif isinstance(content, (bytes, bytearray)):
            tmp.write_bytes(content)
        elif callable(content):
            content(tmp)
        else:
            raise TypeError(f"content must be str, bytes or a callable writer, got {type(content).__name__}")
    return path


def read_input(path: str | Path, what: str, limit_bytes: int = INPUT_BYTES) -> str:
    """The text of the input file `path` (UTF-8), read only if it is a regular file of at
    most `limit_bytes` (a device such as /dev/zero would be read until memory runs out, a
    named pipe would block until someone writes to it).

    what: how messages name it, e.g. "--profile 'x.json'".

    Raises:
        ValueError: one line naming `what`: missing, not a regular file, too big, unreadable
            or not UTF-8 text.
    """
    try:
        info = os.stat(path)
    except OSError as err:
        raise ValueError(f"{what}: {err.strerror}") from None
    if not stat.S_ISREG(info.st_mode):
        raise ValueError(f"{what} is not a regular file (a folder, a device or a pipe); give a file")
    try:
        with open(path, "rb") as f:
            data = f.read(limit_bytes + 1)
    except OSError as err:
        raise ValueError(f"{what}: {err.strerror}") from None
    if len(data) > limit_bytes:
        raise ValueError(f"{what} is larger than {limit_bytes // 2**20} MiB; not an input file of this package")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ValueError(f"{what} is not UTF-8 text ({e.reason} at byte {e.start})") from None
