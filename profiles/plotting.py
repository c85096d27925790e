"""Figures for every package: matplotlib `Figure` objects on the Agg canvas, saved atomically.

No module of the toolkit imports `matplotlib.pyplot` or selects a backend: a figure is a plain
`matplotlib.figure.Figure` with its own Agg canvas (`new_figure`), so importing the toolkit never
changes the backend of a user's session (a notebook keeps its inline backend) and no display is
needed. `save_figure` writes a PNG without software or date metadata through the one atomic
writer (`profiles.fileio.atomic_write`), so the same figure gives the same bytes and a reader
never sees half a file.
"""

from __future__ import annotations

import os
from typing import Any, Iterable

from .fileio import atomic_write
from .profile import VelocityProfile

#: Line colours of convoy vehicles: matplotlib's "tab10" without its grey and pale colours
#: (olive, light grey, cyan), each readable on white; cycled for long convoys.
VEHICLE_COLORS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#17becf",
                  "#bcbd22", "#7f7f7f")


def vehicle_color(i: int) -> str:
    """Colour of vehicle i (0-based) in every convoy figure."""
    return VEHICLE_COLORS[i % len(VEHICLE_COLORS)]


def new_figure(nrows: int = 1, ncols: int = 1, *, figsize: tuple[float, float] = (7.0, 5.0), dpi: int = 100,
               **subplots: Any) -> tuple[Any, Any]:
    """A `Figure` on its own Agg canvas and its axes, as ``fig.subplots(nrows, ncols, **subplots)``.

    ``nrows = 0`` returns the figure and ``None`` (for figures that add their own axes, e.g. polar).
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, dpi=dpi)
    FigureCanvasAgg(fig)
    if nrows == 0:
        return fig, None
    return fig, fig.subplots(nrows, ncols, **subplots)


def save_figure(fig: Any, path: str | os.PathLike, dpi: int = 110) -> None:
    """Write a figure as PNG atomically (temporary file, then rename), without run-dependent metadata."""
    atomic_write(path, lambda fh: fig.savefig(fh, format="png", dpi=dpi, metadata={"Software": None}))


def profile_figure(profiles: Iterable[VelocityProfile], title: str = "") -> Any:
    """Four panels (position [m], speed [m/s], acceleration [m/s^2], jerk [m/s^3]) against time [s].

    Jerk of profiles whose acceleration jumps (smoothness <= 1) is not drawn: on a grid it is a
    train of impulses whose height depends on the step, not a property of the motion.
    """
    fig, axes = new_figure(4, 1, figsize=(8, 9), sharex=True)
    panels = (("x", "position [m]"), ("v", "speed [m/s]"), ("a", "acceleration [m/s$^2$]"), ("j", "jerk [m/s$^3$]"))
    for prof in profiles:
        for ax, (key, label) in zip(axes, panels):
            if key == "j" and prof.smoothness is not None and prof.smoothness < 2:
                continue
            if key == "a" and prof.smoothness is not None and prof.smoothness < 1:
                continue
            ax.plot(prof.t, getattr(prof, key), label=prof.name or None, linewidth=1.2)
            ax.set_ylabel(label)
    for ax in axes:
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc="lower right")
    axes[-1].set_xlabel("time [s]")
    axes[0].set_title(title or "Lead velocity profile")
    fig.tight_layout()
    return fig


__all__ = ["new_figure", "save_figure", "profile_figure", "vehicle_color", "VEHICLE_COLORS"]
