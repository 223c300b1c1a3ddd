"""Interim main job: a short Eq. 7 excitation run that prints the base's progress.

(To be replaced by the closed-loop ten-cycle comparison of the Eq. 8 profile.)
"""

from pd_mujoco import Params
from pd_mujoco.excitation import Excitation
from pd_mujoco.simulate import simulate_mujoco


def main() -> None:
    params = Params.paper()
    excitation = Excitation(h=1.0, omega=1.7)
    traj = simulate_mujoco(params, 10 * excitation.period(params), inputs=lambda t: excitation.inputs(t, params))
    for t, x in zip(traj.t[::1000], traj.x[::1000]):
        print(f"t = {t:6.3f} s   x = {100 * x:8.4f} cm")
    print(f"distance after {traj.duration:.3f} s: {100 * traj.distance:.4f} cm")


if __name__ == "__main__":
    main()
