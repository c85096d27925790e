"""The paper-reproduction report: one call runs the paper's study and writes Markdown + HTML.

`build_report(out)` simulates every packaged paper scenario (fig05 ... fig21), scores every
vehicle, checks every claim of the paper (`evaluation.claims`), draws the figures (time series,
spider plots, US06 windows, the D-stability region and pole map when `platoon.design` exists,
the Pareto front of travel time against convoy driveability, the design space of the gains and
headway: a packaged sweep, `evaluation.sweep.report`) and writes::

    out/index.md, out/index.html   the report (self-contained: the PNGs sit beside it)
    out/claims.json                every claim with our number, the paper's and the verdict
    out/driveability.csv           one row per scenario and vehicle, every measure and score
    out/pareto.csv                 the Pareto points
    out/design_space.csv           the design-space sweep (scenarios/sweeps/report_gains.yaml), one row per case
    out/*.png                      the figures

into a temporary folder beside `out`, renamed into place at the end (`profiles.fileio.atomic_dir`).
Nothing in the files depends on the clock or the machine, so the same inputs give the same bytes.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import profiles
from profiles import atomic_write_text
from profiles.defaults import FRONT_POINTS
from profiles.fileio import atomic_dir
from profiles.output import format_value, to_json

from . import claims as cl
from . import figures
from .compare import MARKDOWN_COLUMNS, ScenarioResult, compare, csv_text
from .document import Document
from .driveability import PAPER_MEASURES
from .pareto import CONVOY_JMAX, DEFAULT_JMAX, ParetoPoint, dominating_smooth, pareto_study
from .scoring import MEASURES, Limits, default_limits

#: The paper's scenario set, in figure order.
PAPER_SCENARIOS = ("fig05", "fig06", "fig07", "fig09", "fig14", "fig16", "fig18", "fig19", "fig20", "fig21")
#: Scenarios whose spider plot the paper shows (Figs 8, 10, 15, 17 belong to fig07, fig09, fig14, fig16).
SPIDER_OF = {"fig07": "Fig. 8", "fig09": "Fig. 10", "fig14": "Fig. 15", "fig16": "Fig. 17"}
#: Bases of the Pareto section: the default (new gains) and the original gains.
PARETO_BASES = (("fig16", "new gains (kP 0.1609, kD 0.6575), h = 0.6 s"),
                ("fig09", "original gains (kP 4, kD 2), h = 0.6 s"))


@dataclass(frozen=True)
class ReportResult:
    """What a report run produced: the folder, the claims and the number that hold."""

    out: Path
    claims: tuple[cl.Claim, ...]
    n_hold: int
    n_fail: int
    n_na: int


def _stderr(msg: str) -> None:
    print(f"evaluation report: {msg}", file=sys.stderr, flush=True)


def table2() -> list[dict[str, Any]]:
    """Table 2 of the paper beside our travel times over 720 m at 15.4 m/s [s] (`profiles.table2`)."""
    return profiles.table2()


# ---------------------------------------------------------------------------------------- sections
def _design(progress: Callable[[str], None]) -> Any | None:
    try:
        from platoon.design import run_design
    except ImportError:
        return None
    progress("D-stability region of the PD gains (platoon.design)")
    return run_design()


def _design_figures(design: Any, tmp: Path) -> list[tuple[str, str]]:
    from platoon.design.plots import pole_figure, region_figure
    from profiles.plotting import save_figure

    save_figure(region_figure(design), tmp / "dstability_region.png")
    save_figure(pole_figure(design), tmp / "dstability_poles.png")
    return [("dstability_region.png", "Fig. 12 analogue: D-stable set of (kP, kD), boundaries labelled with ticks "
                                      "on their admissible side, gains marked"),
            ("dstability_poles.png", "Fig. 13 analogue: closed-loop poles of the paper's new gains and the D-region")]


def _claims_table(doc: Document, items: list[cl.Claim]) -> None:
    doc.table(["ref", "claim", "paper", "ours", "criterion", "holds", "note"],
              [[c.ref, c.claim, c.paper, c.ours, c.criterion, cl.verdict(c.holds), c.note] for c in items])


def _pareto_table(doc: Document, pts: list[ParetoPoint]) -> None:
    cols = ["label", "travel_time_s", "last_arrival_time_s", "worst_driveability_score", "worst_peak_jerk_mps3",
            "worst_peak_jerk_mps2_per_ms", "worst_vdv_mps175", "peak_abs_accel_mps2", "dominated"]
    recs = sorted((p.as_dict() for p in pts), key=lambda r: r["travel_time_s"])
    doc.table(cols, [[r[c] for c in cols] for r in recs])


@dataclass(frozen=True)
class _Study:
    """What the report's sections are written from: the study's results, claims and figure names."""

    limits: Limits
    results: dict[str, ScenarioResult]
    table2: list[dict[str, Any]]
    claims: list[cl.Claim]
    design: Any
    design_figures: list[tuple[str, str]]
    pareto_runs: list[tuple[str, str, list[ParetoPoint]]]
    design_space: Any = None

    @property
    def n_hold(self) -> int:
        return sum(c.holds is True for c in self.claims)

    @property
    def n_fail(self) -> int:
        return sum(c.holds is False for c in self.claims)

    @property
    def n_na(self) -> int:
        return sum(c.holds is None for c in self.claims)


def _trouble(res: ScenarioResult) -> str:
    """Where the scenario's vehicles reverse, collide or diverge (the linear model lets a vehicle
    that overshoots its stop drive backwards: `platoon.model`)."""
    rows = res.rows
    parts = []
    rev = [r for r in rows if r["reversed"]]
    if rev:
        parts.append("vehicles driving backwards (the paper's linear model; standstill: hold prevents it): "
                     + ", ".join(f"{r['vehicle']} (min speed {r['min_speed_mps']:.2f} m/s)" for r in rev))
    for flag, what in (("collided", "collided (every score 0)"), ("diverged", "diverged (every score 0)")):
        hit = [str(r["vehicle"]) for r in rows if r[flag]]
        if hit:
            parts.append(f"vehicles {what}: {', '.join(hit)}")
    return ("; ".join(parts) + ".") if parts else "No vehicle reverses, collides or diverges."


def _files(doc: Document, st: "_Study") -> None:
    """Links to the tables this report wrote beside itself."""
    doc.heading("Files")
    doc.links([("claims.json", "claims.json: every claim with our number, the paper's and the verdict"),
               ("driveability.csv", "driveability.csv: one row per scenario and vehicle, every measure and score"),
               ("pareto.csv", "pareto.csv: the points of both travel-time / driveability fronts"),
               *([("design_space.csv", "design_space.csv: the design-space sweep, one row per gain pair and headway")]
                 if st.design_space is not None else []),
               ("index.md", "index.md: this report in Markdown")])


def _intro(doc: Document, st: "_Study") -> None:
    """Provenance, the convoy and the summary of the verdicts."""
    doc.para("Generated by `evaluation report` of the convoy-driveability toolkit. Every number below is "
             "computed by this run from the scenario files under scenarios/ (one per paper figure) and the "
             f"scoring limits in {st.limits.origin}. Convoy model, lead and feedforward: see platoon.model; "
             "measure definitions: evaluation.driveability; claim criteria: evaluation.claims.")
    base = st.results["fig09"].scenario.platoon
    ctl = base.controllers[0]
    veh = base.vehicles[0]
    doc.bullets([
        "Reproduce: pip install . && evaluation report --out report",
        f"Convoy: {base.n} vehicles behind a '{base.lead}' lead; per vehicle L {veh.length:g} m, r "
        f"{veh.standstill_gap:g} m, tau {veh.lag:g} s, phi {veh.delay:g} s (Table 1); feedforward "
        f"'{ctl.feedforward}'; time step {st.results['fig09'].scenario.dt:g} s.",
        "Gains: original kP 4, kD 2; new kP 0.1609, kD 0.6575; headway 0.3 s (Figs 5-6) or 0.6 s."])
    doc.heading("Summary")
    doc.bullets([f"{len(st.claims)} claims checked: {st.n_hold} hold, {st.n_fail} do not, {st.n_na} not testable "
                 "(see the claims table).",
                 "Jerk is reported in m/s^3 and, for comparison with the paper, in its convention: peak jerk "
                 "times 1 ms, in m/s^2 per ms (= m/s^3 x 0.001): the paper's jerk figures (4e-3, 1.685e-3, "
                 "0.95e-3, 0.5e-3, 2.5e-3, 1.01e-3) are of that size.",
                 "Scores: 0 (worst) - 10 (best), linear between the limits of the limits file, clipped; a "
                 "vehicle's driveability score is the mean over the paper's six measures."])



def _table2_and_claims(doc: Document, st: "_Study") -> None:
    """Table 2 beside ours, and every claim of the paper checked."""
    doc.heading("Table 2: travel time over 720 m at 15.4 m/s")
    doc.table(["profile", "paper_time_s", "travel_time_s", "difference_pct"],
              [[r["profile"], r["paper_time_s"], r["travel_time_s"], r["difference_pct"]] for r in st.table2])
    doc.para("Our step takes D/vmax exactly; the paper's 46.1582 s is shorter than any motion under the "
             "speed limit allows. Our ramp and smooth profiles share a peak acceleration of "
             f"{profiles.PAPER_PEAK_ACCEL} m/s^2, derived from the ramp's time (so the ramp row is not a test); "
             "the smooth row then agrees to about 0.1 % (profiles.analytic).")

    doc.heading("The paper's claims")
    doc.para(f"Each criterion names its rule: {cl.BOUND} a bound the paper states as a bound is met exactly; "
             f"{cl.APPROXIMATE} a number it states approximately holds within +-{cl.APPROX:.0%}; {cl.EXACT_RULE} "
             f"Table 2's times within +-{cl.EXACT:.1%}; {cl.QUALITATIVE} a statement without a number uses the "
             "measurable stand-in in the criterion column ('satisfactory': every vehicle scores >= 5).")
    _claims_table(doc, st.claims)



def _scenarios(doc: Document, st: "_Study") -> None:
    """One section per scenario (figures, rows), and US06 original against new gains."""
    doc.heading("Scenarios")
    for name, res in st.results.items():
        desc = getattr(res.scenario, "description", "") or name
        doc.heading(f"{name}: {desc}", 3)
        s = res.summary
        doc.para(f"string amplification (peak |a| last / first) {format_value(s['string_amplification'])}; min gap "
                 f"{format_value(s['min_gap_m'])} m; min time gap {format_value(s['min_time_gap_s'])} s; collision: "
                 f"{'yes' if s['collided'] else 'no'}; worst vehicle {s['worst_vehicle']} (score "
                 f"{s['worst_driveability_score']:.2f}). " + _trouble(res))
        doc.image(f"{name}_series.png", f"{name}: position, speed, acceleration and jerk of every vehicle")
        ref = SPIDER_OF.get(name)
        doc.image(f"{name}_spider.png", f"{name}: spider plot of the six scores per vehicle"
                  + (f" (paper {ref})" if ref else ""))
        doc.table(list(MARKDOWN_COLUMNS[1:]), [[r.get(c) for c in MARKDOWN_COLUMNS[1:]] for r in res.rows])

    doc.heading("US06: original against new gains")
    doc.image("us06_whole.png", "US06 whole cycle (paper Figs 18-19)")
    doc.image("us06_first60.png", "US06 first 60 s (paper Figs 20-21)")
    us_rows = []
    for name in ("fig18", "fig19", "fig20", "fig21"):
        s = st.results[name].summary
        us_rows.append([name, s["worst_peak_jerk_mps3"], s["worst_peak_jerk_mps2_per_ms"],
                        s["worst_vdv_mps175"], s["peak_abs_accel_mps2"], s["worst_driveability_score"]])
    doc.table(["scenario", "worst_peak_jerk_mps3", "worst_peak_jerk_mps2_per_ms", "worst_vdv_mps175",
               "peak_abs_accel_mps2", "worst_driveability_score"], us_rows)



def _design_and_pareto(doc: Document, st: "_Study") -> None:
    """The D-stability design, and the travel-time / driveability fronts."""
    doc.heading("D-stability design of the gains (paper Figs 11-13)")
    if st.design is None:
        doc.para("Skipped: platoon.design is not available in this installation.")
    else:
        d = st.design.to_dict()
        doc.para(f"D-region: sigma {st.design.region.spec.sigma:g} 1/s, zeta {st.design.region.spec.zeta:g}, "
                 f"omega_max {st.design.region.spec.omega_max:g} rad/s; loop {d['model']['loop']}, Pade order "
                 f"{d['model']['pade_order']}. D-stable set empty: {d['region']['empty']}. Recommended gains "
                 + (f"kP {st.design.recommended.kp:.4g}, kD {st.design.recommended.kd:.4g} ({st.design.recommended_criterion})."
                    if st.design.recommended is not None else "none."))
        for src, alt in st.design_figures:
            doc.image(src, alt)

    doc.heading("Which lead profile is best for the convoy? Travel time against driveability")
    doc.para("Every profile of an optimised front (profiles.optimal: minimum integral of jerk^2 for each "
             f"travel time, |a| <= 2.5 m/s^2, |j| <= {DEFAULT_JMAX} m/s^3), one optimised profile at the "
             "smooth profile's travel time, one convoy-aware optimum within that travel time "
             "(evaluation.convoy_optimal: minimum worst-follower peak jerk, the convoy's jerk being linear in "
             f"the lead's, |j_lead| <= {CONVOY_JMAX} m/s^3), and the paper's step, ramp and smooth profiles, "
             "each driven "
             "through the same five-vehicle convoy. A point is dominated when another has no longer lead "
             "travel time, no higher worst-vehicle peak jerk and no higher worst-vehicle VDV, and is better "
             "in one. Why this front: evaluation.pareto.")
    for base, label, pts in st.pareto_runs:
        doc.heading(f"Convoy of {base}: {label}", 3)
        doc.image(f"pareto_{base}.png", f"Pareto front, convoy of {base}")
        _pareto_table(doc, pts)
        dom = dominating_smooth(pts)
        doc.para(("Optimised profiles that dominate the smooth profile: " + ", ".join(p.label for p in dom) + ".")
                 if dom else "No optimised profile dominates the smooth profile behind this convoy "
                 "(see evaluation.pareto for why).")



def _design_space(doc: Document, st: "_Study") -> None:
    """The gain plane of the packaged sweep (`evaluation.sweep.report`)."""
    if st.design_space is None:
        return
    from .sweep.report import write_section

    paper = {f"{name} ({label})": st.results[name].summary["worst_driveability_score"]
             for name, label in (("fig16", "new gains, h 0.6 s"), ("fig09", "original gains, h 0.6 s"))
             if name in st.results}
    write_section(doc, st.design_space, paper)


def _measures(doc: Document, st: "_Study") -> None:
    """The measures and the scoring limits."""
    doc.heading("Measures")
    doc.bullets([
        "response time [s]: from the lead's start until the vehicle's acceleration first reaches 0.5 m/s^2.",
        "initial bump [m/s^3]: mean gradient of the first rise, from the lead's start to 90 % of the first "
        "acceleration peak (higher is better: the paper ties it to a quick start).",
        "kick [m/s^2]: drop from the maximum acceleration to the first trough after it (the lowest acceleration "
        "before it rises again by more than 0.05 m/s^2, the event ending at rest).",
        "stumble [m/s^2]: drop from the first acceleration peak to the first trough after it (equals the kick "
        "when the first peak is the maximum); sign reversals beyond +-0.1 m/s^2 count the shuffle.",
        "peak jerk [m/s^3] and the paper's form of it [m/s^2 per ms]; VDV [m/s^1.75], eq. (4), 1-32 Hz band.",
        "Definitions and the reasoning behind them: evaluation.driveability."])
    doc.heading("Scoring limits")
    doc.table(["measure", "unit", "best (10)", "worst (0)", "source"],
              [[lim.measure, MEASURES[lim.measure][0], lim.best, lim.worst, lim.source] for lim in st.limits.limits])
    doc.para("Spider axes: " + ", ".join(MEASURES[m][1] for m in PAPER_MEASURES) + ".")



def build_report(out: str | Path = "report", limits: Limits | None = None, *, pareto_points: int = FRONT_POINTS,
                 progress: Callable[[str], None] | None = _stderr, self_contained: bool = False) -> ReportResult:
    """Run the paper's study and write the report folder (module notes).

    Parameters
    ----------
    out : path
        Destination folder; replaced as a whole at the end of a successful run.
    limits : Limits, optional
        Scoring limits; default the packaged ones.
    pareto_points : int
        Points of each optimised front.
    progress : callable, optional
        Receives one line per step (default: stderr); None for silence.
    self_contained : bool
        Embed every figure in index.html (data URIs), so the one file can be mailed or moved
        alone; the PNGs are still written beside it.
    """
    say = progress or (lambda _m: None)
    limits = limits or default_limits()
    t_start = time.perf_counter()
    out = Path(out)
    with atomic_dir(out) as tmp:
        results: dict[str, ScenarioResult] = {
            r.name: r for r in compare(PAPER_SCENARIOS, limits, progress=say)}
        doc = Document("Convoy driveability: a reproduction of Tamilarasan & Guvenc (SAE 2017-01-0111)")
        t2 = table2()
        all_claims: list[cl.Claim] = cl.table2_claims(t2) + cl.scenario_claims(results)

        # ---------------------------------------------------------------- figures per scenario
        say("figures: time series and spider plots")
        for name, res in results.items():
            desc = getattr(res.scenario, "description", "") or name
            figures.time_series(res.response, f"{name}: {desc}", tmp / f"{name}_series.png")
            figures.spider(list(res.rows), f"{name}: driveability scores per vehicle", tmp / f"{name}_spider.png")
        figures.us06_windows({"original gains (fig18)": results["fig18"].response,
                              "new gains (fig19)": results["fig19"].response},
                             tmp / "us06_whole.png", "US06, whole cycle: acceleration and jerk of every vehicle")
        figures.us06_windows({"original gains (fig20)": results["fig20"].response,
                              "new gains (fig21)": results["fig21"].response},
                             tmp / "us06_first60.png", "US06, first 60 s (paper Figs 20-21)", t_max=60.0)

        # ---------------------------------------------------------------- D-stability
        design = _design(say)
        design_figs: list[tuple[str, str]] = []
        if design is not None:
            all_claims += cl.stability_claims(design)
            design_figs = _design_figures(design, tmp)

        # ---------------------------------------------------------------- Pareto
        pareto_runs: list[tuple[str, str, list[ParetoPoint]]] = []
        for base, label in PARETO_BASES:
            say(f"Pareto front behind {label}")
            pts = pareto_study(points=pareto_points, base=base, limits=limits, progress=say)
            pareto_runs.append((base, label, pts))
            figures.pareto([p.as_dict() for p in pts], tmp / f"pareto_{base}.png",
                           f"Lead travel time against convoy driveability, convoy of {base}: {label}")
        for base, _label, pts in pareto_runs:
            all_claims += cl.pareto_claims(pts, base)

        # ---------------------------------------------------------------- design space (a sweep)
        say("design space: the gain plane at two headways (evaluation sweep report_gains)")
        from .sweep.report import design_space

        space = design_space(tmp, limits, design, progress=say)

        st = _Study(limits, results, t2, all_claims, design, design_figs, pareto_runs, space)
        say("writing the report")
        for section in (_intro, _table2_and_claims, _scenarios, _design_and_pareto, _design_space, _measures, _files):
            section(doc, st)
        atomic_write_text(tmp / "index.md", doc.markdown())
        atomic_write_text(tmp / "index.html", doc.html(embed_from=tmp if self_contained else None))
        atomic_write_text(tmp / "claims.json", to_json([c.as_dict() for c in all_claims], indent=1) + "\n")
        rows = [row for res in results.values() for row in res.rows]
        atomic_write_text(tmp / "driveability.csv", csv_text(rows))
        prow = [{"base": base, **p.as_dict()} for base, _, pts in pareto_runs for p in pts]
        atomic_write_text(tmp / "pareto.csv", csv_text(prow))
    say(f"wrote {out}/index.html and {out}/index.md in {time.perf_counter() - t_start:.1f} s "
        f"({st.n_hold} claims hold, {st.n_fail} do not, {st.n_na} n/a)")
    return ReportResult(out, tuple(all_claims), st.n_hold, st.n_fail, st.n_na)


__all__ = ["PAPER_SCENARIOS", "ReportResult", "table2", "build_report"]
