"""Pictures of a sweep: heat maps of a measure over two axes faceted by a third, and the gain plane.

`plot_results(df, out)` draws, for the measure (default ``worst_driveability_score``):

* ``sweep_<measure>.png``: a heat map over the first two varying axes, one panel per value of the
  third (at most `MAX_FACETS`, evenly chosen); cases that differ only in further axes are
  averaged, and a panel says so. Random and Latin-hypercube samples are drawn as coloured points.
* when the two axes are the gains (``platoon.controller.kp``, ``platoon.controller.kd``): the
  paper's Fig. 12 coloured by the measure, ``gain_plane_<measure>.png``: on top of the heat map
  the D-stability boundary curves (`platoon.design.d_stable_region`, the paper's design loop and
  D-region or the spec's ``dspec``), the D-stable set under the smallest bandwidth bound that
  opens it (hatched: the paper's set is empty), the string-stability boundary sup|Gamma(jw)| = 1 at
  each panel's headway (`platoon.design.string_peak_grid`), and the paper's two gain sets.

Figures are `profiles.plotting.new_figure` canvases saved atomically by `save_figure` (no pyplot).
"""

from __future__ import annotations

import functools
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .worker import MEASURE_KEYS

#: Most panels of one figure.
MAX_FACETS = 6
#: Annotate cells with their value when a panel has at most this many.
MAX_LABELLED_CELLS = 80
KP, KD, H = "platoon.controller.kp", "platoon.controller.kd", "platoon.controller.headway"
#: The paper's gain sets (kP [1/s^2], kD [1/s]).
PAPER_GAINS = {"original gains (kP 4, kD 2)": (4.0, 2.0), "new gains (kP 0.1609, kD 0.6575)": (0.1609, 0.6575)}
#: Measures where higher is better (the colour map is reversed for the others).
_HIGHER_BETTER = ("worst_driveability_score", "mean_driveability_score", "min_gap_m", "min_time_gap_s",
                  "d_stability_margin")
_LABELS = {"worst_driveability_score": "worst-vehicle driveability score [0-10]",
           "mean_driveability_score": "mean driveability score [0-10]", "worst_peak_jerk_mps3": "worst peak jerk [m/s^3]",
           "worst_vdv_mps175": "worst VDV [m/s^1.75]", "string_amplification": "string amplification [-]",
           "peak_gain": "sup |Gamma(jw)| [-]", "last_arrival_time_s": "last vehicle's arrival [s]",
           "min_gap_m": "min gap [m]", "min_time_gap_s": "min time gap [s]", KP: "kP [1/s^2]", KD: "kD [1/s]",
           H: "headway h [s]"}


@dataclass(frozen=True)
class DesignContext:
    """What the gain-plane curves depend on besides the gains: lag [s], delay [s], feedforward,
    the headway of cases without a headway axis [s], and the D-region (sigma [1/s], zeta [-],
    omega_max [rad/s])."""

    lag: float = 0.5
    delay: float = 0.1
    feedforward: str = "filtered"
    headway: float = 0.6
    dspec: tuple = ()
    relaxed_omega_max: float | None = None  # [rad/s]; None: 2 % above the smallest that opens the set

    def as_dict(self) -> dict:
        return {"lag_s": self.lag, "delay_s": self.delay, "feedforward": self.feedforward, "headway_s": self.headway,
                "dspec": dict(self.dspec)}


def design_context(spec: Any) -> DesignContext:
    """The base scenario's first vehicle and controller (a loaded `SweepSpec`)."""
    from platoon.schema import Checker, validate_platoon

    from .cases import base_config

    ck = Checker({}, spec.source or "sweep")
    plat = validate_platoon(ck, base_config(spec)[0])  # the convoy only: an optimised lead is not solved
    if plat is None:
        return DesignContext(dspec=tuple(sorted(spec.dspec.items())))
    v, c = plat.vehicles[0], plat.controllers[0]
    return DesignContext(v.lag, v.delay, c.feedforward, c.headway, tuple(sorted(spec.dspec.items())))


def _context_file(out: Path) -> DesignContext | None:
    try:
        d = json.loads((out / "sweep.json").read_text())["design"]
        return DesignContext(d["lag_s"], d["delay_s"], d["feedforward"], d["headway_s"], tuple(sorted(d["dspec"].items())))
    except (OSError, ValueError, KeyError, TypeError):
        return None


def label(key: str) -> str:
    return _LABELS.get(key, key)


