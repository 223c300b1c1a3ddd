"""What the pendulum or the motor must follow: the Section IV excitation, the Eq. 8 profile,
optimised gaits, and the face they share, `Target` (`target`: angle, velocity, acceleration,
phase, period, and what it drives). The Eq. 8 curve has one implementation, the compiled
table of `curves`.

May import: the base modules (params, checks, trajectory, assets) (data flows params ->
targets -> engines -> control -> analysis / design / atlas -> envs / viz -> cli).
"""

from .target import DRIVES, MOTOR, PENDULUM, Target, check_target

__all__ = ["Target", "check_target", "DRIVES", "PENDULUM", "MOTOR"]
