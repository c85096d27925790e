"""Every checkable claim of the paper, with our number beside the paper's and whether it holds.

Tamilarasan & Guvenc (2017) state their results in the text around Figures 5-21 and in Table 2.
`paper_claims` turns each statement into a criterion on our simulation of the same scenario
(``scenarios/figNN.yaml``) and reports our number, the paper's and the verdict.

One rule per kind of statement; every ``criterion`` starts with the name of the rule it uses:

``[bound]``
    A bound the paper states as a bound ("higher than 15 m/s^2", "within the acceptable range
    of +2 m/s^2 and -2.5 m/s^2") holds when ours meets it exactly.
``[approx. +-25 %]``
    Every other number the paper gives for its simulated convoy is approximate for us, whether
    it writes "about", "closer to", "in the range of", "slightly higher than", or reads a value
    off its figure ("increases to +2.3 m/s^2", "maximum jerk 1.685e-3"): it comes from a
    simulation we reproduce, not copy. It holds when ours lies within +-25 % of it (`APPROX`);
    a statement with a direction ("slightly higher than 3") also needs the direction. The
    paper's jerk figures are compared in its per-sample convention (peak jerk times 1 ms, in
    m/s^2 per ms: ``peak_jerk_mps2_per_ms``), both conventions shown.
``[exact +-0.5 %]``
    A number that follows from the profile's kinematics alone (Table 2's travel times) holds
    within +-0.5 % (`EXACT`): our profiles are computed, not simulated.
``[qualitative]``
    A statement without a number ("oscillations grow along the convoy", "satisfactory",
    "very close to the boundary") gets a measurable stand-in named in the criterion (e.g. the
    string amplification of peak |a| exceeds 1). "Satisfactory" is a score of at least
    `SATISFACTORY` = 5 (the mid-scale, where ``evaluation/data/limits.yaml`` puts a value the
    literature calls acceptable) for every vehicle.

A claim that cannot be evaluated (its input missing) has ``holds = None``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np

from profiles.output import format_value

from .compare import ScenarioResult
from .scoring import score_key

#: Relative tolerance of an approximate number [-] (rule ``[approx. +-25 %]``).
APPROX = 0.25
#: Relative tolerance of a number that follows from kinematics alone [-] (rule ``[exact +-0.5 %]``).
EXACT = 0.005
#: Lowest 0-10 score that counts as "satisfactory" [-] (rule ``[qualitative]``; mid-scale).
SATISFACTORY = 5.0
BOUND, APPROXIMATE, EXACT_RULE, QUALITATIVE = "[bound]", "[approx. +-25 %]", "[exact +-0.5 %]", "[qualitative]"


@dataclass(frozen=True)
class Claim:
    """One claim: where the paper makes it, what it says, its number, ours, the test and the verdict."""

    ref: str
    claim: str
    paper: str
    ours: str
    criterion: str
    holds: bool | None
    note: str = ""

    def as_dict(self) -> dict[str, Any]:
        return {"ref": self.ref, "claim": self.claim, "paper": self.paper, "ours": self.ours,
                "criterion": self.criterion, "holds": self.holds, "note": self.note}


def verdict(holds: bool | None) -> str:
    """'yes', 'no' or 'n/a'."""
    return "n/a" if holds is None else ("yes" if holds else "no")


def _f(x: float, digits: int = 4) -> str:
    return format_value(float(x), digits)


def _approx(ours: float, paper: float) -> bool:
    """Rule ``[approx. +-25 %]``: ours within +-`APPROX` of the paper's number (relative)."""
    return abs(ours / paper - 1.0) <= APPROX


