"""The MuJoCo engine: the MJCF model built from Params (model) and its rollouts into a
Trajectory (run).

May import: the base modules and targets (data flows params -> targets -> engines -> control
-> analysis / design / atlas -> envs / viz -> cli).
"""
