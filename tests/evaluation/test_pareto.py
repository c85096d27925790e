"""`evaluation.pareto`: dominance, and whether an optimised lead profile beats the paper's smooth one.

The claim under test (issue: "at least one optimised profile must dominate the smooth profile":
no longer travel time, lower worst-vehicle peak jerk and VDV). Behind the original gains the
lead-only jerk^2 optimum already dominates. Behind the new gains (the default base) no lead-only
optimum does (the test documents that gap with the numbers, see the notes of `evaluation.pareto`
for why), and the convoy-aware optimum (`evaluation.convoy_optimal`) does.
"""

import pytest

from evaluation import pareto as P

POINTS = 4  # a short front: the claim rests on the point solved at the smooth profile's travel time


def pt(t, j, v, label="p"):
    return {"label": label, "travel_time_s": t, "worst_peak_jerk_mps3": j, "worst_vdv_mps175": v}


def test_dominance_by_hand():
    a, b, c, d = pt(60, 0.5, 0.01), pt(60, 0.6, 0.02), pt(55, 1.0, 0.05), pt(60, 0.5, 0.01)
    assert P.dominates(a, b) and not P.dominates(b, a)
    assert not P.dominates(a, c) and not P.dominates(c, a)        # trade-off: both survive
    assert not P.dominates(a, d)                                   # equal: neither dominates
    assert P.mark_dominated([a, b, c]) == [False, True, False]
    assert P.strictly_dominates(pt(60.001, 0.4, 0.01), b)          # within one grid step counts as equal time
    assert not P.strictly_dominates(pt(60, 0.6, 0.01), b)          # peak jerk must be strictly lower


@pytest.fixture(scope="module")
def original():
    return P.pareto_study(points=POINTS, base="fig09")


@pytest.fixture(scope="module")
def new():
    return P.pareto_study(points=POINTS)


def test_structure(new):
    kinds = [p.kind for p in new]
    assert kinds[-3:] == ["step", "ramp", "smooth"] and kinds.count("optimal") == POINTS + 1
    assert kinds.count("convoy-optimal") == 1
    recs = [p.as_dict() for p in new]
    for r in recs:
        assert {"label", "travel_time_s", "worst_peak_jerk_mps3", "worst_vdv_mps175", "worst_driveability_score", "dominated"} <= set(r)
    # Step is the fastest possible and therefore never dominated; the front's every member respects its limits.
    assert not next(r for r in recs if r["label"] == "step")["dominated"]
    for p in new:
        if p.kind == "optimal":
            assert p.profile.peak_accel <= P.DEFAULT_AMAX + 1e-6
            assert p.profile.peak_jerk <= P.DEFAULT_JMAX + 1e-6
        if p.kind == "convoy-optimal":
            assert p.profile.peak_accel <= P.DEFAULT_AMAX + 1e-6
            assert p.profile.peak_jerk <= P.CONVOY_JMAX + 1e-6


def test_an_optimised_profile_dominates_smooth_behind_the_original_gains(original):
    dom = P.dominating_smooth(original)
    assert dom, "no optimised profile dominates the smooth profile behind the original gains"
    smooth = next(p for p in original if p.kind == "smooth").as_dict()
    best = dom[0].as_dict()
    assert best["travel_time_s"] <= smooth["travel_time_s"] + P.TIME_TOLERANCE
    # Measured: 0.485 vs 0.539 m/s^3 and 0.0139 vs 0.0199 m/s^1.75 (jerk^2 optimum, |j| <= 0.4, at 60.18 s).
    assert best["worst_peak_jerk_mps3"] < 0.95 * smooth["worst_peak_jerk_mps3"]
    assert best["worst_vdv_mps175"] < 0.8 * smooth["worst_vdv_mps175"]


def test_lead_only_gap_behind_the_new_gains_is_documented(new):
    """Behind the new gains no LEAD-ONLY optimum dominates smooth: lower VDV, but higher peak jerk."""
    lead_only = [p for p in P.dominating_smooth(new) if p.kind == "optimal"]
    assert lead_only == []
    smooth = next(p for p in new if p.kind == "smooth").as_dict()
    at = next(p for p in new if "at smooth" in p.label and p.kind == "optimal").as_dict()
    assert abs(at["travel_time_s"] - smooth["travel_time_s"]) <= P.TIME_TOLERANCE
    assert at["worst_vdv_mps175"] < smooth["worst_vdv_mps175"]                       # measured 0.0118 vs 0.0136
    assert at["worst_peak_jerk_mps3"] > smooth["worst_peak_jerk_mps3"]  # measured 0.626 vs 0.589 m/s^3
    # The cause: the new-gain convoy amplifies the optimised profile's sustained jerk along the string.
    rows = next(p for p in new if "at smooth" in p.label and p.kind == "optimal").rows
    jerks = [r["peak_jerk_mps3"] for r in rows]
    assert all(b > a for a, b in zip(jerks, jerks[1:]))
    assert jerks[-1] / P.DEFAULT_JMAX > 1.4


