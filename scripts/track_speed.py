"""Speed on command: open loop against the cycle-to-cycle controller on a tiled floor (issue 29).

The command lives in `pd_mujoco.cli.track_speed`; this file runs it from a checkout."""

import sys

from pd_mujoco.cli.track_speed import main

if __name__ == "__main__":
    sys.exit(main())