def _edges(vals: np.ndarray, log: bool) -> np.ndarray:
    """Cell edges around sorted centre values (geometric midpoints on a log axis)."""
    if len(vals) == 1:
        return np.array([vals[0] * 0.8, vals[0] * 1.25]) if log else np.array([vals[0] - 0.5, vals[0] + 0.5])
    v = np.log(vals) if log else vals.astype(float)
    mid = 0.5 * (v[1:] + v[:-1])
    e = np.concatenate([[v[0] - (mid[0] - v[0])], mid, [v[-1] + (v[-1] - mid[-1])]])
    return np.exp(e) if log else e


def _is_log(vals: np.ndarray) -> bool:
    """Geometric spacing (a logspace axis): ratios equal, all values > 0, spread over 4x or more."""
    if len(vals) < 3 or not np.issubdtype(vals.dtype, np.number) or vals.min() <= 0:
        return False
    r = vals[1:] / vals[:-1]
    return bool(np.allclose(r, r[0], rtol=1e-6) and vals[-1] / vals[0] >= 4)


def _numeric(s: Any) -> bool:
    import pandas as pd

    return pd.api.types.is_numeric_dtype(s) and not pd.api.types.is_bool_dtype(s)


def plot_results(df: Any, out: str | Path, *, spec: Any = None, overrides: Any = (), measure: str | None = None,
                 context: DesignContext | None = None) -> list[Path]:
    """Draw the figures of a sweep's table into `out` (module notes); returns their paths.

    Parameters
    ----------
    df : pandas.DataFrame
        A sweep's table (`evaluation.sweep.run`, or results.parquet read back).
    out : path
        Folder of the figures.
    spec : SweepSpec, path or str, optional
        The sweep (for the gain-plane curves' vehicle and D-region); default the folder's
        sweep.json, else Table 1's vehicle.
    measure : str, optional
        A measure column (default ``worst_driveability_score``).
    context : DesignContext, optional
        Given directly instead of `spec`.
    """
    from .spec import SweepError, SweepSpec, load_spec

    out = Path(out)
    measure = measure or "worst_driveability_score"
    if measure not in df.columns or measure not in MEASURE_KEYS or measure in ("error",):
        numeric = [k for k in MEASURE_KEYS if k in df.columns and _numeric(df[k])]
        raise SweepError(f"--measure {measure}: not a numeric measure of this table (one of {', '.join(numeric)})")
    params = [c for c in df.columns if c not in ("case_id", "case_index") and c not in MEASURE_KEYS]
    varying = [c for c in params if df[c].nunique(dropna=False) > 1]
    if context is None and spec is not None:
        context = design_context(spec if isinstance(spec, SweepSpec) else load_spec(spec, list(overrides)))
    if context is None:
        context = _context_file(out) or DesignContext()
    out.mkdir(parents=True, exist_ok=True)
    if not varying:
        return []
    if KP in varying and KD in varying:
        x, y = KP, KD
    elif len(varying) >= 2:
        x, y = varying[0], varying[1]
    else:
        x, y = varying[0], None
    rest = [c for c in varying if c not in (x, y)]
    facet = H if H in rest else (rest[0] if rest else None)
    averaged = [c for c in rest if c != facet]
    paths = []
    gain = (x, y) == (KP, KD)
    path = out / (f"gain_plane_{measure}.png" if gain else f"sweep_{measure}.png")
    _heatmaps(df, x, y, facet, averaged, measure, path, context if gain else None)
    paths.append(path)
    return paths


def _facet_values(df: Any, facet: str | None) -> list:
    if facet is None:
        return [None]
    vals = sorted(df[facet].dropna().unique().tolist(), key=lambda v: (str(type(v)), v))
    if len(vals) > MAX_FACETS:
        idx = np.linspace(0, len(vals) - 1, MAX_FACETS).round().astype(int)
        vals = [vals[i] for i in idx]
    return vals


