"""One atomic write for every file the package writes (CSV, JSON, PNG, mp4).

    atomic_write(path, text)                               # str: UTF-8 text
    atomic_write(path, data)                               # bytes
    atomic_write(path, lambda tmp: fig.savefig(tmp))       # a writer that takes a path
    with atomic_path(path) as tmp: ...                     # the same, as a block

and the readers: `read_input` (a profile, a gait, a summary: a regular file with a size cap)
and `read_table` (a CSV of numbers with a header line, e.g. a trajectory), whose refusals are
one `ValueError` naming the file, the row and the column.

The content goes to a temporary file in the same folder as `path` (a hidden name that keeps
`path`'s suffix, so writers that choose the format by the suffix, matplotlib or ffmpeg, see
the right one), which `os.replace` then renames onto `path`: a reader sees the old file or
the whole new one, never part of one. When writing fails (or is interrupted) the temporary
file is removed and `path` is left as it was. The file gets the permissions of a plain
`open(path, "w")` (the umask's).
"""

from __future__ import annotations

import io
import itertools
import os
import stat
import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np

__all__ = ["atomic_write", "atomic_path", "temporary_name", "read_input", "read_table", "INPUT_BYTES", "TABLE_BYTES"]

#: The largest input file (a profile, a gait, a summary) the package reads [bytes].
INPUT_BYTES = 64 * 2**20
#: The largest CSV table (a trajectory) the package reads [bytes]: 10,000 cycles of a run.
TABLE_BYTES = 4 * 2**30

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


def read_table(path: str | Path, what: str, limit_bytes: int = TABLE_BYTES) -> tuple[list[str], np.ndarray]:
    """The header and the numbers of a CSV file `path` (comma-separated, one header line,
    then rows of numbers; blank lines skipped), read as `read_input` reads.

    what: how messages name it, e.g. "'run/trajectory_pdc.csv'".

    Returns:
        (column names (n,), table (rows, n) float).

    Raises:
        ValueError: one line naming `what` (never numpy's own text or warnings): as
            `read_input`, no header, no data rows, a row with another number of fields than
            the header (its line number), or a field that is not a number (its line and column).
    """
    lines = read_input(path, what, limit_bytes).splitlines()
    header = lines[0].strip().split(",") if lines and lines[0].strip() else []
    if not header:
        raise ValueError(f"{what}: no header line (an empty or damaged table)")
    rows = [(i + 2, line) for i, line in enumerate(lines[1:]) if line.strip()]
    if not rows:
        raise ValueError(f"{what}: a header and no rows of numbers (an empty or truncated table)")
    for number, line in rows:
        if line.count(",") != len(header) - 1:
            raise ValueError(
                f"{what}: line {number} has {line.count(',') + 1} fields, the header {len(header)} "
                "(a truncated or damaged table)"
            )
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            table = np.loadtxt(io.StringIO("\n".join(line for _, line in rows)), delimiter=",", ndmin=2)
    except ValueError:
        for number, line in rows:  # numpy's message names neither the file nor the column
            for name, field in zip(header, line.split(",")):
                try:
                    float(field)
                except ValueError:
                    raise ValueError(
                        f"{what}: line {number}, column {name!r}: {field.strip()!r} is not a number"
                    ) from None
        raise ValueError(f"{what}: not a table of numbers") from None
    return header, table
