"""Figures of the evaluation: spider plots, convoy time series, the Pareto front, US06 windows.

Every figure has a title, axis labels with units and a legend, and is written with
`profiles.plotting.save_figure` (Agg backend, PNG without software/date metadata, temporary file
then rename), so the same input gives the same bytes. Layouts are fixed (`subplots_adjust`)
rather than computed by ``tight_layout``, which draws every figure twice; long traces are
reduced to a min/max envelope of `MAX_POINTS` points per line, which keeps every peak.
"""

from __future__ import annotations

import math
import os
from typing import Any, Mapping, Sequence

import numpy as np

from platoon.plots import MAX_POINTS, convoy_figure, envelope
from profiles.plotting import new_figure, save_figure, vehicle_color

from .driveability import PAPER_MEASURES
from .compare import flags_text
from .scoring import MEASURES, score_key



def spider(rows: Sequence[Mapping[str, Any]], title: str, path: str | os.PathLike) -> None:
    """Write `spider_figure` of `rows` to the PNG `path`."""
    save_figure(spider_figure(rows, title), path)


def spider_figure(rows: Sequence[Mapping[str, Any]], title: str) -> Any:
    """Spider (radar) plot of the six paper scores [0-10], one polygon per vehicle (paper Figs 8, 10, 15, 17).

    Parameters
    ----------
    rows : rows of `evaluation.compare.evaluate` (with ``score_<measure>`` keys)
    title : str
        Wrapped to the figure's width, never cut.

    Returns
    -------
    matplotlib.figure.Figure
        No two of its texts (title, axis labels, score ticks, legend) overlap.
    """
    import textwrap

    labels = [MEASURES[m][1] for m in PAPER_MEASURES]
    n = len(labels)
    ang = np.linspace(0, 2 * math.pi, n, endpoint=False)
    fig, _ = new_figure(0, figsize=(7.2, 8.0))
    # the title is wrapped, never cut, and sits above the axes' labels rather than on them
    heading = textwrap.fill(title, 78) + "\nscore 0 (worst) - 10 (best)"
    fig.suptitle(heading, fontsize=10, y=0.985, va="top")
    ax = fig.add_axes((0.18, 0.2, 0.64, 0.64 * 7.2 / 8.0), projection="polar")  # square on the page
    ax.set_theta_offset(math.pi / 2)
    ax.set_theta_direction(-1)
    for k, r in enumerate(rows):
        vals = np.array([r[score_key(m)] for m in PAPER_MEASURES], dtype=float)
        colour = vehicle_color(k)
        ax.plot(np.append(ang, ang[0]), np.append(vals, vals[0]), color=colour, linewidth=1.6,
                label=f"vehicle {r['vehicle']} (mean {r['driveability_score']:.1f})"
                      + (f" {flags_text(r).upper()}" if flags_text(r) else ""))
        ax.fill(np.append(ang, ang[0]), np.append(vals, vals[0]), color=colour, alpha=0.06)
    ax.set_xticks(ang)
    ax.set_xticklabels([])
    for a, text in zip(ang, labels):
        # each axis label outside the 10 ring, aligned away from the centre so that none overlaps it
        x = math.sin(a)
        ha = "center" if abs(x) < 0.2 else ("left" if x > 0 else "right")
        va = "bottom" if math.cos(a) > 0.5 else ("top" if math.cos(a) < -0.5 else "center")
        ax.text(a, 11.0, text, ha=ha, va=va, fontsize=9)
    ax.set_ylim(0, 10)
    ax.set_yticks([2, 4, 6, 8, 10])
    ax.set_rlabel_position(180 / n)  # the score ticks run between two measures' axes, not along one
    ax.tick_params(axis="y", labelsize=8, labelcolor="0.35")
    handles, texts = ax.get_legend_handles_labels()
    fig.legend(handles, texts, loc="lower center", bbox_to_anchor=(0.5, 0.01), ncol=2, fontsize=8, frameon=False)
    return fig


def time_series(response: Any, title: str, path: str | os.PathLike, *, t_max: float | None = None) -> None:
    """The convoy figure (`platoon.plots.convoy_figure`: position, speed, acceleration, jerk) as a PNG."""
    save_figure(convoy_figure(response, title, t_max=t_max), path)


