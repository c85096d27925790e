"""Claim criteria: one rule per kind of statement, named in every criterion (stub results, no simulation)."""

from types import SimpleNamespace

import numpy as np
import pytest

from evaluation import claims as cl
from evaluation.scoring import score_key

RULES = (cl.BOUND, cl.APPROXIMATE, cl.EXACT_RULE, cl.QUALITATIVE)
SCENARIOS = ("fig05", "fig06", "fig07", "fig09", "fig14", "fig16", "fig18", "fig19", "fig20", "fig21")


def stub(amax=3.3, amin=-3.0, lead_amax=3.0, score=7.0, jerk=4.0, n=5):
    """A ScenarioResult stand-in: rows with every key the claims read, and a response with traces."""
    t = np.linspace(0.0, 60.0, 601)
    lead = np.where(t < 5, lead_amax, np.where((t > 40) & (t < 45), -lead_amax, 0.0))
    acc = np.tile(lead, (n, 1))
    acc[:, 10] = amax
    acc[:, 450] = amin
    acc[:, 100] = -0.2                                         # an undershoot while the lead cruises
    keys = ("response_time_s", "initial_bump_mps3", "kick_mps2", "stumble_mps2", "peak_jerk_mps3", "vdv_mps175")
    rows = tuple({"vehicle": i + 1, "peak_abs_accel_mps2": abs(amin) + i, "sign_reversals": 3, "stumble_mps2": 1.0 + i,
                  "peak_jerk_mps3": jerk, "peak_jerk_mps2_per_ms": jerk * 1e-3,
                  **{score_key(m): score for m in keys}} for i in range(n))
    resp = SimpleNamespace(a=acc, lead=SimpleNamespace(a=lead))
    return SimpleNamespace(rows=rows, response=resp, summary={"string_amplification": 1.5})


def test_every_criterion_names_its_rule():
    results = {name: stub() for name in SCENARIOS}
    got = cl.scenario_claims(results)
    got += cl.table2_claims([{"profile": p, "paper_time_s": 50.0, "travel_time_s": 50.1} for p in ("step", "ramp", "smooth")])
    assert len(got) >= 27
    for c in got:
        assert c.criterion.startswith(RULES), c.criterion


def test_fig14_range_is_an_approximate_number_not_a_bound():
    # 4.74 m/s^2 breaks |a| <= 4 but is within +-25 % of 4: the approximate rule holds
    c = next(c for c in cl.scenario_claims({"fig14": stub(amax=4.74, amin=-4.6)}) if "+-4" in c.claim)
    assert c.criterion.startswith(cl.APPROXIMATE) and c.holds is True
    c = next(c for c in cl.scenario_claims({"fig14": stub(amax=5.2, amin=-4.0)}) if "+-4" in c.claim)
    assert c.holds is False
    c = next(c for c in cl.scenario_claims({"fig14": stub(amax=4.0, amin=-2.0, lead_amax=2.0)}) if "+-4" in c.claim)
    assert c.holds is False                                    # the swing below is not "about 4"


def test_bounds_stay_bounds():
    c = next(c for c in cl.scenario_claims({"fig06": stub(amax=2.01, amin=-1.0)}) if "within +2" in c.claim)
    assert c.criterion.startswith(cl.BOUND) and c.holds is False      # 2.01 > 2: no tolerance on a bound


def test_approx_rule_edges():
    assert cl._approx(1.25, 1.0) and cl._approx(0.75, 1.0) and not cl._approx(1.26, 1.0)
    assert cl._approx(-0.6, -0.5) and not cl._approx(0.5, -0.5)


@pytest.mark.parametrize("score,holds", [(5.0, True), (9.0, True), (4.99, False)])
def test_fig8_satisfactory_is_every_vehicle_at_mid_scale(score, holds):
    c = next(c for c in cl.scenario_claims({"fig07": stub(score=score)}) if "satisfactory" in c.claim)
    assert c.ref == "Fig. 8" and c.criterion.startswith(cl.QUALITATIVE) and c.holds is holds
    if not holds:
        assert "jerk" in c.note and "VDV" in c.note and "kick" in c.note and "response time" in c.note
