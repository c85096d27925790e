"""Figures for every package: matplotlib `Figure` objects on the Agg canvas, saved atomically.

No module of the toolkit imports `matplotlib.pyplot` or selects a backend: a figure is a plain
`matplotlib.figure.Figure` with its own Agg canvas (`new_figure`), so importing the toolkit never
changes the backend of a user's session (a notebook keeps its inline backend) and no display is
needed. `save_figure` writes a PNG without software or date metadata through the one atomic
writer (`profiles.fileio.atomic_write`), so the same figure gives the same bytes and a reader
never sees half a file.
"""

from __future__ import annotations

import math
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


def pareto_figure(front: Any, references: Iterable[Any] = ()) -> Any:
    """Travel time [s] against the front's objective (log scale), with the reference profiles.

    `front` is a `profiles.front.Front`, `references` its `FrontPoint`s to mark (e.g.
    `profiles.front.references`). A reference whose measure is unbounded is drawn as a vertical
    line at its travel time. For a minimum-time front (one point) the integral of j^2 is shown.
    """
    from .front import OBJECTIVE_LABEL, OBJECTIVE_MEASURE

    objective = "jerk" if front.objective == "time" else front.objective
    key, label = OBJECTIVE_MEASURE[objective], OBJECTIVE_LABEL[objective]
    fig, ax = new_figure(figsize=(7.5, 5))
    pts = [(p.travel_time_s, getattr(p, key)) for p in front.points]
    finite = [(x, y) for x, y in pts if math.isfinite(y) and y > 0]
    if finite:
        ax.plot(*zip(*finite), "o-", color="tab:blue", label=f"optimal front ({front.objective})", markersize=4)
    markers = {"step": "s", "ramp": "^", "smooth": "D"}
    for r in references:
        y = getattr(r, key)
        if math.isfinite(y) and y > 0:
            ax.plot([r.travel_time_s], [y], markers.get(r.label, "o"), color="tab:red", label=r.label)
        else:
            ax.axvline(r.travel_time_s, color="tab:red", linestyle=":", linewidth=1)
            ax.annotate(f"{r.label} ({label.split(' [')[0]} = inf)", (r.travel_time_s, 0.98),
                        xycoords=("data", "axes fraction"), rotation=90, va="top", ha="right", fontsize=8)
    ax.axvline(front.minimum_time_s, color="grey", linestyle="--", linewidth=1, label="minimum time under the limits")
    ax.set_yscale("log")
    ax.set_xlabel("travel time [s]")
    ax.set_ylabel(label)
    lim = front.limits
    jl = "no jerk limit" if lim.max_jerk is None else f"|j| <= {lim.max_jerk:g} m/s$^3$"
    ax.set_title(f"Travel time against comfort: {front.distance_m:g} m, v <= {lim.max_speed:g} m/s, "
                 f"a in [-{lim.max_decel:g}, {lim.max_accel:g}] m/s$^2$, {jl}", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


__all__ = ["new_figure", "save_figure", "profile_figure", "pareto_figure", "vehicle_color", "VEHICLE_COLORS"]
