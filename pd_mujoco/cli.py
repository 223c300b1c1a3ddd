"""What the command-line scripts share: an argument parser whose errors are one line,
`--contact NAME=VALUE` overrides of the MuJoCo contact settings, and result folders that
appear whole or not at all."""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import os
import shutil
import tempfile
from pathlib import Path

from .model import ContactSettings

__all__ = ["OneLineParser", "CONTACT_FIELDS", "contact_settings", "staged_folder"]

#: The `ContactSettings` fields `--contact` may set.
CONTACT_FIELDS = tuple(f.name for f in dataclasses.fields(ContactSettings))


class OneLineParser(argparse.ArgumentParser):
    """`argparse.ArgumentParser` that reports a bad flag as one line on stderr, exit status 2
    (argparse's default prints the whole usage first)."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


def contact_settings(items) -> ContactSettings:
    """`ContactSettings()` with `--contact` NAME=VALUE overrides applied (types from the defaults).

    Raises:
        ValueError: an unknown NAME, a VALUE of the wrong type, or settings MuJoCo refuses.
    """
    changes = {}
    defaults = ContactSettings()
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or name not in CONTACT_FIELDS:
            raise ValueError(f"--contact {item!r}: expected NAME=VALUE with NAME one of {', '.join(CONTACT_FIELDS)}")
        kind = type(getattr(defaults, name))
        try:
            changes[name] = kind(value)
        except ValueError:
            raise ValueError(f"--contact {item!r}: {value!r} is not a {kind.__name__}") from None
    return dataclasses.replace(defaults, **changes)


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
