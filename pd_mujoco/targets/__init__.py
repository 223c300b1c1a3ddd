"""What the pendulum or the motor must follow: the Section IV excitation, the Eq. 8 profile,
optimised gaits.

May import: the base modules (params, checks, trajectory, assets) (data flows params ->
targets -> engines -> control -> analysis / design / atlas -> envs / viz -> cli).
"""

# one-house wing: written by tools_move/move.py
