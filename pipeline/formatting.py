"""The one way the reports write a figure: three decimals, an interval in brackets, a mark for none."""

from __future__ import annotations


def figure(x: float | None, missing: str = "-") -> str:
    return missing if x is None else f"{x:.3f}"


def interval(ci: list[float | None] | None, missing: str = "-") -> str:
    return missing if ci is None or ci[0] is None else f"[{ci[0]:.3f}, {ci[1]:.3f}]"


def figure_ci(x: float | None, ci: list[float] | None, missing: str = "-") -> str:
    """``x [lo, hi]``; ``x`` alone without an interval."""
    if x is None:
        return missing
    return figure(x) if not ci else f"{figure(x)} {interval(ci)}"
