"""Cross-validate MuJoCo against the exact Coulomb reference ODE on a fixed scenario set.

The command lives in `pd_mujoco.cli.crossval`; this file runs it from a checkout."""

import sys

from pd_mujoco.cli.crossval import main

if __name__ == "__main__":
    sys.exit(main())
