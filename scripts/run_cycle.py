"""Main job: the closed-loop Eq. 8 locomotion of the viscoelastic robot and the PDC (Section V).

The command lives in `pd_mujoco.cli.run_cycle`; this file runs it from a checkout."""

import sys

from pd_mujoco.cli.run_cycle import main

if __name__ == "__main__":
    sys.exit(main())
