"""The one root finder of the compiled code: Illinois regula falsi, in numba.

It finds where an event function g changes sign inside a bracket: the kernel's stick-slip
switch inside an RK4 step (`kernel._step`, g the mode's event function along the sub-step
fraction) and the prescribed cycle's switch between grid points (`design.cycles`, g in
closed form along the curve's local time).
"""

from __future__ import annotations

from numba import njit

__all__ = ["illinois"]


# Inlined into each caller (numba IR inlining), so that g is a known function there: the
# callers stay cacheable (a g passed through a compiled call with several arrays in ctx is
# not), and each gets its own specialised loop.
@njit(cache=True, inline="always")
def illinois(g, ctx, lo, glo, hi, ghi, max_iter, xtol, gtol, bisect):
    """Illinois regula falsi for the first g < 0 in (lo, hi], from g(lo) = glo > 0 >= ghi = g(hi).

    Args:
        g: a numba function g(ctx, a) -> float.
        ctx: what g needs besides a (a tuple).
        max_iter: most evaluations of g.
        xtol: stop once the bracket is shorter than this.
        gtol: stop once |g| at the newest point is below this (converged on that point).
        bisect: take the bracket's midpoint where the secant point falls outside (lo, hi).

    Returns:
        (lo, hi, a, hit): the final bracket (g(lo) > 0 >= g(hi)), the last point evaluated,
        and whether |g(a)| < gtol ended the search (then a is the root to take).
    """
    side = 0
    a = hi
    for _ in range(max_iter):
        a = (lo * ghi - hi * glo) / (ghi - glo)
        if bisect and not (lo < a < hi):
            a = 0.5 * (lo + hi)
        ga = g(ctx, a)
        if ga > 0.0:
            lo, glo = a, ga
            if side == 1:
                ghi *= 0.5
            side = 1
        else:
            hi, ghi = a, ga
            if side == -1:
                glo *= 0.5
            side = -1
        if abs(ga) < gtol:
            return lo, hi, a, True
        if hi - lo < xtol:
            break
    return lo, hi, a, False
