"""The engines that turn parameters and inputs into a Trajectory: exact (the stick-slip
reference ODE), kernel (the compiled numba integrator; kernel_runs its batches, benettin and
regula_falsi its shared numerics), mujoco (the MJCF model and its rollouts), sweeps (many
runs of the kernel or MuJoCo).

May import: the base modules and targets (data flows params -> targets -> engines -> control
-> analysis / design / atlas -> envs / viz -> cli).
"""

__all__ = ["ENGINES", "renamed_engine"]

#: The engine vocabulary, in every flag, JSON field and page: "exact" (the scipy stick-slip
#: reference ODE, `engines.exact`), "kernel" (the compiled numba integrator of Eq. 7,
#: `engines.kernel`), "mujoco" (the MJCF model, `engines.mujoco`).
ENGINES = ("exact", "kernel", "mujoco")
#: What the old word "reference" meant: the numba kernel in the sweeps (orbit diagrams, the
#: atlas), the exact ODE in closed-loop runs (run_cycle). Accepted for one release.
_ENGINE_DESCRIPTIONS = {"exact": "the exact stick-slip ODE", "kernel": "the numba kernel", "mujoco": "the MuJoCo model"}


def renamed_engine(engine: str, means: str) -> tuple[str, str | None]:
    """(engine, note): the old word "reference" becomes `means` (one of `ENGINES`) with a
    one-line deprecation note saying so; any other word is returned as given with None."""
    if engine != "reference":
        return engine, None
    return means, (
        f"engine 'reference' is deprecated and goes in the next release: here it means "
        f"'{means}' ({_ENGINE_DESCRIPTIONS[means]})"
    )
