"""The convoy figure: position, velocity, acceleration and jerk of every vehicle against time.

The four-panel layout of the paper's Figures 14 and 16, used by ``platoon simulate`` and by the
report alike. A plain matplotlib `Figure` on the Agg canvas (`profiles.plotting.new_figure`: no
pyplot, no backend chosen on import); long traces are reduced to a min/max envelope per bucket
(`envelope`), which keeps every peak the figure is read for, and each vehicle has the colour
`profiles.plotting.vehicle_color` gives it in every figure of the toolkit.
"""

from __future__ import annotations

import textwrap
from typing import Any

import numpy as np

from profiles.plotting import new_figure, vehicle_color

from .response import ConvoyResponse

#: Most points drawn per line: a figure is about 1000 pixels wide.
MAX_POINTS = 3000

_PANELS = (("x", "position [m]"), ("v", "velocity [m/s]"), ("a", "acceleration [m/s$^2$]"), ("j", "jerk [m/s$^3$]"))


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


def _lead_series(lead: Any, key: str) -> np.ndarray | None:
    """The desired profile's signal `key`, or None where it is a train of grid impulses (a step's
    acceleration, a ramp's jerk), which is not a property of the motion."""
    smooth = getattr(lead, "smoothness", None)
    if key == "j" or (smooth is not None and key == "a" and smooth < 1):
        return None
    return np.asarray(getattr(lead, key), dtype=float)


def _label(summary: dict) -> str:
    """A vehicle's legend entry, with what went wrong: collided, diverged (and when), reversed."""
    flags = [f for f in ("collided", "reversed") if summary.get(f)]
    if summary.get("diverged"):
        flags.insert(0, f"diverged at {summary['diverged_at_s']:g} s")
    return f"vehicle {summary['vehicle']}" + (f" ({', '.join(flags)})" if flags else "")


def convoy_figure(response: ConvoyResponse, title: str | None = None, *, t_max: float | None = None) -> Any:
    """Four stacked panels against time [s]: x [m], v [m/s], a [m/s^2], jerk [m/s^3].

    One line per vehicle (1 = directly behind the lead; labelled for up to 10 vehicles, with its
    flags: collided, diverged, reversed) and the
    desired lead profile dashed where its quantity is bounded (never in the jerk panel, where a
    ramp's corners are impulses of height a / dt). ``t_max`` [s] shows t <= t_max only. The
    title is wrapped, never cut.
    """
    if not response.stored:
        raise ValueError("convoy_figure: the response holds no trajectories (simulate with store=True)")
    fig, axes = new_figure(4, 1, figsize=(8.0, 9.5), sharex=True)
    t = response.t
    keep = slice(None) if t_max is None else t <= t_max + 1e-12
    n = response.n_vehicles
    for ax, (key, label) in zip(axes, _PANELS):
        lead = _lead_series(response.lead, key)
        if lead is not None:
            ax.plot(*envelope(t[keep], lead[keep]), "k--", lw=1.0, label="desired (lead)")
        data = getattr(response, key)
        for i in range(n):
            ax.plot(*envelope(t[keep], data[i][keep]), color=vehicle_color(i), lw=1.0,
                    label=_label(response.summaries[i]) if n <= 10 else None)
        ax.set_ylabel(label)
        ax.grid(True, lw=0.3)
    axes[-1].set_xlabel("time [s]")
    axes[0].legend(loc="lower right", fontsize=8, ncol=2)
    axes[0].set_xlim(t[keep][0], t[keep][-1])
    text = title or f"Convoy response: {response.lead.name or 'profile'}"
    lines = textwrap.wrap(text, 95)
    fig.suptitle("\n".join(lines), fontsize=9)
    fig.subplots_adjust(left=0.11, right=0.97, top=0.96 - 0.018 * len(lines), bottom=0.06, hspace=0.12)
    return fig


__all__ = ["convoy_figure", "envelope", "MAX_POINTS"]
