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
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

__all__ = ["atomic_write", "atomic_path", "temporary_name"]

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
