"""PNG figures of the analysis, in the style of the paper's Figs. 5-8 (matplotlib, Agg)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

__all__ = ["plot_orbit_diagram", "plot_history", "plot_map"]


def plot_orbit_diagram(diagram, path) -> None:
    """Figs. 5/7: mean progression per period [l] and theta at the section [rad] against the parameter."""
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    a1.plot(diagram.values, diagram.progression, ".-", ms=3)
    a1.set_ylabel("mean progression per period [l]")
    n = diagram.sections.shape[1]
    a2.plot(np.repeat(diagram.values, n), diagram.sections[:, :, 0].reshape(-1), ",k", alpha=0.6)
    a2.set_ylabel("theta at section [rad]")
    a2.set_xlabel(diagram.param)
    s = diagram.settings
    a1.set_title(f"{s['engine']}, {s['excitation_mode']}, N {s['normal_force']}, fixed {s['fixed']}", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_history(history: dict, title: str, path) -> None:
    """Figs. 6/8: theta(tau) and X(tau) of one run."""
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    a1.plot(history["tau"], history["theta"], lw=0.7)
    a1.set_ylabel("theta [rad]")
    a2.plot(history["tau"], history["X"], lw=0.7)
    a2.set_ylabel("X = x / l")
    a2.set_xlabel("tau = omega_n t")
    a1.set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_map(result: dict, path) -> None:
    """Heat maps of the period (0: not periodic) and the mean progression over (h, omega)."""
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.5))
    ext = [result["h"][0], result["h"][-1], result["omega"][0], result["omega"][-1]]
    im = a1.imshow(result["period"], origin="lower", aspect="auto", extent=ext, cmap="tab20", interpolation="nearest")
    fig.colorbar(im, ax=a1, label="period (0: not periodic)")
    im2 = a2.imshow(result["progression"], origin="lower", aspect="auto", extent=ext, cmap="coolwarm",
                    interpolation="nearest")
    fig.colorbar(im2, ax=a2, label="mean progression per period [l]")
    for a in (a1, a2):
        a.set_xlabel("h")
        a.set_ylabel("omega")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
