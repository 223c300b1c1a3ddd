"""The engines that turn parameters and inputs into a Trajectory: setup (`RunSetup`, what one
run needs beside its target, built once at the edge), exact (the stick-slip reference ODE),
kernel (the compiled numba integrator; kernel_runs its batches, benettin and regula_falsi
its shared numerics), mujoco (the MJCF model and its rollouts), sweeps (many runs of the
kernel or MuJoCo).

May import: the base modules and targets (data flows params -> targets -> engines -> control
-> analysis / design / atlas -> envs / viz -> cli).
"""

__all__ = ["ENGINES"]

#: The engine vocabulary, in every flag, JSON field and page: "exact" (the scipy stick-slip
#: reference ODE, `engines.exact`), "kernel" (the compiled numba integrator of Eq. 7,
#: `engines.kernel`), "mujoco" (the MJCF model, `engines.mujoco`).
ENGINES = ("exact", "kernel", "mujoco")
