"""Gait design: the fast gait evaluator, the optimisers, the design study.

May import: the base modules, targets, engines, control, analysis (data flows params ->
targets -> engines -> control -> analysis / design / atlas -> envs / viz -> cli).
"""
