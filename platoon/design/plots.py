"""Figures of the D-stability design: the region in the gain plane (Fig. 12 of the paper), the
pole map (Fig. 13), |Gamma(j w)| of the three feedforward options and the string-stable set.

`design_figures(result)` draws every figure of a `platoon.design.study.DesignResult`
(``platoon design --out`` and the evaluation report both call it, or its parts
`region_figure` ... `string_set_figure`); `plot_region`, `plot_pole_map` and `plot_string_gain`
draw into given axes. Figures are `matplotlib.figure.Figure` objects on their own Agg canvas
(`profiles.plotting.new_figure`); nothing here imports pyplot or selects a backend.

How the admissible side is shown: in the gain plane the D-stable set is filled grey; every
boundary curve carries ticks on its admissible side -- the side where more closed-loop poles lie
in D (crossing a boundary moves one real root or a complex pair across dD) -- so the side is
visible even when the set is empty. In the s-plane the D-region itself is shaded.
"""
from __future__ import annotations

import math

import numpy as np

from profiles.plotting import new_figure

from ..model import FEEDFORWARDS, string_transfer_values
from .region import DRegion, DSpec
from .study import DesignResult, relaxed_region, string_peak_grid

_COLORS = {"real_sigma": "tab:blue", "complex_sigma": "tab:cyan", "complex_theta": "tab:green",
           "complex_omega": "tab:orange", "real_omega": "tab:red", "infinite": "tab:purple"}
_LEGEND = {"fontsize": 7, "loc": "upper left", "bbox_to_anchor": (1.01, 1.0), "borderaxespad": 0.0}


def _admissible_runs(region: DRegion, P: np.ndarray) -> list[np.ndarray]:
    """Pieces of polyline P oriented so that the admissible side (more poles in D) is on the left."""
    b = region.box
    scale = np.array([b[1] - b[0], b[3] - b[2]])
    z = P / scale
    d = np.diff(z, axis=0)
    length = np.hypot(d[:, 0], d[:, 1])
    ok = length > 0
    nrm = np.zeros_like(d)
    nrm[ok] = np.column_stack([-d[ok, 1], d[ok, 0]]) / length[ok, None]
    mid = 0.5 * (z[:-1] + z[1:])
    eps = 2e-3
    pts = np.concatenate([mid + eps * nrm, mid - eps * nrm]) * scale
    inside = region.spec.inside(region.polynomial.roots_batch(pts[:, 0], pts[:, 1])).sum(axis=-1)
    n = len(mid)
    left = inside[:n] - inside[n:]
    side = np.sign(left)
    for i in range(1, n):  # ties (at crossings, or a zero-length segment) follow the previous segment
        if side[i] == 0:
            side[i] = side[i - 1]
    for i in range(n - 2, -1, -1):
        if side[i] == 0:
            side[i] = side[i + 1]
    out = []
    start = 0
    for i in range(1, n + 1):
        if i == n or side[i] != side[start]:
            seg = P[start:i + 1]
            if side[start] != 0 and len(seg) >= 2:
                out.append(seg if side[start] > 0 else seg[::-1])
            start = i
    return out


