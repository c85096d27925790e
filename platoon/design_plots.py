"""Figures of the D-stability design (`platoon.design`): the region in the gain plane (Fig. 12 of
the paper), the pole map (Fig. 13) and the string gain. matplotlib is imported when a figure is drawn."""
from __future__ import annotations

import math

import numpy as np

from platoon.dregion import DRegion, DSpec


# --------------------------------------------------------------------------------------------------
# figures
# --------------------------------------------------------------------------------------------------

_COLORS = {"real_sigma": "tab:blue", "complex_sigma": "tab:cyan", "complex_theta": "tab:green",
           "complex_omega": "tab:orange", "real_omega": "tab:red", "infinite": "tab:purple"}


def plot_region(region: DRegion, marks: dict | None = None, ax=None, string_set: dict | None = None):
    """Fig. 12 style: the D-stable set, every boundary curve labelled, chosen gains marked.

    Parameters
    ----------
    region : DRegion
    marks : dict, optional
        label -> (kP [1/s^2], kD [1/s]) points to mark.
    ax : matplotlib Axes, optional
    string_set : dict, optional
        ``{'kp': grid, 'kd': grid, 'peak': sup|Gamma| grid, 'label': str}`` to shade the
        string-stable set (peak <= 1) and draw its edge.
    """
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(7, 5.5))
    for L in region.loops:
        ax.fill(L[:, 0], L[:, 1], facecolor="0.85", edgecolor="none", zorder=0)
    if region.loops:
        ax.plot([], [], color="0.85", lw=8, label="D-stable set")
    for c in region.curves:
        for k, P in enumerate(c.pieces):
            ax.plot(P[:, 0], P[:, 1], color=_COLORS[c.name], lw=1.4, ls="-" if c.kind == "complex" else "--",
                    label=c.label if k == 0 else None)
    if string_set is not None:
        ok = np.isfinite(string_set["peak"]) & (string_set["peak"] <= 1.0 + 1e-9)
        ax.contourf(string_set["kp"], string_set["kd"], ok.astype(float), levels=[0.5, 1.5], colors="none",
                    hatches=["////"], zorder=1)
        ax.contour(string_set["kp"], string_set["kd"], ok.astype(float), levels=[0.5], colors="k", linewidths=0.8)
        ax.plot([], [], color="k", lw=0.8, label=string_set.get("label", "string stable (hatched)"))
    for (label, (kp, kd)), m in zip((marks or {}).items(), "os^D"):
        ax.plot(kp, kd, m, mfc="none", mec="k", ms=8, mew=1.5, label=f"{label} ({kp:.4g}, {kd:.4g})")
    ax.set_xlim(region.box[0], region.box[1])
    ax.set_ylim(region.box[2], region.box[3])
    sp = region.spec
    ax.set_xlabel("proportional gain kP [1/s^2]")
    ax.set_ylabel("derivative gain kD [1/s]")
    ax.set_title(f"D-stable PD gains ({region.polynomial.loop.upper()} loop, Pade {region.polynomial.pade_order}): "
                 f"sigma={sp.sigma:g} 1/s, zeta={sp.zeta:g}, omega_max={sp.omega_max:g} rad/s", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    return ax


def plot_pole_map(poles: dict, spec: DSpec, ax=None):
    """Fig. 13 style: the D-region boundary and the closed-loop poles of each gain set.

    Parameters
    ----------
    poles : dict
        label -> complex poles [1/s].
    spec : DSpec
    ax : matplotlib Axes or pair of Axes, optional
        Two panels: the whole D-region and a zoom on the dominant poles.
    """
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(1, 2, figsize=(11, 4.8))
    axes = np.atleast_1d(ax)
    th, sg, wm = spec.theta, spec.sigma, spec.omega_max
    r0 = sg / math.cos(th)
    arc = wm * np.exp(1j * np.linspace(math.pi - th, math.pi + th, 200))
    upper = np.array([-sg + 0j, r0 * np.exp(1j * (math.pi - th))])
    for a in axes:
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
    """
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(7, 4.5))
    for label, (w, g) in curves.items():
        ax.semilogx(w, g, label=label)
    ax.axhline(1.0, color="k", lw=0.8, ls="--")
    ax.set_xlabel("angular frequency w [rad/s]")
    ax.set_ylabel("|Gamma(jw)| [-]")
    ax.set_title("String stability: |X_i / X_{i-1}| (exact delay)", fontsize=9)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7)
    return ax


__all__ = ["plot_region", "plot_pole_map", "plot_string_gain"]
