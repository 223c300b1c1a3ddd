"""Parameter atlas of the open-loop robot on Dask, stored in Zarr: run, plot, info.

The command lives in `pd_mujoco.cli.atlas`; this file runs it from a checkout."""

import sys

from pd_mujoco.cli.atlas import main

if __name__ == "__main__":
    sys.exit(main())