def plot_region(region: DRegion, marks: dict | None = None, ax=None, string_set: dict | None = None,
                relaxed: DRegion | None = None):
    """Fig. 12 style: the D-stable set, every boundary curve labelled with ticks on its admissible
    side, chosen gains marked.

    Parameters
    ----------
    region : DRegion
    marks : dict, optional
        label -> (kP [1/s^2], kD [1/s]) points to mark.
    ax : matplotlib Axes, optional
        Drawn into; default a new figure's axes.
    string_set : dict, optional
        ``{'kp': grid, 'kd': grid, 'peak': sup|Gamma| grid, 'label': str}`` to hatch the
        string-stable set (peak <= 1) and draw its edge.
    relaxed : DRegion, optional
        A D-stable set of a relaxed specification in the same window, hatched (e.g. where the
        set opens when ``region`` is empty, `platoon.design.study.relaxed_region`).
    """
    from matplotlib import patheffects

    if ax is None:
        _, ax = new_figure(1, 1, figsize=(10, 5.5))
    for L in region.loops:
        ax.fill(L[:, 0], L[:, 1], facecolor="0.82", edgecolor="none", zorder=0)
    if region.loops:
        ax.fill([], [], facecolor="0.82", label="D-stable set (every pole in D)")
    if relaxed is not None:
        for k, L in enumerate(relaxed.loops):
            ax.fill(L[:, 0], L[:, 1], facecolor="none", edgecolor="0.35", hatch="...", lw=0.5, zorder=0,
                    label=f"D-stable set if omega_max = {relaxed.spec.omega_max:g} rad/s" if k == 0 else None)
    ticks = [patheffects.TickedStroke(angle=90, spacing=6, length=0.8)]  # ticks on the left of the path
    for c in region.curves:
        ls = "-" if c.kind == "complex" else "--"
        first = True
        for P in c.pieces:
            ax.plot(P[:, 0], P[:, 1], color=_COLORS[c.name], lw=1.4, ls=ls, label=c.label if first else None)
            first = False
            for run in _admissible_runs(region, P):
                ax.plot(run[:, 0], run[:, 1], color=_COLORS[c.name], lw=1.4, ls=ls, path_effects=ticks)
    ax.plot([], [], color="0.3", lw=1.4, path_effects=ticks, label="ticks point to the admissible side")
    if string_set is not None:
        ok = np.isfinite(string_set["peak"]) & (string_set["peak"] <= 1.0 + 1e-9)
        if ok.any():
            ax.contourf(string_set["kp"], string_set["kd"], ok.astype(float), levels=[0.5, 1.5], colors="none",
                        hatches=["////"], zorder=1)
            ax.contour(string_set["kp"], string_set["kd"], ok.astype(float), levels=[0.5], colors="k",
                       linewidths=0.8)
        ax.fill([], [], facecolor="none", edgecolor="k", hatch="////",
                label=string_set.get("label", "string stable (hatched)"))
    for (label, (kp, kd)), m in zip((marks or {}).items(), "os^D"):
        ax.plot(kp, kd, m, mfc="none", mec="k", ms=8, mew=1.5, label=f"{label} ({kp:.4g}, {kd:.4g})")
    ax.set_xlim(region.box[0], region.box[1])
    ax.set_ylim(region.box[2], region.box[3])
    sp, poly = region.spec, region.polynomial
    ax.set_xlabel("proportional gain kP [1/s^2]")
    ax.set_ylabel("derivative gain kD [1/s]")
    ax.set_title(f"D-stable PD gains ({poly.loop.upper()} loop, Pade {poly.pade_order}): "
                 f"sigma={sp.sigma:g} 1/s, zeta={sp.zeta:g}, omega_max={sp.omega_max:g} rad/s", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(**_LEGEND)
    return ax


def _d_region_outline(spec: DSpec) -> np.ndarray:
    """Closed outline of D in the s-plane [1/s]: settling segment, damping rays, bandwidth arc."""
    th, sg, wm = spec.theta, spec.sigma, spec.omega_max
    r0 = sg / math.cos(th)
    arc = wm * np.exp(1j * np.linspace(math.pi - th, math.pi + th, 200))
    return np.concatenate([[-sg + 0j, r0 * np.exp(1j * (math.pi - th))], arc,
                           [r0 * np.exp(1j * (math.pi + th)), -sg + 0j]])


def plot_pole_map(poles: dict, spec: DSpec, ax=None):
    """Fig. 13 style: the D-region (shaded: the admissible poles) and the poles of each gain set.

    Parameters
    ----------
    poles : dict
        label -> complex poles [1/s].
    spec : DSpec
    ax : matplotlib Axes or pair of Axes, optional
        Two panels: the whole D-region and a zoom on the dominant poles; default a new figure's.
    """
    if ax is None:
        _, ax = new_figure(1, 2, figsize=(12, 5))
    axes = np.atleast_1d(ax)
    th, sg, wm = spec.theta, spec.sigma, spec.omega_max
    r0 = sg / math.cos(th)
    outline = _d_region_outline(spec)
    arc = wm * np.exp(1j * np.linspace(math.pi - th, math.pi + th, 200))
    upper = np.array([-sg + 0j, r0 * np.exp(1j * (math.pi - th))])
    for a in axes:
        a.fill(outline.real, outline.imag, facecolor="tab:green", alpha=0.12, edgecolor="none",
               label="D-region: admissible poles")
        a.plot(arc.real, arc.imag, "r-", lw=1, label=f"|s| = {wm:g} rad/s (bandwidth)")
        for sgn in (1, -1):
            ray = np.array([r0, wm]) * np.exp(1j * sgn * (math.pi - th))
            a.plot(ray.real, ray.imag, "g-", lw=1, label=f"damping {spec.zeta:g} (theta {math.degrees(th):.1f} deg)"
                   if sgn == 1 else None)
            a.plot(upper.real, sgn * upper.imag, "b-", lw=1, label=f"Re s = -{sg:g} 1/s (settling)" if sgn == 1 else None)
        a.axhline(0, color="0.6", lw=0.5)
        a.axvline(0, color="0.6", lw=0.5)
        for (label, r), m in zip(poles.items(), "xo+^"):
            r = np.asarray(r)
            a.plot(r.real, r.imag, m, ms=8, mfc="none", label=label)
        a.set_xlabel("Re s [1/s]")
        a.set_ylabel("Im s [rad/s]")
        a.grid(alpha=0.3)
    axes[0].set_title("Closed-loop poles and the D-region", fontsize=9)
    axes[0].set_xlim(-1.15 * wm, 0.1 * wm)
    axes[0].set_ylim(-0.6 * wm, 0.6 * wm)
    if len(axes) > 1:
        dom = np.concatenate([np.asarray(r)[np.abs(r) < 0.5 * wm] for r in poles.values()] + [np.array([-sg])])
        lim = 1.6 * max(np.abs(dom).max(), sg)
        axes[1].set_xlim(-lim, 0.2 * lim)
        axes[1].set_ylim(-0.6 * lim, 0.6 * lim)
        axes[1].set_title("zoom on the dominant poles", fontsize=9)
    axes[0].legend(fontsize=7, loc="upper left")
    return axes


def plot_string_gain(curves: dict, ax=None):
    """|Gamma(j w)| against w for several configurations.

    Parameters
    ----------
    curves : dict
        label -> (omega [rad/s], |Gamma| [-]).
    ax : matplotlib Axes, optional
    """
    if ax is None:
        _, ax = new_figure(1, 1, figsize=(7, 4.5))
    for label, (w, g) in curves.items():
        ax.semilogx(w, g, label=label)
    ax.axhline(1.0, color="k", lw=0.8, ls="--", label="|Gamma| = 1 (string stable: sup |Gamma| <= 1)")
    ax.set_xlabel("angular frequency w [rad/s]")
    ax.set_ylabel("|Gamma(jw)| [-]")
    ax.set_title("String stability: |X_i / X_{i-1}| (exact delay)", fontsize=9)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7)
    return ax


