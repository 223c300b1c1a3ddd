"""What the command-line scripts share: an argument parser whose errors are one line, and
result folders that appear whole or not at all."""

from __future__ import annotations

import argparse
import contextlib
import os
import shutil
import tempfile
from pathlib import Path

__all__ = ["OneLineParser", "staged_folder"]


class OneLineParser(argparse.ArgumentParser):
    """`argparse.ArgumentParser` that reports a bad flag as one line on stderr, exit status 2
    (argparse's default prints the whole usage first)."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


@contextlib.contextmanager
def staged_folder(out):
    """Write a result folder whole or not at all.

    Yields a new hidden folder beside `out` to write into. When the block ends normally the
    folder takes the permissions of a plain `mkdir` and replaces `out` (callers refuse an
    existing `out` unless asked to replace it, before they get here); when it raises, the
    folder is removed and `out` is left as it was.
    """
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.tmp-", dir=out.parent))
    try:
        yield tmp
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o777 & ~umask)  # mkdtemp makes it private (0700)
        if out.exists():
            shutil.rmtree(out)
        os.replace(tmp, out)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
