"""The one table of ranges (`RANGES`) of every numeric flag of the scripts and every `Params`
field (with the Eq. 6 / Eq. 7 groups): `in_range(name, value)` refuses a value outside its
row with the row's reason; `flag_reference()` is the table as rows for the documentation."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from .values import finite, integer


@dataclass(frozen=True)
class Range:
    """The values a flag or a parameter may take: low <= value <= high (low excluded when
    `open_low`), an integer if `integer`; `unit` and `why` (what the bounds protect) are
    part of the refusal and of the flag reference."""

    low: float
    high: float
    integer: bool = False
    open_low: bool = False
    unit: str = ""
    why: str = ""

    def text(self) -> str:
        def fmt(v):
            return str(int(v)) if self.integer else f"{v:g}"

        lo = "(" if self.open_low else "["
        return f"{lo}{fmt(self.low)}, {fmt(self.high)}]" + (f" {self.unit}" if self.unit else "")


_CONTACT = "MuJoCo's soft floor contact (and the step) cannot carry or resolve a robot beyond it"
_ONE_RUN = "one run's record must fit in memory and finish in hours"
#: Every numeric flag of the scripts and every `Params` field, by name (a flag with its
#: dashes; a parameter by its field name, used for --param, --fixed, --axis and sweeps).
RANGES = {
    # the robot (SI units, SPEC "Parameters") and the Eq. 6 / 7 groups
    "M": Range(1e-3, 100, unit="kg", why=f"base mass; {_CONTACT}"),
    "m": Range(1e-3, 10, unit="kg", why=f"ball mass; {_CONTACT}"),
    "l": Range(0.01, 10, unit="m", why=f"rod length; {_CONTACT}"),
    "g": Range(0.1, 100, unit="m/s^2", why=f"gravity, about 0.01 g to 10 g; {_CONTACT}"),
    "mu": Range(0, 2, why="Coulomb friction coefficient of the base on the floor"),
    "k": Range(0, 1e4, unit="N m/rad", why="joint stiffness; stiffer joints need steps below MuJoCo's timestep"),
    "c": Range(0, 1e3, unit="N m s/rad", why="joint damping; stiffer damping needs steps below MuJoCo's timestep"),
    "lambda_": Range(0.01, 1e4, why=f"mass ratio M / m; {_CONTACT}"),
    "rho": Range(0, 1e4, why="rho = k / (m g l); beyond it the integrators' step cannot resolve the joint"),
    "nu": Range(0, 100, why="nu = c / (m l^2 omega_n); beyond it the integrators' step cannot resolve the joint"),
    "h": Range(0, 10, open_low=True, unit="rad", why="excitation amplitude (a few turns at most)"),
    "omega": Range(0, 100, open_low=True, why="excitation frequency Omega / omega_n; faster needs finer steps"),
    # run_cycle.py, render_video.py
    "--cycles": Range(1, 10_000, integer=True, why=_ONE_RUN),
    "--fps": Range(0, 240, open_low=True, unit="1/s", why="frames per second of a video"),
    "--width": Range(2, 4096, integer=True, unit="px", why="MuJoCo's off-screen buffer and h264's frame size"),
    "--height": Range(2, 4096, integer=True, unit="px", why="MuJoCo's off-screen buffer and h264's frame size"),
    # crossval.py
    "--periods (crossval)": Range(0, 10_000, open_low=True, why=_ONE_RUN),
    # bifurcation.py, atlas.py
    "--num": Range(1, 100_000, integer=True, why="values of one sweep"),
    "--omega-num": Range(1, 10_000, integer=True, why="omega values of a map"),
    "--transient": Range(0, 1_000_000, integer=True, why="excitation periods discarded"),
    "--periods": Range(2, 1_000_000, integer=True, why="excitation periods sampled (bifurcation.py)"),
    "--periods (atlas)": Range(
        8,
        1_000_000,
        integer=True,
        why="periods per classification block; the period test needs room for period-k orbits",
    ),
    "--max-periods": Range(8, 10_000_000, integer=True, why="the atlas's cap on periods after the transient"),
    "--steps-per-period": Range(8, 65_536, integer=True, why="the kernel's RK4 steps per period"),
    "--starts": Range(1, 1000, integer=True, why="initial states per atlas point"),
    "--chunk-points": Range(1, 100_000, integer=True, why="grid points per task and Zarr chunk"),
    "--connect-timeout": Range(0, 3600, open_low=True, unit="s", why="how long to try to reach --scheduler"),
    "--axis NUM": Range(1, 100_000, integer=True, why="values of one atlas axis"),
    "atlas points": Range(
        1, 100_000_000, integer=True, why="grid points of one atlas (the product of the --axis sizes)"
    ),
    # optimize_gait.py
    "--budget": Range(1, 1_000_000, integer=True, why="evaluations per optimisation"),
    "--restarts": Range(1, 1000, integer=True, why="BIPOP-CMA-ES restarts per search"),
    "--knots": Range(3, 64, integer=True, why="spline knots of a periodic gait"),
    "--torque-limit": Range(0, 100, open_low=True, unit="N m", why="bound on |motor torque|"),
    "--max-motor-speed": Range(0, 10_000, open_low=True, unit="rad/s", why="bound on the motor's |speed|"),
    # track_speed.py
    "--payload": Range(0, 10, open_low=True, why="the base's mass factor (a payload); the tracking law stays nominal"),
    "--noise": Range(0, 100, unit="mm", why="the encoder's noise (standard deviation of a cycle's displacement)"),
    "--gain": Range(0, 10, open_low=True, why="the speed controller's integral gain (0.8 already overshoots)"),
    "--batch": Range(1, 10_000, integer=True, why="seeded floors of one batch"),
    # several scripts
    "--seed": Range(0, 2**32 - 1, integer=True, why="random seed (numpy's SeedSequence takes 32-bit words)"),
    "--workers": Range(1, 4096, integer=True, why="local worker processes: at most one per core (checked as well)"),
}


def in_range(name: str, value: Any, *, label: str | None = None) -> Any:
    """`value` checked against `RANGES[name]` (converted: an int or a float).

    label: how the message names the value (default `name`; e.g. "--param g").

    Raises:
        ValueError: "<label> = <value> is out of range: <range> (<why>)"; not a number: as
            `finite` (or `integer`).
    """
    r = RANGES[name]
    label = label or name
    if r.integer:
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        value = integer(**{label: value})
    else:
        value = finite(**{label: value})
    if not ((value > r.low if r.open_low else value >= r.low) and value <= r.high):
        raise ValueError(
            f"{label} = {value!r} is out of range: {'an integer in ' if r.integer else ''}{r.text()} ({r.why})"
        )
    return value


def check_params(params: Any, label: str = "--param") -> None:
    """Refuse a `Params` (any object with the fields M m l g mu k c and a `nondimensional()`)
    with a field or an Eq. 6 group outside `RANGES`, before a model is built."""
    nd = params.nondimensional()
    for name in ("M", "m", "l", "g", "mu", "k", "c"):
        in_range(name, getattr(params, name), label=f"{label} {name}".strip())
    for name in ("lambda_", "rho", "nu"):
        in_range(name, getattr(nd, name), label=f"{label} {name}".strip())


def flag_reference() -> list[dict]:
    """The table of ranges as rows {'name', 'range', 'unit', 'integer', 'low', 'high', 'why'}
    (for the documentation's flag reference)."""
    return [
        {"name": n, "range": r.text(), "unit": r.unit, "integer": r.integer, "low": r.low, "high": r.high, "why": r.why}
        for n, r in RANGES.items()
    ]