# --------------------------------------------------------------------------------------------------
# the figures of one design result
# --------------------------------------------------------------------------------------------------

def _marks(result: DesignResult) -> dict:
    marks = {"paper gains": (result.paper.kp, result.paper.kd)}
    if (result.gains.kp, result.gains.kd) != (result.paper.kp, result.paper.kd):
        marks["given gains"] = (result.gains.kp, result.gains.kd)
    if result.recommended is not None:
        marks["recommended"] = (result.recommended.kp, result.recommended.kd)
    return marks


def region_figure(result: DesignResult):
    """Fig. 12 analogue: the D-stable set (or, if empty, where it opens) with admissible sides."""
    fig, ax = new_figure(1, 1, figsize=(10, 5.5))
    plot_region(result.region, _marks(result), ax=ax, relaxed=relaxed_region(result))
    if result.region.empty:
        w = result.min_omega_max[0]
        ax.text(0.02, 0.02, "D-stable set empty" + (f"; needs omega_max >= {w:.4f} rad/s" if math.isfinite(w) else ""),
                transform=ax.transAxes, fontsize=8, bbox={"facecolor": "white", "alpha": 0.8, "edgecolor": "none"})
    fig.subplots_adjust(left=0.08, right=0.66, bottom=0.1, top=0.93)
    return fig


