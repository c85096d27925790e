"""The paper's claims about Figures 5-21 (issue item 6), run on the packaged scenarios.

Where a claim is not reproduced, the test asserts what we get and says why, instead of loosening
the claim. Jerk is reported in both conventions: m/s^3 and the paper's apparent one, the change of
acceleration per millisecond (its "1.685x10^-3 m/s^3" for Fig. 14 only makes sense as m/s^2 per
ms, i.e. 1.685 m/s^3). Our numbers (filtered feedforward, 1 ms):

==========  =====================================  ==========================================
figure      paper                                  ours
==========  =====================================  ==========================================
5 (ramp,    some follower > 15 m/s^2, oscillations peak |a| 4.4, 5.9, 9.0, 18.4, 44.0 m/s^2
h 0.3, orig) growing                                 (vehicles 1-5): holds
6 (smooth,  within +2/-2.5 m/s^2, last vehicle      last vehicle: 49 sign changes vs 6 for
h 0.3, orig) oscillates                              vehicle 1: holds; peaks 1.7 .. 4.1 m/s^2:
                                                     only vehicles 1-2 stay within +2/-2.5
7 (ramp,    a slightly above 3 m/s^2, jerk close    3.30 .. 3.64 m/s^2: holds; peak jerk
h 0.6, orig) to 4e-3                                 4.51e-3 per ms (+13 %)
9 (smooth,  max 2 m/s^2, peak jerk 0.95e-3          1.71 m/s^2: holds; 0.54e-3 per ms: the
h 0.6, orig)                                         lead's own 0.51e-3 (not reproduced)
14 (ramp,   within +-4 m/s^2, overshoot then        3.4 .. 4.7 m/s^2, undershoot -0.4 .. -2.3:
h 0.6, new)  undershoot, peak jerk 1.685e-3          overshoot/undershoot hold, the last two
                                                     exceed 4; peak jerk 2.85e-3 per ms
16 (smooth, up to +2.3 m/s^2, -0.5 m/s^2 stopping,  1.78 .. 2.18 m/s^2 (holds within 10 %),
h 0.6, new)  peak jerk 0.5e-3                        -2.2 stopping (not: see test), 0.59e-3
new < orig  lower peak jerk on ramp, smooth, US06   ramp 2.85e-3 < 4.51e-3 holds; US06 2.74e-3
jerk                                                 < 3.54e-3 holds; smooth 0.59e-3 vs 0.54e-3
                                                     does NOT hold
20/21       first 60 s of US06: 2.5e-3 vs 1.01e-3   3.54e-3 vs 2.74e-3: direction holds,
                                                     ratio 1.29 against the paper's 2.48
smooth <    lower peak jerk than the ramp for       holds for every vehicle, both gain sets
ramp        every vehicle
==========  =====================================  ==========================================

Which feedforward (issue item 6): `test_only_filtered_feedforward_reproduces_figs_5_and_7` runs
Figs 5 and 7 with each option. ``ideal`` (Naus et al.) cancels the lag and makes the convoy
string stable at h = 0.3 s already: no follower exceeds 4.2 m/s^2 in Fig. 5 (paper: > 15), and its
Fig. 7 peaks do not exceed the lead's 3 m/s^2 (paper: slightly above). ``none`` (plain ACC, which
the paper's CACC is not) overshoots by up to 37 % in Fig. 7 and lets the new-gain convoy collide
(min gap -12.7 m in Fig. 14). Only ``filtered`` (Ploeg et al., F = 1/(h s + 1)) gives both
figures' behaviour, so it is the default.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import pytest

from platoon import Controller, Platoon, load_scenario, simulate


@lru_cache(maxsize=None)
def run(name: str):
    scen = load_scenario(name)
    store = not name.startswith(("fig18", "fig19"))
    return scen, scen.simulate(store=store)


def peaks(name: str, key: str) -> np.ndarray:
    return np.array([s[key] for s in run(name)[1].summary()])


def sign_changes(a: np.ndarray, threshold: float = 0.1) -> int:
    """Sign changes of a with hysteresis: |a| must exceed threshold [m/s^2] on each side."""
    big = a[np.abs(a) > threshold]
    return int(np.count_nonzero(np.diff(np.sign(big)) != 0))


# ------------------------------------------------------------------------------------------------
def test_default_feedforward_is_filtered():
    assert Controller(1.0, 1.0, 0.6).feedforward == "filtered"
    assert all(c.feedforward == "filtered" for c in run("fig07")[0].platoon.controllers)


def test_fig05_ramp_h03_original_exceeds_15_and_oscillations_grow():
    pa = peaks("fig05", "peak_abs_accel_mps2")
    assert pa.max() > 15.0
    assert np.all(np.diff(pa) > 0)  # grows along the convoy
    assert run("fig05")[1].string_amplification > 5.0
    np.testing.assert_allclose(pa, [4.42, 5.94, 9.05, 18.39, 44.02], rtol=0.005)  # ours, for the report


def test_fig06_smooth_h03_original_last_vehicle_oscillates():
    res = run("fig06")[1]
    changes = [sign_changes(res.a[i]) for i in range(res.n_vehicles)]
    assert changes[-1] >= 4 * changes[0] and changes[-1] >= 20
    assert np.all(np.diff(changes) >= 0)
    # Gap: the paper says all accelerations stay within +2 / -2.5 m/s^2; ours do for vehicles 1-2
    # only (the convoy is string unstable at h = 0.3 s, so the last vehicles exceed it).
    pa, pd = peaks("fig06", "peak_accel_mps2"), peaks("fig06", "peak_decel_mps2")
    assert np.all(pa[:2] <= 2.0) and np.all(pd[:2] <= 2.5)
    assert pa[-1] == pytest.approx(4.13, abs=0.01)


def test_fig07_ramp_h06_original_slightly_above_lead_accel():
    scen, res = run("fig07")
    lead = scen.profile.peak_accel
    assert lead == pytest.approx(3.0)
    pa = peaks("fig07", "peak_accel_mps2")
    assert np.all(pa > lead) and np.all(pa < 1.25 * lead)
    # "jerk values closer to 4x10^-3": ours 4.51e-3 m/s^2 per ms (vehicle 1), 13 % above
    pj = peaks("fig07", "peak_jerk_mps2_per_ms")
    assert pj.max() == pytest.approx(4.0e-3, rel=0.15)
    assert pj.max() == pytest.approx(4.51e-3, rel=0.01)
    np.testing.assert_allclose(peaks("fig07", "peak_jerk_mps3"), pj * 1e3)


def test_fig09_smooth_h06_original():
    res = run("fig09")[1]
    assert peaks("fig09", "peak_accel_mps2").max() <= 2.0  # "reach a maximum of 2 m/s^2"
    assert all(sign_changes(res.a[i]) <= 2 for i in range(res.n_vehicles))  # no oscillation at h 0.6
    # Gap: the paper's peak jerk "about 0.95x10^-3" is not reproduced. Our followers feel the
    # lead's own cubic jerk 6 vmax / T_r^2 = 0.51 m/s^3 (T_r = 1.5 vmax / 1.72 = 13.4 s) barely
    # amplified; 0.95e-3 would need a rise of 10 s (peak 2.3 m/s^2), which Table 2's 60.26 s excludes.
    lead_jerk = 6 * 15.4 / (1.5 * 15.4 / 1.72) ** 2
    pj = peaks("fig09", "peak_jerk_mps2_per_ms")
    assert pj.max() == pytest.approx(0.54e-3, rel=0.02)
    assert np.all(pj >= 0.98 * lead_jerk * 1e-3) and np.all(pj < 1.1 * lead_jerk * 1e-3)


def test_fig14_ramp_h06_new_overshoot_then_undershoot():
    scen, res = run("fig14")
    t_rise = 15.4 / 3.0
    cruise = (res.t > t_rise + 0.05) & (res.t < scen.profile.meta["travel_time_exact_s"] - t_rise)
    for i in range(res.n_vehicles):
        assert res.a[i].max() > 3.0                 # overshoot of the lead's 3 m/s^2
        assert res.a[i][cruise].min() < -0.3        # then undershoot while the lead cruises
    pa = peaks("fig14", "peak_abs_accel_mps2")
    # "in the range +-4 m/s^2": vehicles 1-3 are; 4 and 5 reach 4.40 and 4.74 (gap, amplification
    # of the new gains' slower loop along the convoy)
    assert np.all(pa[:3] <= 4.06) and pa[-1] == pytest.approx(4.74, abs=0.01)
    assert not res.collided.any()
    # Peak jerk: paper 1.685e-3, ours 2.85e-3 per ms (vehicle 1). The filtered feedforward's
    # response to the ramp's acceleration step (3 m/s^2 / h through 1/(h s + 1)) sets it and does
    # not depend on the gains, so the D-stability gains lower it less than the paper found.
    pj = peaks("fig14", "peak_jerk_mps2_per_ms")
    assert pj.max() == pytest.approx(2.85e-3, rel=0.01)


def test_fig16_smooth_h06_new():
    pa = peaks("fig16", "peak_accel_mps2")
    assert pa.max() == pytest.approx(2.3, rel=0.10)  # "increases smoothly to +2.3 m/s^2"
    # Gap: "reduces to -0.5 m/s^2 during the stopping phase" cannot hold for a profile that stops
    # within Table 2's 60.26 s (a cubic fall at 0.5 m/s^2 alone takes 46 s); ours brakes as it
    # accelerates: -1.78 .. -2.18 m/s^2.
    pd = peaks("fig16", "peak_decel_mps2")
    np.testing.assert_allclose(pd, pa, rtol=0.01)
    pj = peaks("fig16", "peak_jerk_mps2_per_ms")
    assert pj.max() == pytest.approx(0.5e-3, rel=0.2)  # paper 0.5e-3: ours 0.59e-3


def test_new_gains_lower_peak_jerk_than_original():
    assert peaks("fig14", "peak_jerk_mps2_per_ms").max() < peaks("fig07", "peak_jerk_mps2_per_ms").max()   # ramp
    assert peaks("fig19", "peak_jerk_mps2_per_ms").max() < peaks("fig18", "peak_jerk_mps2_per_ms").max()   # US06
    assert peaks("fig21", "peak_jerk_mps2_per_ms").max() < peaks("fig20", "peak_jerk_mps2_per_ms").max()   # US06 0-60 s
    # Gap, smooth profile: ours is 9 % HIGHER with the new gains (0.59e-3 vs 0.54e-3 per ms); the
    # paper reports 0.5e-3 vs 0.95e-3. On this gentle profile both convoys follow the lead's own
    # jerk and the new gains' weaker damping of spacing errors amplifies it slightly.
    new, orig = peaks("fig16", "peak_jerk_mps2_per_ms").max(), peaks("fig09", "peak_jerk_mps2_per_ms").max()
    assert new > orig and new / orig == pytest.approx(1.09, abs=0.02)


def test_fig20_21_us06_first_60s():
    orig = peaks("fig20", "peak_jerk_mps2_per_ms").max()
    new = peaks("fig21", "peak_jerk_mps2_per_ms").max()
    assert run("fig20")[0].profile.duration == pytest.approx(60.0)
    # paper: 2.5e-3 (original) vs 1.01e-3 (new), ratio 2.48; ours 3.54e-3 vs 2.74e-3, ratio 1.29.
    # Our US06 lead itself has a peak jerk of 3.40 m/s^3 (profiles.cycles' smoothed 1 ms grid), so
    # followers' jerk is bounded below by the cycle; the paper's own interpolation of US06 is unknown.
    assert orig == pytest.approx(3.54e-3, rel=0.02) and new == pytest.approx(2.74e-3, rel=0.02)
    assert orig / new > 1.2
    np.testing.assert_allclose(peaks("fig20", "peak_jerk_mps2_per_ms"), peaks("fig18", "peak_jerk_mps2_per_ms")[:5], rtol=0.2)


def test_smooth_lower_peak_jerk_than_ramp_for_every_vehicle():
    assert np.all(peaks("fig09", "peak_jerk_mps3") < peaks("fig07", "peak_jerk_mps3"))
    assert np.all(peaks("fig16", "peak_jerk_mps3") < peaks("fig14", "peak_jerk_mps3"))
    assert np.all(peaks("fig06", "peak_jerk_mps3") < peaks("fig05", "peak_jerk_mps3"))


def test_only_filtered_feedforward_reproduces_figs_5_and_7():
    ramp = run("fig05")[0].profile
    results = {}
    for ff in ("none", "filtered", "ideal"):
        h03 = simulate(ramp, Platoon.uniform(5, controller=Controller.original(0.3, ff)), store=False)
        h06 = simulate(ramp, Platoon.uniform(5, controller=Controller.original(0.6, ff)), store=False)
        fig5 = max(s["peak_abs_accel_mps2"] for s in h03.summary()) > 15.0
        pa7 = np.array([s["peak_accel_mps2"] for s in h06.summary()])
        fig7 = bool(np.all(pa7 > 3.0) and np.all(pa7 < 3.75))
        results[ff] = (fig5, fig7)
    assert results == {"none": (True, False), "filtered": (True, True), "ideal": (False, False)}


def test_no_feedforward_lets_the_new_gain_convoy_collide():
    res = simulate(run("fig14")[0].profile, Platoon.uniform(5, controller=Controller.new(0.6, "none")), store=False)
    assert res.collided.any()
