"""The command-line scripts; installed, each is a command (pyproject.toml's [project.scripts]).

python scripts/run_cycle.py ...      # in the repository
pd-run-cycle ...                     # installed: pd_mujoco.cli.run_cycle:main
"""