def _heatmaps(df: Any, x: str, y: str | None, facet: str | None, averaged: list[str], measure: str, path: Path,
              context: DesignContext | None) -> None:
    from matplotlib import colors

    from profiles.plotting import new_figure, save_figure

    fvals = _facet_values(df, facet)
    n = len(fvals)
    ncols = min(n, 3)
    nrows = -(-n // ncols)
    fig, axes = new_figure(nrows, ncols, figsize=(5.4 * ncols + 2.6, 4.6 * nrows + 0.9), squeeze=False)
    cmap = "viridis" if measure in _HIGHER_BETTER else "viridis_r"
    m = df[measure].astype("float64")
    finite = m[np.isfinite(m)]
    extend = "neither"
    if len(finite):
        # the data's own range, its lowest decile clipped (shown as the end colour, the numbers
        # printed): a few collided convoys scoring 0 would otherwise flatten every other cell
        lo, hi = float(np.quantile(finite, 0.1)), float(finite.max())
        if measure not in _HIGHER_BETTER:
            lo, hi = float(finite.min()), float(np.quantile(finite, 0.9))
        if hi <= lo:
            lo, hi = float(finite.min()), float(finite.max()) if finite.max() > finite.min() else float(finite.min()) + 1
        else:
            extend = "min" if measure in _HIGHER_BETTER and lo > finite.min() else \
                "max" if measure not in _HIGHER_BETTER and hi < finite.max() else "neither"
        norm = colors.Normalize(lo, hi)
    else:
        norm = colors.Normalize(0, 1)
    mappable = None
    legend_handles: dict = {}
    for k, fv in enumerate(fvals):
        ax = axes[k // ncols][k % ncols]
        sub = df if facet is None else df[df[facet] == fv]
        mappable = _panel(ax, sub, x, y, measure, cmap, norm)
        title = f"{label(facet)} = {fv:g}" if isinstance(fv, float) else (f"{label(facet)} = {fv}" if facet else "")
        if context is not None:
            h = float(fv) if facet == H else context.headway
            _gain_overlays(ax, context, h, legend_handles, gain_box(df))
            title = title or f"h = {context.headway:g} s"
        ax.set_title(title, fontsize=9)
    for k in range(n, nrows * ncols):
        axes[k // ncols][k % ncols].set_visible(False)
    top = 0.9 if nrows == 1 else 0.93
    bottom = (0.24 if nrows == 1 else 0.14) if legend_handles or context is not None else 0.12
    cax = fig.add_axes([0.9, bottom + 0.05, 0.015, top - bottom - 0.1])
    fig.colorbar(mappable, cax=cax, label=label(measure), extend=extend)
    note = f" (mean over {', '.join(averaged)})" if averaged else ""
    what = "the paper's Fig. 12 gain plane" if context is not None else "sweep"
    fig.suptitle(f"{label(measure)} over {label(x)}" + (f" and {label(y)}" if y else "") + f": {what}{note}",
                 fontsize=10)
    if legend_handles:
        fig.legend(list(legend_handles.values()), list(legend_handles.keys()), loc="lower center",
                   ncol=min(3, len(legend_handles)), fontsize=7, frameon=False)
    fig.subplots_adjust(left=0.07, right=0.86, top=top, bottom=bottom, wspace=0.25, hspace=0.3)
    save_figure(fig, path)


def _panel(ax: Any, sub: Any, x: str, y: str | None, measure: str, cmap: str, norm: Any) -> Any:
    """One heat map (grid) or scatter (samples) of `measure`; returns the mappable."""
    if y is None:
        g = sub.groupby(x, sort=True)[measure].mean()
        ax.plot(range(len(g)) if not _numeric(sub[x]) else g.index.astype(float), g.values.astype(float), "o-")
        ax.set_xlabel(label(x))
        ax.set_ylabel(label(measure))
        from matplotlib.cm import ScalarMappable

        return ScalarMappable(norm=norm, cmap=cmap)
    cells = sub.groupby([x, y], sort=True)[measure].mean()
    xs = np.array(sorted(sub[x].unique().tolist(), key=lambda v: (str(type(v)), v)), dtype=object)
    ys = np.array(sorted(sub[y].unique().tolist(), key=lambda v: (str(type(v)), v)), dtype=object)
    sampled = len(cells) > 0.5 * len(xs) * len(ys) and len(xs) * len(ys) > 4 * len(sub) or \
        (len(xs) > 40 and len(ys) > 40)
    if sampled and _numeric(sub[x]) and _numeric(sub[y]):
        sc = ax.scatter(sub[x].astype(float), sub[y].astype(float), c=sub[measure].astype(float), cmap=cmap, norm=norm,
                        s=18, edgecolors="none")
        ax.set_xlabel(label(x))
        ax.set_ylabel(label(y))
        return sc
    grid = np.full((len(ys), len(xs)), np.nan)
    xi = {v: i for i, v in enumerate(xs)}
    yi = {v: i for i, v in enumerate(ys)}
    for (a, b), val in cells.items():
        grid[yi[b], xi[a]] = np.nan if val is None or val is np.nan else float(val)
    ex, ey = _axis_edges(ax, xs, "x", sub[x]), _axis_edges(ax, ys, "y", sub[y])
    mesh = ax.pcolormesh(ex, ey, np.ma.masked_invalid(grid), cmap=cmap, norm=norm, shading="flat")
    if grid.size <= MAX_LABELLED_CELLS:
        cx = np.sqrt(ex[1:] * ex[:-1]) if ax.get_xscale() == "log" else 0.5 * (ex[1:] + ex[:-1])
        cy = np.sqrt(ey[1:] * ey[:-1]) if ax.get_yscale() == "log" else 0.5 * (ey[1:] + ey[:-1])
        for j in range(len(ys)):
            for i in range(len(xs)):
                if np.isfinite(grid[j, i]):
                    ax.text(cx[i], cy[j], f"{grid[j, i]:.3g}", ha="center", va="center", fontsize=5.5,
                            color="white" if norm(grid[j, i]) < 0.5 else "black")
    ax.set_xlabel(label(x))
    ax.set_ylabel(label(y))
    return mesh


def _log_ticks(v: np.ndarray) -> list[float]:
    """1-2-5 ticks within the span of a log axis."""
    out = []
    for e in range(int(math.floor(math.log10(v.min()))) - 1, int(math.ceil(math.log10(v.max()))) + 1):
        out += [m * 10.0**e for m in (1, 2, 5) if v.min() / 1.3 <= m * 10.0**e <= v.max() * 1.3]
    return out


def _axis_edges(ax: Any, vals: np.ndarray, which: str, col: Any) -> np.ndarray:
    if _numeric(col):
        v = vals.astype(float)
        log = _is_log(v)
        if log:
            from matplotlib.ticker import FuncFormatter, NullFormatter

            (ax.set_xscale if which == "x" else ax.set_yscale)("log")
            axis = ax.xaxis if which == "x" else ax.yaxis
            axis.set_major_formatter(FuncFormatter(lambda t, _pos: f"{t:g}"))  # 0.1, 1, 10 rather than 10^-1 ...
            axis.set_minor_formatter(NullFormatter())
            (ax.set_xticks if which == "x" else ax.set_yticks)(_log_ticks(v))
        return _edges(v, log)
    (ax.set_xticks if which == "x" else ax.set_yticks)(range(len(vals)))
    (ax.set_xticklabels if which == "x" else ax.set_yticklabels)([str(v) for v in vals], fontsize=7)
    return np.arange(len(vals) + 1) - 0.5


# ---------------------------------------------------------------------------------------- the gain plane
@functools.lru_cache(maxsize=16)
def gain_plane_sets(context: DesignContext, box: tuple, headway: float, n: int = 70) -> dict:
    """What the gain plane draws over `box` = (kP_min, kP_max [1/s^2], kD_min, kD_max [1/s]):
    ``region`` (the D-stable set and its boundary curves, `d_stable_region`), ``relaxed`` (the set
    under the smallest bandwidth bound that opens it, +2 %, when the first is empty; else None),
    ``relaxed_omega_max`` [rad/s], and the string-stability grid ``kp``, ``kd``, ``peak``
    (sup|Gamma(jw)| at `headway` [s], +inf where the follower loop is unstable)."""
    from platoon.design import string_peak_grid
    from platoon.model import Vehicle

    veh = Vehicle(lag=context.lag, delay=context.delay)
    region, relaxed, w_relax = _d_sets(context.lag, context.delay, context.dspec, tuple(float(b) for b in box),
                                       context.relaxed_omega_max)
    kp, kd = np.meshgrid(np.geomspace(max(box[0], 1e-3), box[1], n), np.geomspace(max(box[2], 1e-3), box[3], n),
                         indexing="ij")
    peak = string_peak_grid(veh, kp, kd, headway, context.feedforward)
    return {"region": region, "relaxed": relaxed, "relaxed_omega_max": w_relax, "kp": kp, "kd": kd, "peak": peak}


@functools.lru_cache(maxsize=8)
def _d_sets(lag: float, delay: float, dspec: tuple, box: tuple, relaxed_omega: float | None = None) -> tuple:
    """(D-stable region, relaxed region or None, its omega_max [rad/s] or None) of the paper's
    design loop (1 + K G, Pade 1): the same for every headway, so computed once per figure."""
    from dataclasses import replace

    from platoon.design import DSpec, characteristic_polynomial, d_stable_region
    from platoon.design.study import min_feasible_omega_max
    from platoon.model import Vehicle

    spec = DSpec(**dict(dspec))
    poly = characteristic_polynomial(Vehicle(lag=lag, delay=delay), loop="kg", pade_order=1)
    region = d_stable_region(poly, spec, box=box)
    if not region.empty:
        return region, None, None
    w = relaxed_omega if relaxed_omega is not None else min_feasible_omega_max(poly, spec, n_points=150)[0]
    if not math.isfinite(w):
        return region, None, None
    w_relax = math.ceil(w * 1.02 * 10) / 10 if relaxed_omega is None else relaxed_omega
    return region, d_stable_region(poly, replace(spec, omega_max=w_relax), box=box), w_relax


_CURVE_COLOURS = {"real_sigma": "tab:blue", "complex_sigma": "tab:cyan", "complex_theta": "tab:green",
                  "complex_omega": "tab:orange", "real_omega": "tab:red", "infinite": "tab:purple"}


def gain_box(df: Any) -> tuple[float, float, float, float]:
    """The gain plane's window (kP_min, kP_max [1/s^2], kD_min, kD_max [1/s]): the outer edges of
    the heat map's cells."""
    out = []
    for key in (KP, KD):
        v = np.array(sorted(df[key].dropna().unique().tolist()), dtype=float)
        e = _edges(v, _is_log(v))
        out += [float(e[0]), float(e[-1])]
    return tuple(out)


def _gain_overlays(ax: Any, context: DesignContext, headway: float, handles: dict, box: tuple) -> None:
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    x0, x1, y0, y1 = box
    sets = gain_plane_sets(context, box, float(headway))
    region = sets["region"]
    for c in region.curves:
        for P in c.pieces:
            ax.plot(P[:, 0], P[:, 1], color=_CURVE_COLOURS.get(c.name, "k"), lw=1.2,
                    ls="-" if c.kind == "complex" else "--")
        if c.pieces:
            handles.setdefault(f"D-boundary: {c.label}", Line2D([], [], color=_CURVE_COLOURS.get(c.name, "k"), lw=1.2,
                                                                ls="-" if c.kind == "complex" else "--"))
    for L in region.loops:
        ax.fill(L[:, 0], L[:, 1], facecolor="none", edgecolor="k", hatch="xx", lw=0.8)
    if region.loops:
        handles.setdefault("D-stable set", Patch(facecolor="none", edgecolor="k", hatch="xx"))
    if sets["relaxed"] is not None:
        for L in sets["relaxed"].loops:
            ax.fill(L[:, 0], L[:, 1], facecolor="white", edgecolor="k", hatch="....", lw=0.8, alpha=0.9)
        handles.setdefault(f"D-stable set if omega_max = {sets['relaxed_omega_max']:g} rad/s (at the paper's 20 "
                           "rad/s it is empty)", Patch(facecolor="white", edgecolor="k", hatch="...."))
    ok = (np.isfinite(sets["peak"]) & (sets["peak"] <= 1.0 + 1e-9)).astype(float)
    if 0 < ok.sum() < ok.size:
        ax.contour(sets["kp"], sets["kd"], ok, levels=[0.5], colors="magenta", linewidths=2.0)
    if ok.any():  # name the stable side, deep inside it (a boundary alone does not say which side)
        from scipy.ndimage import distance_transform_edt

        depth = distance_transform_edt(np.pad(ok, 1, constant_values=0))[1:-1, 1:-1] * ok
        i, j = np.unravel_index(int(np.argmax(depth)), ok.shape)
        ax.text(sets["kp"][i, j], sets["kd"][i, j], "string stable", color="magenta", fontsize=8, ha="center",
                va="center", fontweight="bold", bbox={"facecolor": "white", "alpha": 0.7, "edgecolor": "none", "pad": 1})
    else:
        ax.text(0.5, 0.97, "no string-stable gains in the window", color="magenta", fontsize=8, ha="center",
                va="top", transform=ax.transAxes, bbox={"facecolor": "white", "alpha": 0.7, "edgecolor": "none"})
    handles.setdefault("string-stability boundary sup|Gamma(jw)| = 1 at the panel's headway",
                       Line2D([], [], color="magenta", lw=2.0))
    for (name, (kp, kd)), mk in zip(PAPER_GAINS.items(), ("o", "s")):
        inside = x0 <= kp <= x1 and y0 <= kd <= y1
        ax.plot(np.clip(kp, x0, x1), np.clip(kd, y0, y1), mk, ms=10, mfc="none", mec="red", mew=2.0, clip_on=False)
        handles.setdefault(name + ("" if inside else " (outside the window)"),
                           Line2D([], [], marker=mk, ls="none", ms=9, mfc="none", mec="red", mew=2.0))
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)


__all__ = ["plot_results", "gain_plane_sets", "gain_box", "design_context", "DesignContext", "PAPER_GAINS", "MAX_FACETS"]
