"""Environments: the dm_control suite tasks and their Gymnasium wrappers.

May import: the base modules, targets, engines, control, analysis, design (data flows params ->
targets -> engines -> control -> analysis / design / atlas -> envs / viz -> cli).
"""
