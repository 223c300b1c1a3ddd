"""PNG figures of the analysis, in the style of the paper's Figs. 5-8 (matplotlib, Agg)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import BoundaryNorm, ListedColormap  # noqa: E402

from ..io import atomic_write
from .classify import DEFAULT_DRIFT_TOL  # noqa: E402

if TYPE_CHECKING:
    from pathlib import Path

    from .bifurcation import OrbitDiagram

__all__ = ["CLASS_COLOURS", "plot_orbit_diagram", "plot_history", "plot_map"]


#: Colours of the orbit classes in the figures (a class not named here is drawn grey).
CLASS_COLOURS = {
    "period-1": "tab:blue",
    "quasi-periodic": "tab:green",
    "chaotic": "tab:red",
    "unsettled": "tab:purple",
    "left-floor": "tab:orange",
    "diverged": "black",
}


def _class_colour(label: str) -> str:
    if label.startswith("period-") and label != "period-1":
        return "tab:cyan"
    return CLASS_COLOURS.get(label, "0.5")


def plot_orbit_diagram(diagram: OrbitDiagram, path: str | Path) -> None:
    """Figs. 5/7: mean progression per period [l] and theta at the section [rad] against the
    parameter, every value coloured by its class (the legend counts each class's values)."""
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    tol = diagram.settings.get("drift_tol", DEFAULT_DRIFT_TOL)
    a1.axhspan(-tol, tol, color="0.9", label=f"|progression| <= {tol:g} l: oscillating in place")
    a1.plot(diagram.values, diagram.progression, "-", lw=0.6, color="0.6")
    labels = np.array([f"period-{c['period']}" if c["class"] == "periodic" else c["class"] for c in diagram.classes])
    n = diagram.sections.shape[1]
    for label in sorted(set(labels), key=_label_order):
        picked = labels == label
        colour = _class_colour(label)
        a1.plot(
            diagram.values[picked],
            diagram.progression[picked],
            "o",
            ms=2.5,
            color=colour,
            label=f"{label} ({int(picked.sum())} values)",
        )
        a2.plot(
            np.repeat(diagram.values[picked], n),
            diagram.sections[picked, :, 0].reshape(-1),
            ".",
            ms=1.5,
            color=colour,
            alpha=0.6,
        )
    reach = max(float(np.nanmax(np.abs(diagram.progression), initial=0.0)), 2 * tol)
    a1.set_ylim(-1.1 * reach, 1.1 * reach)  # a zero progression reads as zero, not as magnified rounding
    a1.legend(loc="upper left", fontsize=7, ncol=2)
    a1.set_ylabel("mean progression per period [l]")
    a2.set_ylabel("theta at section [rad]")
    a2.set_xlabel(diagram.param)
    s = diagram.settings
    fixed = ", ".join(f"{k} = {v:g}" for k, v in s["fixed"].items()) or "the paper's values"
    a1.set_title(
        f"engine {s['engine']}, {s['excitation_mode']} excitation, {s['normal_force']} N; fixed: {fixed}",
        fontsize=8,
    )
    fig.tight_layout()
    atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=120))
    plt.close(fig)


def plot_history(history: dict, title: str, path: str | Path, last_periods: int = 3) -> None:
    """Figs. 6/8: theta(tau) and X(tau) of one run (left), and its last `last_periods`
    excitation periods (right), where the settled orbit's shape shows."""
    fig, axes = plt.subplots(2, 2, figsize=(10, 5), sharex="col", gridspec_kw={"width_ratios": [2, 1]})
    tau = history["tau"]
    tail = tau >= tau[-1] - last_periods * history["period_tau"]
    for row, (key, label) in enumerate((("theta", "theta [rad]"), ("X", "X = x / l"))):
        axes[row, 0].plot(tau, history[key], lw=0.5)
        axes[row, 0].set_ylabel(label)
        axes[row, 1].plot(tau[tail], history[key][tail], lw=1.0)
    axes[1, 0].set_xlabel("tau = omega_n t")
    axes[1, 1].set_xlabel(f"tau, last {last_periods} periods")
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=120))
    plt.close(fig)


def _label_order(label: str) -> tuple:
    """period-1, period-2, ... first, then the other classes in a fixed order."""
    if label.startswith("period-"):
        return (0, int(label.split("-")[1]))
    others = ("quasi-periodic", "chaotic", "aperiodic", "unsettled", "left-floor", "diverged")
    return (1, others.index(label) if label in others else len(others))


def plot_map(result: dict, path: str | Path, drift_tol: float = DEFAULT_DRIFT_TOL) -> None:
    """Heat maps over (h, omega): the class of each point (period-k, quasi-periodic,
    chaotic, left-floor ...) and the mean progression per period.

    The progression's colour scale is symmetric and spans at least +-2 drift_tol [l], so an
    orbit oscillating in place shows as neutral.
    """
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.5))
    ext = [result["h"][0], result["h"][-1], result["omega"][0], result["omega"][-1]]
    labels = np.asarray(result["classes"], dtype=str)
    kinds = sorted(set(labels.reshape(-1)), key=_label_order)
    index = np.vectorize(kinds.index, otypes=[int])(labels)
    cmap = ListedColormap(plt.get_cmap("tab10")(np.arange(len(kinds)) % 10))
    im = a1.imshow(
        index,
        origin="lower",
        aspect="auto",
        extent=ext,
        cmap=cmap,
        interpolation="nearest",
        norm=BoundaryNorm(np.arange(len(kinds) + 1) - 0.5, len(kinds)),
    )
    bar = fig.colorbar(im, ax=a1, ticks=np.arange(len(kinds)))
    bar.ax.set_yticklabels(kinds)
    a1.set_title("class", fontsize=9)
    reach = max(float(np.nanmax(np.abs(result["progression"]), initial=0.0)), 2 * drift_tol)
    im2 = a2.imshow(
        result["progression"],
        origin="lower",
        aspect="auto",
        extent=ext,
        cmap="coolwarm",
        interpolation="nearest",
        vmin=-reach,
        vmax=reach,
    )
    fig.colorbar(im2, ax=a2, label="mean progression per period [l]")
    for a in (a1, a2):
        a.set_xlabel("h")
        a.set_ylabel("omega")
    fig.tight_layout()
    atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=120))
    plt.close(fig)
