"""The (h, omega, rho, nu) atlas: a grid spec, its computation on Dask, a Zarr store, plots.

Parameter atlas of the open-loop robot: a regular grid over the Eq. 7 parameters, every
point classified by the Section IV analysis, computed on Dask and stored in Zarr.

Axes: any of `AXES` -- the Eq. 7 numbers h [rad], omega [-], rho [-], nu [-], lambda_ [-],
mu [-], and the categorical readings excitation ("motor_angle", "torque") and normal_force
("newtonian", "paper"). What no axis sweeps is `fixed` (missing: the paper's values, h = 1,
omega = 1.7, motor-angle excitation, newtonian normal force).

Each grid point runs on the compiled kernel (engine "kernel", the default) or
on MuJoCo (engine "mujoco") from rest at theta0 = -pi/3: n_transient excitation periods,
then blocks of n_periods, until `analysis.settle` decides it (periodic to the tolerance,
confidently chaotic, a torus, the settled orbit off the floor, diverged) or max_periods
after the transient are spent ("unsettled"). The variables, one value per point
(dimensions: the axes, in order):

    class             int8, code into the attribute `labels` (0: not computed yet)
    period            int16, k of a period-k orbit, 0 otherwise
    progression       mean progression per period after the transient [l]
    lyapunov          largest Lyapunov exponent after the transient [1/tau] (NaN unless `lyapunov`)
    theta_section     theta at the last `section_samples` sections [rad] (extra dim "section")
    min_normal_force  smallest normal force over the last block (the settled orbit's), N / (m g)
    attractors        (starts > 1) distinct attractors the starts reached
    basin_fraction    (starts > 1) share of the starts on the paper start's attractor
    done              True where the point's chunk is written
  and, from the settle-then-decide rules (`SETTLE_VARIABLES`):
    periods_used      int32, periods run, the transient included
    lyapunov_lo, lyapunov_hi   the exponent's interval from its block estimates [1/tau]
    first_liftoff     periods from the start to the first lift-off (N < 0), NaN if none

A "diverged" point has NaN numbers. A point that lifts off during the start-up and then
settles on the floor has a finite `first_liftoff` and the class of its settled orbit (the
kernel holds the base on the floor through the lift-off); "left-floor" means the settled
orbit itself leaves the floor.

Coexisting attractors: with `starts` = K, every point also runs K - 1 starts drawn once from
`numpy.random.default_rng(seed)`, uniform over `START_BOX` (theta, theta', X'; X = 0), the
same for every point. Two starts are on the same attractor when the last section point of
one lies within the period test's tolerance (max-norm over theta, theta', X') of some
section point of the other; starts that leave the floor count as one outcome.

Work goes out in chunks: hyper-rectangles of at most `chunk_points` grid points, which are
also the store's Zarr chunks. A task carries the `AtlasSpec` (numbers only), a chunk index
and which share of the chunk's points to compute (`TASK_POINTS`). The client writes each
chunk (`Dataset.to_zarr(region=...)`) as soon as all its tasks are in, then sets its
`done`; `run_atlas(..., resume=True)` computes only the chunks not done, so an interrupted
atlas ends identical to an uninterrupted one.

May import: the base modules, targets, engines, control, analysis (data flows params ->
targets -> engines -> control -> analysis / design / atlas -> envs / viz -> cli).
"""