class _Res:
    """Accessors on a dict of ScenarioResult by scenario name."""

    def __init__(self, results: Mapping[str, ScenarioResult]):
        self.r = results

    def has(self, *names: str) -> bool:
        return all(n in self.r for n in names)

    def col(self, name: str, key: str) -> list[float]:
        return [float(row[key]) for row in self.r[name].rows]

    def amax(self, name: str) -> float:
        return float(np.max(self.r[name].response.a))

    def amin(self, name: str) -> float:
        return float(np.min(self.r[name].response.a))

    def lead_amax(self, name: str) -> float:
        return float(np.max(self.r[name].response.lead.a))

    def jps(self, name: str) -> float:
        """Worst vehicle's peak jerk in the paper's convention [m/s^2 per ms] (peak jerk times 1 ms)."""
        return max(self.col(name, "peak_jerk_mps2_per_ms"))

    def j(self, name: str) -> float:
        """Worst vehicle's peak jerk [m/s^3]."""
        return max(self.col(name, "peak_jerk_mps3"))

    def mean_score(self, name: str, measure: str) -> float:
        return float(np.mean(self.col(name, score_key(measure))))

    def cruise_min(self, name: str) -> float:
        """Lowest follower acceleration while the lead cruises (after its rise, before it brakes) [m/s^2]."""
        la = np.asarray(self.r[name].response.lead.a)
        pos = np.flatnonzero(la > 1e-9)
        neg = np.flatnonzero(la < -1e-9)
        if pos.size == 0 or neg.size == 0:
            return math.nan
        after = np.flatnonzero(la[pos[0]:] <= 1e-9)
        start = pos[0] + (int(after[0]) if after.size else 0)
        stop = int(neg[0])
        if stop <= start:
            return math.nan
        return float(np.min(self.r[name].response.a[:, start:stop]))

    def amp(self, name: str) -> float:
        return float(self.r[name].summary["string_amplification"])


def _jerk_text(res: _Res, name: str) -> str:
    return f"{res.jps(name):.3g} m/s^2 per ms ({res.j(name):.3g} m/s^3)"


def table2_claims(table2: Sequence[Mapping[str, Any]]) -> list[Claim]:
    """Table 2 travel times (paper beside ours)."""
    out = []
    for row in table2:
        paper, ours = row["paper_time_s"], row["travel_time_s"]
        rel = ours / paper - 1
        if row["profile"] == "ramp":
            out.append(Claim("Table 2", "ramp profile covers 720 m in 55.7001 s", _f(paper, 6), _f(ours, 6),
                             f"{EXACT_RULE} |ours/paper - 1| <= 0.5 %", None,
                             "not a test: our ramp's acceleration (1.72 m/s^2) is derived from this time "
                             "(profiles.analytic); the text's 3 m/s^2 gives 51.89 s"))
        elif row["profile"] == "step":
            out.append(Claim("Table 2", "step profile covers 720 m in 46.1582 s", _f(paper, 6), _f(ours, 6),
                             f"{EXACT_RULE} |ours/paper - 1| <= 0.5 %", abs(rel) <= EXACT,
                             f"{rel:+.2%}: no motion under 15.4 m/s covers 720 m in less than D/vmax = 46.753 s"))
        else:
            out.append(Claim("Table 2", "smooth profile covers 720 m in 60.2573 s", _f(paper, 6), _f(ours, 6),
                             f"{EXACT_RULE} |ours/paper - 1| <= 0.5 %", abs(rel) <= EXACT,
                             f"{rel:+.2%}; a check, not a fit: same peak acceleration as the ramp"))
    return out


#: The measures Fig. 8's text calls "satisfactory" for the ramp with the original gains.
SATISFACTORY_FIG8 = ("peak_jerk_mps3", "vdv_mps175", "kick_mps2", "response_time_s")


def _satisfactory(R: _Res, name: str) -> Claim:
    """Fig. 8: "the jerk, Vibration dose values, kick and responses time are satisfactory for the
    convoy": every vehicle's score [0-10] on each of the four is at least `SATISFACTORY`."""
    low = {m: min(R.col(name, score_key(m))) for m in SATISFACTORY_FIG8}
    short = {"peak_jerk_mps3": "jerk", "vdv_mps175": "VDV", "kick_mps2": "kick", "response_time_s": "response time"}
    failing = [short[m] for m, v in low.items() if v < SATISFACTORY]
    return Claim(
        "Fig. 8", "ramp, original gains: jerk, VDV, kick and response time are satisfactory for the convoy",
        "satisfactory", "lowest score over the vehicles: " + "; ".join(f"{short[m]} {v:.2f}" for m, v in low.items()),
        f"{QUALITATIVE} every vehicle scores >= {SATISFACTORY:g} (mid-scale, limits.yaml) on each of the four",
        not failing, ("below: " + ", ".join(failing)) if failing else "")


