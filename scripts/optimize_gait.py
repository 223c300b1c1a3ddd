"""Optimal gaits of three actuation designs under the same torque bound (SPEC "Gait design").

The command lives in `pd_mujoco.cli.optimize_gait`; this file runs it from a checkout."""

import sys

from pd_mujoco.cli.optimize_gait import main

if __name__ == "__main__":
    sys.exit(main())
