"""Figures of a simulated convoy: position, velocity, acceleration and jerk of every vehicle.

The four-panel layout of the paper's Figures 14 and 16. Built on `matplotlib.figure.Figure` with
the Agg canvas (no pyplot, no display needed); PNGs are written without metadata that would
change from run to run, so the same response gives the same bytes.
"""

from __future__ import annotations

import textwrap


import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .response import ConvoyResponse

#: Most points drawn per line; longer traces are reduced to a min/max envelope per bucket, so
#: peaks (what the figure is read for) survive the reduction.
MAX_POINTS = 8000


def envelope(t: np.ndarray, y: np.ndarray, max_points: int = MAX_POINTS) -> tuple[np.ndarray, np.ndarray]:
    """(t, y) reduced to at most about `max_points` points keeping each bucket's min and max."""
    n = t.size
    if n <= max_points:
        return t, y
    k = int(np.ceil(n / (max_points // 2)))
    m = n // k
    tb = t[: m * k].reshape(m, k)
    yb = y[: m * k].reshape(m, k)
    lo, hi = yb.argmin(axis=1), yb.argmax(axis=1)
    first = np.minimum(lo, hi)
    second = np.maximum(lo, hi)
    rows = np.arange(m)
    tt = np.column_stack((tb[rows, first], tb[rows, second])).reshape(-1)
    yy = np.column_stack((yb[rows, first], yb[rows, second])).reshape(-1)
    return np.append(tt, t[m * k:]), np.append(yy, y[m * k:])


def convoy_figure(response: ConvoyResponse, title: str | None = None) -> Figure:
    """Four stacked panels against time [s]: x [m], v [m/s], a [m/s^2], jerk [m/s^3].

    One line per vehicle (1 = directly behind the lead) and the desired lead profile dashed
    (not in the jerk panel, where a ramp's corners are impulses of height a / dt).
    """
    if not response.stored:
        raise ValueError("convoy_figure: the response holds no trajectories (simulate with store=True)")
    fig = Figure(figsize=(9.0, 10.0), dpi=100)
    FigureCanvasAgg(fig)
    axes = fig.subplots(4, 1, sharex=True)
    t = response.t
    panels = (("x", "position [m]"), ("v", "velocity [m/s]"), ("a", "acceleration [m/s$^2$]"),
              ("j", "jerk [m/s$^3$]"))
    colors = [f"C{i % 10}" for i in range(response.n_vehicles)]
    for ax, (key, label) in zip(axes, panels):
        if key != "j":
            lt, ly = envelope(t, getattr(response.lead, key))
            ax.plot(lt, ly, "k--", lw=1.0, label="desired (lead)")
        data = getattr(response, key)
        for i in range(response.n_vehicles):
            vt, vy = envelope(t, data[i])
            ax.plot(vt, vy, color=colors[i], lw=1.0, label=f"vehicle {i + 1}" if response.n_vehicles <= 10 else None)
        ax.set_ylabel(label)
        ax.grid(True, lw=0.3)
    axes[-1].set_xlabel("time [s]")
    axes[0].legend(loc="upper left", fontsize=8, ncol=2)
    axes[0].set_xlim(t[0], t[-1])
    fig.suptitle(textwrap.fill(title or f"Convoy response: {response.lead.name or 'profile'}", 90), fontsize=11)
    fig.tight_layout()
    return fig


__all__ = ["convoy_figure", "envelope", "MAX_POINTS"]