def scenario_claims(results: Mapping[str, ScenarioResult]) -> list[Claim]:
    """The claims of the text around Figures 5-21 (scenarios fig05 ... fig21)."""
    R = _Res(results)
    C: list[Claim] = []

    def add(names: tuple[str, ...], build) -> None:
        if R.has(*names):
            C.append(build())

    # ------------------------------------------------------------ h = 0.3 s, original gains
    add(("fig05",), lambda: Claim(
        "Fig. 5", "ramp, h = 0.3 s, original gains: acceleration above 15 m/s^2 for one of the followers",
        "> 15 m/s^2", f"{max(R.col('fig05', 'peak_abs_accel_mps2')):.3g} m/s^2 (vehicle "
        f"{int(np.argmax(R.col('fig05', 'peak_abs_accel_mps2'))) + 1})",
        f"{BOUND} max peak |a| over followers > 15 m/s^2", max(R.col("fig05", "peak_abs_accel_mps2")) > 15))
    add(("fig05",), lambda: Claim(
        "Fig. 5", "ramp, h = 0.3 s, original gains: significant oscillations in the convoy",
        "oscillations grow", f"string amplification {R.amp('fig05'):.3g}; sign reversals of a per vehicle "
        + ", ".join(str(int(x)) for x in R.col("fig05", "sign_reversals")),
        f"{QUALITATIVE} peak |a| of last / first > 1", R.amp("fig05") > 1))
    add(("fig06",), lambda: Claim(
        "Fig. 6", "smooth, h = 0.3 s, original gains: accelerations within +2 m/s^2 and -2.5 m/s^2",
        "[-2.5, +2] m/s^2", f"[{R.amin('fig06'):.3g}, {R.amax('fig06'):.3g}] m/s^2",
        f"{BOUND} min a >= -2.5 and max a <= 2 m/s^2", R.amin("fig06") >= -2.5 and R.amax("fig06") <= 2.0,
        "ours: the last vehicles oscillate so strongly that the bound is broken"))
    add(("fig06",), lambda: Claim(
        "Fig. 6", "smooth, h = 0.3 s, original gains: the acceleration of the last vehicle oscillates",
        "last vehicle oscillates", f"sign reversals of a: vehicle 1 {int(R.col('fig06', 'sign_reversals')[0])}, "
        f"last {int(R.col('fig06', 'sign_reversals')[-1])}",
        f"{QUALITATIVE} last vehicle's reversals (|a| > 0.1 m/s^2) > 1 (the trip's intended one)",
        R.col("fig06", "sign_reversals")[-1] > 1))
    # ------------------------------------------------------------ h = 0.6 s, original gains
    add(("fig07",), lambda: Claim(
        "Fig. 7", "ramp, h = 0.6 s, original gains: accelerations slightly above the lead's own",
        "slightly above 3 m/s^2 (lead ramp 3 m/s^2)",
        f"{R.amax('fig07'):.3g} m/s^2 = {R.amax('fig07') / R.lead_amax('fig07'):.3g} x the lead's {R.lead_amax('fig07'):.3g}",
        f"{APPROXIMATE} 1 < max a / lead's peak a <= 1 + 25 %", 1 < R.amax("fig07") / R.lead_amax("fig07") <= 1 + APPROX,
        f"the scenario's ramp accelerates at {R.lead_amax('fig07'):.3g} m/s^2"))
    add(("fig07",), lambda: Claim(
        "Fig. 7", "ramp, h = 0.6 s, original gains: jerk close to 4e-3 'm/s^3'", "4e-3",
        _jerk_text(R, "fig07"), f"{APPROXIMATE} peak (per ms) within +-25 %", _approx(R.jps("fig07"), 4e-3)))
    add(("fig07",), lambda: Claim(
        "Fig. 8", "ramp, original gains: the bump gets poorer along the convoy",
        "decreasing with position", "bump scores " + ", ".join(f"{x:.2f}" for x in R.col("fig07", "score_initial_bump")),
        f"{QUALITATIVE} score non-increasing from vehicle 1 to 5",
        bool(np.all(np.diff(R.col("fig07", "score_initial_bump")) <= 1e-12))))
    add(("fig07",), lambda: Claim(
        "Fig. 8", "ramp, original gains: stumble highest for the first vehicle, lower further back",
        "highest for vehicle 1", "stumble " + ", ".join(f"{x:.3g}" for x in R.col("fig07", "stumble_mps2")) + " m/s^2",
        f"{QUALITATIVE} vehicle 1 has the largest stumble", int(np.argmax(R.col("fig07", "stumble_mps2"))) == 0,
        "ours grows along the convoy: each follower overshoots more than its predecessor"))
    add(("fig07",), lambda: _satisfactory(R, "fig07"))
    add(("fig07", "fig09"), lambda: Claim(
        "Fig. 9", "smooth, h = 0.6 s, original gains: accelerations lower than the ramp's, at most about 2 m/s^2",
        "max about 2 m/s^2", f"{R.amax('fig09'):.3g} m/s^2 (ramp {R.amax('fig07'):.3g})",
        f"{QUALITATIVE} max a < ramp's, and {APPROXIMATE} max a within +-25 % of 2", R.amax("fig09") < R.amax("fig07") and _approx(R.amax("fig09"), 2.0)))
    add(("fig09",), lambda: Claim(
        "Fig. 9", "smooth, h = 0.6 s, original gains: peak jerk about 0.95e-3 'm/s^3'", "0.95e-3",
        _jerk_text(R, "fig09"), f"{APPROXIMATE} peak (per ms) within +-25 %", _approx(R.jps("fig09"), 0.95e-3)))
    add(("fig07", "fig09"), lambda: Claim(
        "Fig. 10", "smooth vs ramp, original gains: kick and stumble improve",
        "better", f"mean kick score {R.mean_score('fig09', 'kick_mps2'):.2f} vs {R.mean_score('fig07', 'kick_mps2'):.2f}; "
        f"stumble {R.mean_score('fig09', 'stumble_mps2'):.2f} vs {R.mean_score('fig07', 'stumble_mps2'):.2f}",
        f"{QUALITATIVE} mean scores of smooth > ramp for both",
        R.mean_score("fig09", "kick_mps2") > R.mean_score("fig07", "kick_mps2")
        and R.mean_score("fig09", "stumble_mps2") > R.mean_score("fig07", "stumble_mps2")))
    add(("fig07", "fig09"), lambda: Claim(
        "Fig. 10", "smooth vs ramp, original gains: response time and bump scores lower",
        "lower", f"response {R.mean_score('fig09', 'response_time_s'):.2f} vs {R.mean_score('fig07', 'response_time_s'):.2f}; "
        f"bump {R.mean_score('fig09', 'initial_bump_mps3'):.2f} vs {R.mean_score('fig07', 'initial_bump_mps3'):.2f}",
        f"{QUALITATIVE} mean scores of smooth < ramp for both",
        R.mean_score("fig09", "response_time_s") < R.mean_score("fig07", "response_time_s")
        and R.mean_score("fig09", "initial_bump_mps3") < R.mean_score("fig07", "initial_bump_mps3")))
    # ------------------------------------------------------------ new gains
    add(("fig14",), lambda: Claim(
        "Fig. 14", "ramp, new gains: acceleration in the range of +-4 m/s^2", "+-4 m/s^2",
        f"[{R.amin('fig14'):.3g}, {R.amax('fig14'):.3g}] m/s^2",
        f"{APPROXIMATE} max a and -min a each within +-25 % of 4 m/s^2",
        _approx(R.amax("fig14"), 4.0) and _approx(-R.amin("fig14"), 4.0),
        "'in the range of' gives the size of the swing, not a limit (the paper calls the ramp 'still aggressive' "
        "beside the comfortable +-2.5 m/s^2), so the approximate rule applies"))
    add(("fig14",), lambda: Claim(
        "Fig. 14", "ramp, new gains: an overshoot followed by an undershoot in the accelerations",
        "overshoot, then undershoot",
        f"max a {R.amax('fig14'):.3g} vs lead {R.lead_amax('fig14'):.3g} m/s^2; lowest a while the lead cruises "
        f"{R.cruise_min('fig14'):.3g} m/s^2",
        f"{QUALITATIVE} max a > lead's peak a, and some follower's a < -0.05 m/s^2 while the lead cruises",
        R.amax("fig14") > R.lead_amax("fig14") and R.cruise_min("fig14") < -0.05))
    add(("fig14",), lambda: Claim(
        "Fig. 14", "ramp, new gains: maximum jerk 1.685e-3 'm/s^3'", "1.685e-3", _jerk_text(R, "fig14"),
        f"{APPROXIMATE} peak (per ms) within +-25 %", _approx(R.jps("fig14"), 1.685e-3)))
    add(("fig07", "fig14"), lambda: Claim(
        "Fig. 14", "ramp: new gains give significantly lower jerk than the original gains",
        "1.685e-3 vs ~4e-3 (ratio 0.42)", f"{R.jps('fig14'):.3g} vs {R.jps('fig07'):.3g} (ratio {R.jps('fig14') / R.jps('fig07'):.2f})",
        f"{QUALITATIVE} worst peak jerk new < original", R.jps("fig14") < R.jps("fig07")))
    add(("fig07", "fig14"), lambda: Claim(
        "Fig. 15", "ramp: response time and bump improve with the new gains",
        "better", f"response {R.mean_score('fig14', 'response_time_s'):.2f} vs {R.mean_score('fig07', 'response_time_s'):.2f}; "
        f"bump {R.mean_score('fig14', 'initial_bump_mps3'):.2f} vs {R.mean_score('fig07', 'initial_bump_mps3'):.2f}",
        f"{QUALITATIVE} mean scores new > original for both",
        R.mean_score("fig14", "response_time_s") > R.mean_score("fig07", "response_time_s")
        and R.mean_score("fig14", "initial_bump_mps3") > R.mean_score("fig07", "initial_bump_mps3"),
        "ours: the slower new gains start the convoy later"))
    add(("fig16",), lambda: Claim(
        "Fig. 16", "smooth, new gains: acceleration rises to +2.3 m/s^2", "+2.3 m/s^2", f"{R.amax('fig16'):.3g} m/s^2",
        f"{APPROXIMATE} max a within +-25 %", _approx(R.amax("fig16"), 2.3)))
    add(("fig16",), lambda: Claim(
        "Fig. 16", "smooth, new gains: acceleration reduces to -0.5 m/s^2 while stopping", "-0.5 m/s^2",
        f"{R.amin('fig16'):.3g} m/s^2", f"{APPROXIMATE} min a within +-25 %", _approx(R.amin("fig16"), -0.5),
        "our smooth profile brakes as it accelerates (1.72 m/s^2, symmetric as Table 2 implies)"))
    add(("fig16",), lambda: Claim(
        "Fig. 16", "smooth, new gains: maximum jerk 0.5e-3 'm/s^3'", "0.5e-3", _jerk_text(R, "fig16"),
        f"{APPROXIMATE} peak (per ms) within +-25 %", _approx(R.jps("fig16"), 0.5e-3)))
    add(("fig09", "fig14", "fig16"), lambda: Claim(
        "Fig. 16", "smooth, new gains: jerk significantly lower than ramp (new) and than smooth (original)",
        "lower than both", f"{R.jps('fig16'):.3g} vs ramp new {R.jps('fig14'):.3g}, smooth original {R.jps('fig09'):.3g}",
        f"{QUALITATIVE} worst peak jerk lower than both", R.jps("fig16") < R.jps("fig14") and R.jps("fig16") < R.jps("fig09")))
    add(("fig14", "fig16"), lambda: Claim(
        "Fig. 17", "smooth vs ramp, new gains: kick, jerk, stumble and VDV better",
        "better", "; ".join(f"{m.split('_')[0]} {R.mean_score('fig16', m):.2f} vs {R.mean_score('fig14', m):.2f}"
                            for m in ("kick_mps2", "peak_jerk_mps3", "stumble_mps2", "vdv_mps175")),
        f"{QUALITATIVE} mean scores smooth > ramp for all four",
        all(R.mean_score("fig16", m) > R.mean_score("fig14", m)
            for m in ("kick_mps2", "peak_jerk_mps3", "stumble_mps2", "vdv_mps175"))))
    add(("fig07", "fig09", "fig14", "fig16"), lambda: Claim(
        "Fig. 17", "smooth, new gains: bump score lower than the other profiles'",
        "lowest", "mean bump scores " + ", ".join(f"{n} {R.mean_score(n, 'initial_bump_mps3'):.2f}"
                                                  for n in ("fig16", "fig14", "fig09", "fig07")),
        f"{QUALITATIVE} fig16 lowest", R.mean_score("fig16", "initial_bump_mps3")
        < min(R.mean_score(n, "initial_bump_mps3") for n in ("fig14", "fig09", "fig07"))))
    # ------------------------------------------------------------ US06
    add(("fig18", "fig19"), lambda: Claim(
        "Figs 18-19", "US06, whole cycle: jerk reduced significantly with the new gains", "reduced",
        f"{R.jps('fig19'):.3g} vs {R.jps('fig18'):.3g} (ratio {R.jps('fig19') / R.jps('fig18'):.2f})",
        f"{QUALITATIVE} worst peak jerk new / original < 0.8", R.jps("fig19") / R.jps("fig18") < 0.8))
    add(("fig20",), lambda: Claim(
        "Fig. 20", "US06, first 60 s, original gains: peak jerk 2.5e-3 'm/s^3'", "2.5e-3", _jerk_text(R, "fig20"),
        f"{APPROXIMATE} peak (per ms) within +-25 %", _approx(R.jps("fig20"), 2.5e-3)))
    add(("fig21",), lambda: Claim(
        "Fig. 21", "US06, first 60 s, new gains: peak jerk 1.01e-3 'm/s^3'", "1.01e-3", _jerk_text(R, "fig21"),
        f"{APPROXIMATE} peak (per ms) within +-25 %", _approx(R.jps("fig21"), 1.01e-3)))
    add(("fig20", "fig21"), lambda: Claim(
        "Figs 20-21", "US06, first 60 s: the new gains lower the peak jerk", "ratio 0.40",
        f"ratio {R.jps('fig21') / R.jps('fig20'):.2f}", f"{QUALITATIVE} new < original", R.jps("fig21") < R.jps("fig20")))
    # ------------------------------------------------------------ conclusions
    add(("fig07", "fig09", "fig14", "fig16"), lambda: Claim(
        "Conclusions", "a smooth lead profile gives lower peak jerk than the ramp, for every vehicle",
        "smoother is better", "per vehicle smooth/ramp jerk ratio, original: "
        + ", ".join(f"{s / r:.2f}" for s, r in zip(R.col("fig09", "peak_jerk_mps3"), R.col("fig07", "peak_jerk_mps3")))
        + "; new: " + ", ".join(f"{s / r:.2f}" for s, r in zip(R.col("fig16", "peak_jerk_mps3"), R.col("fig14", "peak_jerk_mps3"))),
        f"{QUALITATIVE} every ratio < 1",
        all(s < r for s, r in zip(R.col("fig09", "peak_jerk_mps3"), R.col("fig07", "peak_jerk_mps3")))
        and all(s < r for s, r in zip(R.col("fig16", "peak_jerk_mps3"), R.col("fig14", "peak_jerk_mps3")))))
    return C