def pole_figure(result: DesignResult):
    """Fig. 13 analogue: the poles of the paper's (and recommended) gains in the D-region."""
    poles = {f"paper gains ({result.paper.kp:g}, {result.paper.kd:g})": result.paper.poles}
    if (result.gains.kp, result.gains.kd) != (result.paper.kp, result.paper.kd):
        poles[f"given gains ({result.gains.kp:.4g}, {result.gains.kd:.4g})"] = result.gains.poles
    if result.recommended is not None:
        poles[f"recommended ({result.recommended.kp:.4g}, {result.recommended.kd:.4g})"] = result.recommended.poles
    fig, axes = new_figure(1, 2, figsize=(12, 5))
    plot_pole_map(poles, result.region.spec, ax=axes)
    fig.subplots_adjust(left=0.06, right=0.98, bottom=0.11, top=0.93, wspace=0.2)
    return fig


def string_gain_figure(result: DesignResult):
    """|Gamma(j w)| of the analysed gains and headway for the three feedforward options."""
    veh, ctl = result.vehicle, result.controller
    w = np.logspace(-2, 2, 800)
    curves = {}
    for ff in FEEDFORWARDS:
        g = np.abs(string_transfer_values(1j * w, veh.lag, veh.delay, ctl.kp, ctl.kd, ctl.headway, ff))
        curves[f"F {ff}, h {ctl.headway:g} s (peak {max(g.max(), 1.0):.3f})"] = (w, g)
    fig, ax = new_figure(1, 1, figsize=(7, 4.5))
    plot_string_gain(curves, ax=ax)
    ax.set_title(f"|Gamma(jw)| for kP {ctl.kp:g} 1/s^2, kD {ctl.kd:g} 1/s (exact delay)", fontsize=9)
    fig.subplots_adjust(left=0.11, right=0.97, bottom=0.11, top=0.93)
    return fig


def string_set_figure(result: DesignResult, n_grid: int = 70):
    """The D-region figure with the string-stable gains (analysed headway and feedforward) hatched."""
    veh, ctl, b = result.vehicle, result.controller, result.region.box
    kp, kd = np.meshgrid(np.linspace(max(b[0], 0.0), b[1], n_grid), np.linspace(max(b[2], 0.0), b[3], n_grid),
                         indexing="ij")
    peak = string_peak_grid(veh, kp, kd, ctl.headway, ctl.feedforward)
    fig, ax = new_figure(1, 1, figsize=(10, 5.5))
    plot_region(result.region, _marks(result), ax=ax, string_set={
        "kp": kp, "kd": kd, "peak": peak,
        "label": f"string stable, h {ctl.headway:g} s, F {ctl.feedforward} (hatched)"})
    fig.subplots_adjust(left=0.08, right=0.66, bottom=0.1, top=0.93)
    return fig


def design_figures(result: DesignResult) -> dict:
    """Every figure of a design result: ``{'region', 'poles', 'string_gain', 'string_set'}`` -> Figure."""
    return {"region": region_figure(result), "poles": pole_figure(result),
            "string_gain": string_gain_figure(result), "string_set": string_set_figure(result)}


__all__ = ["plot_region", "plot_pole_map", "plot_string_gain", "region_figure", "pole_figure", "string_gain_figure",
           "string_set_figure", "design_figures"]
