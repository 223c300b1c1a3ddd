"""Orbit (bifurcation) diagram of the open-loop robot over one parameter, or an (h, omega) map.

The command lives in `pd_mujoco.cli.bifurcation`; this file runs it from a checkout."""

import sys

from pd_mujoco.cli.bifurcation import main

if __name__ == "__main__":
    sys.exit(main())
