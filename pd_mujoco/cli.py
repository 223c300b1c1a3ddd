"""What the command-line scripts share: an argument parser whose errors are one line."""

from __future__ import annotations

import argparse

__all__ = ["OneLineParser"]


class OneLineParser(argparse.ArgumentParser):
    """`argparse.ArgumentParser` that reports a bad flag as one line on stderr, exit status 2
    (argparse's default prints the whole usage first)."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")
