"""Results pages (markdown) generated from saved runs, one page per kind of run.

The command lives in `pd_mujoco.cli.report`; this file runs it from a checkout."""

import sys

from pd_mujoco.cli.report import main

if __name__ == "__main__":
    sys.exit(main())
