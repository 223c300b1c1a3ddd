"""Render a locomotion run to mp4 (and optional PNG stills), off-screen.

The command lives in `pd_mujoco.cli.render_video`; this file runs it from a checkout."""

import sys

from pd_mujoco.cli.render_video import main

if __name__ == "__main__":
    sys.exit(main())
