"""The engines that turn parameters and inputs into a Trajectory: exact (the stick-slip
reference ODE), kernel (the compiled numba integrator), mujoco (the MJCF model and its
rollouts), sweeps (many runs of the kernel or MuJoCo).

May import: the base modules and targets (data flows params -> targets -> engines -> control
-> analysis / design / atlas -> envs / viz -> cli).
"""

# one-house wing: written by tools_move/move.py