def pareto(points: Sequence[Mapping[str, Any]], path: str | os.PathLike, title: str = "") -> None:
    """Travel time against the convoy's worst peak jerk and worst VDV, optimised front and hand-made profiles.

    Parameters
    ----------
    points : dicts with ``label``, ``kind`` ('optimal', 'convoy-optimal', 'convoy-front' or the
        analytic name), ``travel_time_s``, ``worst_peak_jerk_mps3``, ``worst_vdv_mps175``,
        ``worst_driveability_score``, ``dominated``; for the convoy-aware kinds also
        ``qp_worst_peak_jerk_mps3`` and ``lead_jerk_cap_active``. The convoy-aware front is drawn
        as a line (simulated; the QP's predicted peak jerk dashed), its points where the lead's
        jerk cap binds filled.
    """
    fig, axes = new_figure(1, 3, figsize=(14, 4.6))
    keys = (("worst_peak_jerk_mps3", "worst-vehicle peak jerk [m/s$^3$]"),
            ("worst_vdv_mps175", "worst-vehicle VDV [m/s$^{1.75}$]"),
            ("worst_driveability_score", "worst-vehicle driveability score [0-10]"))
    opt = sorted((p for p in points if p["kind"] == "optimal"), key=lambda p: p["travel_time_s"])
    markers = {"convoy-optimal": ("*", "tab:purple"), "step": ("s", "tab:red"), "ramp": ("^", "tab:orange"),
               "smooth": ("D", "tab:green")}
    cfront = sorted((p for p in points if p["kind"] == "convoy-front"), key=lambda p: p["travel_time_s"])
    for ax, (key, label) in zip(axes, keys):
        if opt:
            ax.plot([p["travel_time_s"] for p in opt], [p[key] for p in opt], "-o", color="tab:blue",
                    markersize=4, linewidth=1.2, label="lead-optimal profiles (profiles.optimal)")
        if cfront:
            tt = [p["travel_time_s"] for p in cfront]
            ax.plot(tt, [p[key] for p in cfront], "-", color="tab:purple", linewidth=1.4,
                    label="convoy-optimal leads (evaluation.convoy_optimal), simulated")
            bind = [p for p in cfront if p.get("lead_jerk_cap_active")]
            free = [p for p in cfront if not p.get("lead_jerk_cap_active")]
            ax.plot([p["travel_time_s"] for p in free], [p[key] for p in free], "o", mfc="white", mec="tab:purple",
                    markersize=5, label="convoy front: lead's jerk cap inactive")
            if bind:
                ax.plot([p["travel_time_s"] for p in bind], [p[key] for p in bind], "o", color="tab:purple",
                        markersize=5, label="convoy front: lead's jerk cap binds")
            if key == "worst_peak_jerk_mps3":
                ax.plot(tt, [p["qp_worst_peak_jerk_mps3"] for p in cfront], "--", color="tab:purple", linewidth=0.9,
                        label="convoy front: the QP's predicted (sampled) peak")
        for p in points:
            if p["kind"] in markers:
                m, c = markers[p["kind"]]
                y = p[key]
                if y is None or not math.isfinite(y):
                    continue
                ax.plot(p["travel_time_s"], y, m, color=c, markersize=12 if m == "*" else 9, label=p["label"])
        if key != "worst_driveability_score":  # dominance is on time, peak jerk and VDV, not the score
            nd = [p for p in points if not p["dominated"] and p[key] is not None and math.isfinite(p[key])]
            ax.plot([p["travel_time_s"] for p in nd], [p[key] for p in nd], "o", mfc="none", mec="k",
                    markersize=14, label="non-dominated (time, peak jerk, VDV)")
        ax.set_xlabel("lead travel time [s]")
        ax.set_ylabel(label)
        if key != "worst_driveability_score":
            ax.set_yscale("log")
        ax.grid(True, which="both", alpha=0.3)
    # the legend below the panels: inside the first one it would hide the points at short times
    handles, texts = axes[0].get_legend_handles_labels()
    rows = math.ceil(len(texts) / 4)
    fig.set_size_inches(14, 4.6 + 0.22 * rows)
    fig.legend(handles, texts, loc="lower center", ncol=4, fontsize=8, frameon=False)
    fig.suptitle(title or "Travel time against convoy driveability", fontsize=10)
    fig.subplots_adjust(left=0.06, right=0.98, top=0.9, bottom=0.12 + 0.045 * rows, wspace=0.3)
    save_figure(fig, path)


def us06_windows(responses: Mapping[str, Any], path: str | os.PathLike, title: str, *,
                 t_max: float | None = None) -> None:
    """Acceleration and jerk of every vehicle, one column per labelled response (e.g. original vs new gains).

    Parameters
    ----------
    responses : mapping label -> ConvoyResponse (shown left to right)
    t_max : float [s], optional
        Show only t <= t_max (e.g. the first 60 s of US06, paper Figs 20-21).
    """
    labels = list(responses)
    fig, axes = new_figure(2, len(labels), figsize=(6 * len(labels), 6.5), sharex=True, sharey="row", squeeze=False)
    for col, lab in enumerate(labels):
        resp = responses[lab]
        t = np.asarray(resp.t, dtype=float)
        keep = slice(None) if t_max is None else t <= t_max + 1e-12
        for row, (key, ylabel) in enumerate((("a", "acceleration [m/s$^2$]"), ("j", "jerk [m/s$^3$]"))):
            data = np.asarray(getattr(resp, key), dtype=float)
            ax = axes[row][col]
            for i in range(data.shape[0]):
                ax.plot(*envelope(t[keep], data[i][keep], MAX_POINTS), color=vehicle_color(i), linewidth=0.8,
                        label=f"vehicle {i + 1}")
            ax.set_ylabel(ylabel)
            ax.grid(True, alpha=0.3)
            if row == 0:
                ax.set_title(lab)
        axes[1][col].set_xlabel("time [s]")
    axes[0][0].legend(fontsize=8, ncol=2)
    fig.suptitle(title, fontsize=10)
    fig.subplots_adjust(left=0.08, right=0.98, top=0.88, bottom=0.09, hspace=0.12, wspace=0.2)
    save_figure(fig, path)


__all__ = ["spider", "time_series", "pareto", "us06_windows"]
