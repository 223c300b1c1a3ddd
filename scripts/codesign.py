"""Which joint to build: the joint's stiffness and damping co-designed with the gait.

The command lives in `pd_mujoco.cli.codesign`; this file runs it from a checkout."""

import sys

from pd_mujoco.cli.codesign import main

if __name__ == "__main__":
    sys.exit(main())