def stability_claims(design: Any) -> list[Claim]:
    """Figs 12-13: the paper's new gains and the D-stable region (from `platoon.design.run_design`)."""
    paper = design.paper
    m = paper.margins
    spec = design.region.spec
    poles = ", ".join(f"{p.real:.4g}{p.imag:+.4g}j" if abs(p.imag) > 1e-12 else f"{p.real:.4g}" for p in paper.poles)
    real = sorted((float(p.real) for p in paper.poles if abs(p.imag) <= 1e-9), reverse=True)
    d_sigma = min(abs(r + spec.sigma) for r in real) / spec.sigma if real else math.inf
    d_omega = min(abs(abs(r) - spec.omega_max) for r in real) / spec.omega_max if real else math.inf
    return [
        Claim("Figs 12-13", "the new gains (kP 0.1609, kD 0.6575) lie in the D-stable region "
              f"(sigma {spec.sigma:g}, zeta {spec.zeta:g}, omega_max {spec.omega_max:g})",
              "all poles inside", f"poles {poles}; inside: {paper.inside}; region empty: {design.region.empty}",
              f"{QUALITATIVE} every pole of the design polynomial in D", bool(paper.inside),
              f"min damping {m['min_damping']:.4f} (bound {spec.zeta:g}), largest |s| {m['max_modulus_radps']:.4g} "
              f"rad/s (bound {spec.omega_max:g}), settling margin {m['settling_margin_1ps']:.3g} 1/s"),
        Claim("Fig. 13", "the complex pair lies very close to the damping boundary", "close",
              f"damping {m['min_damping']:.4f} vs {spec.zeta:g}", f"{QUALITATIVE} |damping - zeta| < 0.02",
              abs(m["min_damping"] - spec.zeta) < 0.02),
        Claim("Fig. 13", "one real pole near the settling-time boundary, one near the bandwidth boundary", "close",
              f"real poles {', '.join(f'{r:.4g}' for r in real)}: {d_sigma:.0%} of sigma from -sigma, "
              f"{d_omega:.1%} of omega_max from -omega_max",
              f"{QUALITATIVE} each within {APPROX:.0%} of its bound (relative distance)",
              bool(d_sigma <= APPROX and d_omega <= APPROX),
              "the slow real pole is farther from -sigma than the complex pair (whose real part is "
              f"{min(abs(p.real + spec.sigma) for p in paper.poles if abs(p.imag) > 1e-9) / spec.sigma:.0%} of sigma away)"
              if any(abs(p.imag) > 1e-9 for p in paper.poles) else ""),
    ]