def test_convoy_aware_optimum_dominates_smooth_behind_the_new_gains(new):
    """The issue's claim behind the default base: the convoy-aware optimum dominates smooth."""
    dom = P.dominating_smooth(new)
    assert [p.kind for p in dom] == ["convoy-optimal"]
    smooth = next(p for p in new if p.kind == "smooth")
    best = dom[0].as_dict()
    # measured: 60.00 vs 60.18 s, worst peak jerk 0.497 vs 0.589 m/s^3, worst VDV 0.0127 vs 0.0136 m/s^1.75
    assert best["travel_time_s"] <= smooth.as_dict()["travel_time_s"]
    assert best["worst_peak_jerk_mps3"] < 0.9 * smooth.as_dict()["worst_peak_jerk_mps3"]
    assert best["worst_vdv_mps175"] < smooth.as_dict()["worst_vdv_mps175"]
    assert smooth.dominated and not dom[0].dominated


def test_no_convoy_point_on_request():
    pts = P.pareto_study(points=2, convoy_aware=False)
    assert all(p.kind != "convoy-optimal" for p in pts)


def test_bad_points():
    with pytest.raises(ValueError, match="points"):
        P.pareto_study(points=1)


def test_a_jerk_limit_the_user_sets_also_bounds_the_convoy_aware_lead():
    """--jmax given: every optimised lead, the convoy-aware one included, respects it (the
    convoy-aware default cap is CONVOY_JMAX = 0.5, above this limit)."""
    pts = P.pareto_study(points=2, max_jerk=0.45, convoy_max_jerk=0.45)
    conv = [p for p in pts if p.kind == "convoy-optimal"]
    assert len(conv) == 1 and 0.45 - 1e-3 <= conv[0].profile.peak_jerk <= 0.45 + 1e-6
    assert conv[0].as_dict()["lead_peak_jerk_mps3"] == conv[0].profile.peak_jerk
    assert all(p.profile.peak_jerk <= 0.45 + 1e-6 for p in pts if p.kind in P.OPTIMISED_KINDS)


def test_behind_ten_vehicles_the_cap_binds_and_the_cli_says_so(capsys):
    """A new user's case: behind a 10-vehicle stop-and-go convoy (fig16 with --set
    platoon.vehicles=10) the convoy-optimal lead with the default cap |j| <= 0.5 m/s^3 does not
    dominate the smooth profile (measured: peak jerk 0.738 < 0.789 m/s^3 but VDV 0.01837 > 0.01829
    m/s^1.75). The command must say that the lead's jerk cap binds and that a larger --jmax may
    help; and with the cap at 0.7 the convoy-optimal lead does dominate."""
    import platoon
    from evaluation.cli import main
    from evaluation.convoy_optimal import convoy_optimal_front
    from profiles.limits import ProfileLimits

    code = main(["pareto", "--points", "2", "--convoy-points", "0", "--set", "platoon.vehicles=10", "--verbose"])
    out, err = capsys.readouterr()
    assert code == 0
    note = next(line for line in out.splitlines() if line.startswith("note: convoy-optimal lead"))
    assert "does not dominate smooth" in note and "jerk cap (0.5 m/s^3)" in note and "binds" in note
    assert "a larger --jmax may lower the followers' jerk" in note
    assert "binds at the optimum" in err  # said on stderr as the study runs (progress: --verbose off a terminal)
    assert "optimised profiles dominating the smooth profile: none" in out
    smooth = next(line for line in out.splitlines() if line.startswith("| smooth |")).split(" | ")
    pj_smooth, vdv_smooth = float(smooth[4]), float(smooth[6])
    ten = platoon.load_scenario("fig16", overrides=["platoon.vehicles=10"]).platoon
    wider = convoy_optimal_front(720.0, ProfileLimits(15.4, 2.5, 2.5, 0.7), ten, [60.18])[0]
    assert wider.travel_time_s <= 60.18
    # measured: 0.683 m/s^3 and 0.01666 m/s^1.75 against the smooth profile's 0.789 and 0.01829
    assert wider.worst_peak_jerk_mps3 < pj_smooth and wider.worst_vdv_mps175 < vdv_smooth


def test_the_convoy_aware_front_in_the_study():
    """convoy_points: the front's points are in the study (kind convoy-front), judged on the same
    simulated measures as every other point, and `convoy_notes` says where the cap binds."""
    pts = P.pareto_study(points=2, convoy_aware=False, convoy_points=3)
    front = [p for p in pts if p.kind == "convoy-front"]
    assert len(front) == 3
    times = [p.profile.travel_time for p in front]
    assert times == sorted(times) and times[-1] <= P.CONVOY_FRONT_SPAN * times[0] + 1e-9
    for p in front:
        rec = p.as_dict()
        assert rec["qp_worst_peak_jerk_mps3"] <= rec["worst_peak_jerk_mps3"] + 1e-9
        assert rec["lead_jerk_cap_mps3"] == P.CONVOY_JMAX and isinstance(rec["lead_jerk_cap_active"], bool)
        assert p.profile.peak_jerk <= P.CONVOY_JMAX + 1e-6
    assert all(p.as_dict()["qp_worst_peak_jerk_mps3"] is None for p in pts if p.kind not in P.CONVOY_KINDS)
    notes = P.convoy_notes(pts)
    assert len(notes) == 1 and notes[0].startswith("convoy-aware front: the lead's jerk cap (0.5 m/s^3) binds")
    # the longest convoy-aware lead beats the longest lead-only one on the convoy's jerk
    lead_only = max((p for p in pts if p.kind == "optimal"), key=lambda p: p.profile.travel_time).as_dict()
    assert front[-1].as_dict()["worst_peak_jerk_mps3"] < lead_only["worst_peak_jerk_mps3"]
    with pytest.raises(ValueError, match="convoy_points"):
        P.pareto_study(points=2, convoy_points=-1)
