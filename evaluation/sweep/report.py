"""The report's "design space" section: the packaged sweep `REPORT_SWEEP`, its gain-plane figure
and what it says about the paper's gain sets.

`design_space(tmp, limits)` runs the sweep in this process (a hundred-odd summary-only cases at a
2 ms grid: starting worker processes would cost more than they save), writes
``design_space.csv`` and ``design_space.png`` into the report folder and returns a
`DesignSpace` with the findings; `write_section(doc, ds)` writes the section.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

#: The packaged sweep of the report (scenarios/sweeps/report_gains.yaml).
REPORT_SWEEP = "report_gains"
KP, KD, H = "platoon.controller.kp", "platoon.controller.kd", "platoon.controller.headway"


@dataclass(frozen=True)
class DesignSpace:
    """The section's table, figure and findings.

    Attributes
    ----------
    table : pandas.DataFrame
        One row per case (`evaluation.sweep.run`).
    figure : str
        File name of the gain-plane figure in the report folder.
    findings : list of dict
        Per headway: ``headway_s``, the best case's ``kp_1ps2``, ``kd_1ps`` and
        ``worst_driveability_score``, ``string_stable_fraction`` of the gain grid,
        ``collided_cases``, and ``both_fraction``: the share of the relaxed D-stable set
        (`relaxed_omega_max_radps`) that is also string stable (fine grid).
    relaxed_omega_max : float or None [rad/s]
    seconds : float [s]
        Time the sweep took.
    """

    table: Any
    figure: str
    findings: list
    relaxed_omega_max: float | None
    seconds: float
    spec: Any


def design_space(tmp: Path, limits: Any, design: Any = None, progress: Callable[[str], None] | None = None) -> DesignSpace:
    """Run the report's sweep and draw its figure into `tmp` (module notes).

    Parameters
    ----------
    tmp : path
        The report's (temporary) folder.
    limits : evaluation.scoring.Limits
    design : platoon.design.DesignResult, optional
        The report's design result: its smallest feasible bandwidth bound is reused for the
        relaxed D-stable set instead of being searched again.
    """
    import time

    import numpy as np

    from profiles import atomic_write_text

    from .engine import run
    from .plot import DesignContext, gain_box, gain_plane_sets, plot_results
    from .spec import load_spec

    t0 = time.perf_counter()
    spec = load_spec(REPORT_SWEEP)
    df = run(spec, scheduler="synchronous", limits=limits)
    seconds = time.perf_counter() - t0
    if progress:
        progress(f"design-space sweep: {len(df)} cases in {seconds:.1f} s")
    w = None
    if design is not None and math.isfinite(design.min_omega_max[0]):
        w = math.ceil(design.min_omega_max[0] * 1.02 * 10) / 10
    from .plot import design_context

    base = design_context(spec)
    ctx = DesignContext(base.lag, base.delay, base.feedforward, base.headway, base.dspec, w)
    (path,) = plot_results(df, tmp, context=ctx)
    figure = "design_space.png"
    path.replace(tmp / figure)
    atomic_write_text(tmp / "design_space.csv", df.to_csv(index=False, lineterminator="\n"))
    findings = []
    for h in sorted(df[H].unique()):
        sub = df[df[H] == h]
        best = sub.loc[sub["worst_driveability_score"].astype("float64").idxmax()]
        sets = gain_plane_sets(ctx, gain_box(df), float(h))  # the figure's own window and grids (cached)
        stable = np.isfinite(sets["peak"]) & (sets["peak"] <= 1.0 + 1e-9)
        rel = sets["relaxed"] if sets["relaxed"] is not None else sets["region"]
        inside = rel.classify(sets["kp"], sets["kd"]) if not rel.empty else np.zeros_like(stable)
        both = float((inside & stable).sum() / inside.sum()) if inside.any() else math.nan
        findings.append({"headway_s": float(h), "kp_1ps2": float(best[KP]), "kd_1ps": float(best[KD]),
                         "worst_driveability_score": float(best["worst_driveability_score"]),
                         "string_stable_fraction": float(sub["string_stable"].fillna(False).astype(bool).mean()),
                         "collided_cases": int(sub["collided"].fillna(False).astype(bool).sum()), "cases": int(len(sub)),
                         "relaxed_d_stable_points": int(inside.sum()), "both_fraction": both})
    return DesignSpace(df, figure, findings, sets["relaxed_omega_max"] if findings else None, seconds, spec)


def write_section(doc: Any, ds: DesignSpace, paper_scores: dict[str, float] | None = None) -> None:
    """The report's "Design space" section from a `DesignSpace`.

    paper_scores : dict, optional
        label -> worst-vehicle driveability of the paper's own scenarios (1 ms grid), for comparison.
    """
    n = len(ds.table)
    axes = ", ".join(f"{a.key} ({a.size} values)" for a in ds.spec.axes)
    doc.heading("Design space: gains and headway (paper Fig. 12, coloured by driveability)")
    doc.para(f"A sweep of {n} cases (evaluation sweep {REPORT_SWEEP}: {axes}; base fig16, the smooth lead through "
             f"the paper's five-vehicle convoy, {ds.spec.overrides[0] if ds.spec.overrides else 'as packaged'}) "
             f"took {ds.seconds:.1f} s in this process. Each cell is one convoy; on top, the D-stability boundaries "
             "of the paper's design loop (D-region sigma 0.5 1/s, zeta 0.866, omega_max 20 rad/s), the D-stable set "
             "under the smallest bandwidth bound that opens it"
             + (f" ({ds.relaxed_omega_max:g} rad/s)" if ds.relaxed_omega_max else "")
             + ", the string-stability boundary sup|Gamma(jw)| = 1 at each panel's headway, and the paper's two "
               "gain sets. The full study is scenarios/sweeps/gains_headway.yaml.")
    doc.image(ds.figure, "Gain plane (kP, kD) coloured by the worst vehicle's driveability score, with the D-stability "
                         "and string-stability boundaries and the paper's gain sets")
    rows = []
    for f in ds.findings:
        both = f["both_fraction"]
        rows.append([f["headway_s"], f["kp_1ps2"], f["kd_1ps"], f["worst_driveability_score"],
                     f["string_stable_fraction"], f["collided_cases"],
                     "n/a" if math.isnan(both) else f"{100 * both:.0f} %"])
    doc.table(["headway_s", "best kp_1ps2", "best kd_1ps", "best worst_driveability_score",
               "string-stable share of the grid", "collided cases", "relaxed D-stable set also string stable"], rows)
    f06 = next((f for f in ds.findings if abs(f["headway_s"] - 0.6) < 1e-9), None)
    text = []
    if f06 is not None:
        sub = ds.table[ds.table[H] == 0.6]
        edge = [name for name, col, val in (("kP", KP, f06["kp_1ps2"]), ("kD", KD, f06["kd_1ps"]))
                if val == sub[col].max()]
        hit = sub[sub["collided"].fillna(False).astype(bool)]
        pairs = ", ".join(f"({a:.3g}, {b:.3g})" for a, b in zip(hit[KP], hit[KD]))
        text.append(f"At h = 0.6 s the best worst-vehicle driveability in the plane is "
                    f"{f06['worst_driveability_score']:.2f} at kP {f06['kp_1ps2']:.3g} 1/s^2, kD {f06['kd_1ps']:.3g} 1/s"
                    + (f" (the window's largest {' and '.join(edge)}: the optimum may lie beyond it)" if edge else "")
                    + f"; {f06['collided_cases']} of {f06['cases']} gain pairs collide"
                    + (f" (kP, kD: {pairs})." if pairs else "."))
        if paper_scores:
            text.append("The paper's own scenarios at 1 ms: " + "; ".join(f"{k} {v:.2f}" for k, v in paper_scores.items())
                        + ".")
        both = f06["both_fraction"]
        text.append("No gains are both D-stable under the relaxed bound and string stable at h = 0.6 s."
                    if both == 0 else f"{100 * both:.0f} % of the relaxed D-stable set is string stable at h = 0.6 s."
                    if not math.isnan(both) else "The relaxed D-stable set is empty in this window.")
    for f in ds.findings:
        if f is f06 or math.isnan(f["both_fraction"]):
            continue
        text.append(f"At h = {f['headway_s']:g} s, {100 * f['both_fraction']:.0f} % of the relaxed D-stable set is "
                    f"string stable, and the best score is {f['worst_driveability_score']:.2f}.")
    doc.para(" ".join(text))


__all__ = ["REPORT_SWEEP", "DesignSpace", "design_space", "write_section"]