def pareto_claims(points: Sequence[Any], base: str) -> list[Claim]:
    """The conclusion 'smoothness costs travel time', tested against an optimised front behind `base`."""
    from .pareto import dominating_smooth

    smooth = next(p for p in points if p.kind == "smooth").as_dict()
    dom = dominating_smooth(points)
    best = min((p.as_dict() for p in dom), key=lambda r: r["worst_peak_jerk_mps3"]) if dom else None
    ours = (f"dominated by '{best['label']}': {best['travel_time_s']:.2f} s vs {smooth['travel_time_s']:.2f} s, worst "
            f"peak jerk {best['worst_peak_jerk_mps3']:.3g} vs {smooth['worst_peak_jerk_mps3']:.3g} m/s^3, worst VDV "
            f"{best['worst_vdv_mps175']:.3g} vs {smooth['worst_vdv_mps175']:.3g} m/s^1.75") if best else (
        f"no optimised profile dominates it (smooth: worst peak jerk {smooth['worst_peak_jerk_mps3']:.3g} m/s^3, "
        f"VDV {smooth['worst_vdv_mps175']:.3g} m/s^1.75)")
    return [Claim(
        "Conclusions", f"convoy of {base}: a smoother lead profile costs travel time (no profile is both as fast as the "
        "smooth one and smoother for the convoy)", "smooth: best driveability, at a travel-time cost", ours,
        f"{QUALITATIVE} no optimised profile has travel time <= smooth's with lower worst peak jerk and lower worst VDV",
        best is None, _dominance_note(points, dom))]


def _dominance_note(points: Sequence[Any], dom: Sequence[Any]) -> str:
    """Which optimiser beats smooth: the lead-only front (profiles.optimal) or the convoy-aware one."""
    lead_only = [p for p in dom if p.kind == "optimal"]
    aware = [p for p in dom if p.kind == "convoy-optimal"]
    tried = any(p.kind == "convoy-optimal" for p in points)
    parts = [f"lead-only optima (profiles.optimal) dominating smooth: {len(lead_only)}"]
    if tried:
        parts.append("convoy-aware optimum (evaluation.convoy_optimal): " + ("dominates" if aware else "does not dominate"))
    return "; ".join(parts)


__all__ = ["Claim", "APPROX", "EXACT", "SATISFACTORY", "verdict", "table2_claims", "scenario_claims", "stability_claims", "pareto_claims"]
