"""Tests of platoon.design.stability: characteristic polynomials, exact delay roots, string stability.

Oracles: python-control (Pade approximant, closed-loop poles, frequency responses built from the
blocks), closed forms written out by hand, the residual of the exact characteristic equation,
and a test-only time-stepping simulation of a 20-vehicle convoy (below) that shares no code with
the library.
"""
from __future__ import annotations

import math

import control
import numpy as np
import pytest
import scipy.linalg

from platoon.design import (DesignError, characteristic_polynomial, exact_roots, follower_stable,
                            min_string_stable_headway, pade_coefficients, string_stability)
from platoon.model import (FEEDFORWARDS, NEW_GAINS, ORIGINAL_GAINS, Controller, PlatoonError, Vehicle,
                           string_transfer, string_transfer_values)

TAU, PHI = 0.5, 0.1
VEH = Vehicle()  # Table 1: lag 0.5 s, delay 0.1 s
NEW = (NEW_GAINS["kp"], NEW_GAINS["kd"])
ORIGINAL = (ORIGINAL_GAINS["kp"], ORIGINAL_GAINS["kd"])


def _gamma(w, kp, kd, h, ff, delay=PHI):
    """Gamma(j w) through the public model function."""
    return string_transfer(1j * np.asarray(w, float), Vehicle(delay=delay), Controller(kp, kd, h, ff))


def _ss(gains, h, ff):
    return string_stability(VEH, Controller(*gains, h, ff))


# ---------------------------------------------------------------------------------------------
# characteristic polynomial
# ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize("order", [1, 2, 3, 5])
def test_pade_matches_python_control(order):
    assert VEH.lag == TAU and VEH.delay == PHI
    num, den = pade_coefficients(PHI, order)
    cn, cd = control.pade(PHI, order)
    s = np.array([0.3j, 2.0 + 1j, -3.0 + 7j, 11j])
    np.testing.assert_allclose(np.polyval(num, s) / np.polyval(den, s), np.polyval(cn, s) / np.polyval(cd, s),
                               rtol=1e-12)


def test_order1_kg_polynomial_closed_form():
    kp, kd = 0.37, 1.9
    p = characteristic_polynomial(VEH, loop="kg").coefficients(kp, kd)
    # (tau phi/2) s^4 + (tau + phi/2) s^3 + (1 - kD phi/2) s^2 + (kD - kP phi/2) s + kP
    expect = [TAU * PHI / 2, TAU + PHI / 2, 1 - kd * PHI / 2, kd - kp * PHI / 2, kp]
    np.testing.assert_allclose(p, expect, rtol=1e-14)


def test_headway_keeps_degree_four_and_adds_terms():
    kp, kd, h = 0.37, 1.9, 0.6
    kg = characteristic_polynomial(VEH, loop="kg").coefficients(kp, kd)
    hkg = characteristic_polynomial(VEH, loop="hkg", headway=h).coefficients(kp, kd)
    assert len(hkg) == len(kg) == 5  # degree 4 either way: H multiplies K P, of degree N + 1 = 2
    # H adds h s K P = h s (kP + kD s)(1 - phi s/2): -h kD phi/2 s^3 + (h kD - h kP phi/2) s^2 + h kP s
    np.testing.assert_allclose(hkg - kg, [0, -h * kd * PHI / 2, h * kd - h * kp * PHI / 2, h * kp, 0], atol=1e-14)


@pytest.mark.parametrize("loop,h,order", [("kg", 0.0, 1), ("kg", 0.0, 3), ("hkg", 0.6, 1), ("hkg", 0.3, 4)])
@pytest.mark.parametrize("gains", [NEW, ORIGINAL])
def test_poles_match_python_control_feedback(loop, h, order, gains):
    kp, kd = gains
    num, den = control.pade(PHI, order)
    G = control.tf([1.0], [TAU, 1.0, 0.0, 0.0]) * control.tf(num, den)
    K = control.tf([kd, kp], [1.0])
    H = control.tf([h, 1.0], [1.0]) if loop == "hkg" else control.tf([1.0], [1.0])
    expect = np.sort_complex(control.feedback(H * K * G, 1).poles())
    got = np.sort_complex(characteristic_polynomial(VEH, loop=loop, headway=h, pade_order=order).roots(kp, kd))
    np.testing.assert_allclose(got, expect, rtol=1e-7, atol=1e-9)


def test_roots_batch_matches_np_roots():
    p = characteristic_polynomial(VEH, loop="hkg", headway=0.6, pade_order=2)
    kp = np.array([0.1, 1.0, 4.0])
    kd = np.array([0.5, 2.0, 2.0])
    batch = p.roots_batch(kp, kd)
    for i in range(3):
        np.testing.assert_allclose(np.sort_complex(batch[i]), np.sort_complex(np.roots(p.coefficients(kp[i], kd[i]))),
                                   rtol=1e-9)


def test_zero_delay_trims_degree():
    p = characteristic_polynomial(Vehicle(delay=0.0), loop="kg")
    assert p.degree == 3  # tau s^3 + s^2 + kD s + kP
    np.testing.assert_allclose(p.coefficients(2.0, 3.0), [TAU, 1.0, 3.0, 2.0])


def test_paper_fig13_fits_kg_loop():
    """Fig. 13 of the paper: a complex pair very close to the damping boundary (zeta = 0.866), one
    real pole close to the settling boundary (-0.5) and one close to the bandwidth boundary (20).
    The 1 + K G loop reproduces that picture; 1 + H K G with the paper's h = 0.6 s does not."""
    kp, kd = NEW
    r = characteristic_polynomial(VEH, loop="kg").roots(kp, kd)
    pair, real = r[np.abs(r.imag) > 1e-9], np.sort(r[np.abs(r.imag) <= 1e-9].real)
    assert len(pair) == 2 and len(real) == 2
    zeta = -pair[0].real / abs(pair[0])
    assert abs(zeta - 0.866) < 0.01  # 0.8602: very close (and, numerically, just outside)
    assert zeta == pytest.approx(0.86022, abs=1e-4)
    assert -0.5 - real[1] == pytest.approx(0.1625, abs=1e-3)  # -0.6625: near the settling boundary
    assert abs(real[0]) == pytest.approx(20.143, abs=1e-3)  # |s| = 20.14: near (just outside) 20
    # The same gains in the follower loop 1 + H K G, h = 0.6 s: the pair leaves Re s <= -0.5 and
    # the damping drops to 0.82; the real poles (-2.22, -18.3) are near no boundary.
    r2 = characteristic_polynomial(VEH, loop="hkg", headway=0.6).roots(kp, kd)
    pair2, real2 = r2[np.abs(r2.imag) > 1e-9], np.sort(r2[np.abs(r2.imag) <= 1e-9].real)
    assert pair2[0].real > -0.5 and -pair2[0].real / abs(pair2[0]) < 0.83
    assert real2[1] < -2.0 and abs(real2[0]) < 18.5


# ---------------------------------------------------------------------------------------------
# exact quasi-polynomial
# ---------------------------------------------------------------------------------------------

def _char_exact(s, kp, kd, h):
    """(1 + H K G) s^2 (tau s + 1) with the true exp(-phi s), relative to its terms' size.

    Cleared of the denominator because kP = 4, kD = 2 put the zero of K on the lag pole s = -2
    (a cancelled, but real, closed-loop mode)."""
    a = s ** 2 * (TAU * s + 1)
    b = (1 + h * s) * (kp + kd * s) * np.exp(-PHI * s)
    return (a + b) / (abs(a) + abs(b) + 1.0)


@pytest.mark.parametrize("loop,h", [("kg", 0.0), ("hkg", 0.6)])
@pytest.mark.parametrize("gains", [NEW, ORIGINAL])
def test_exact_roots_are_roots_and_pade_converges(loop, h, gains):
    kp, kd = gains
    r = exact_roots(VEH, Controller(kp, kd, h), loop=loop, re_min=-60.0, im_max=150.0)
    assert len(r) >= 3
    for s in r:
        assert abs(_char_exact(s, kp, kd, h)) < 1e-10
    # The dominant roots of high-order Pade approximants converge to the exact ones.
    dom = r[:3]
    p8 = characteristic_polynomial(VEH, loop=loop, headway=h, pade_order=8).roots(kp, kd)
    for s in dom:
        assert np.abs(p8 - s).min() < 1e-8
    p1 = characteristic_polynomial(VEH, loop=loop, headway=h, pade_order=1).roots(kp, kd)
    for s in dom:
        assert np.abs(p1 - s).min() < 2e-3  # first order is already close for the slow poles


def test_exact_roots_paper_gains_no_bandwidth_pole():
    """With the true delay, the pole near -20 of the first-order Pade model does not exist: the
    next roots after the dominant three are the delay chain beyond |s| = 90."""
    r = exact_roots(VEH, Controller.new(), loop="kg", re_min=-120.0, im_max=200.0)
    assert len(r[np.abs(r) < 80]) == 3
    assert np.abs(r[3:]).min() > 90


def test_original_gains_unstable_without_headway():
    # 1 + K G with kP = 4, kD = 2 has a right-half-plane pair; the follower loop with h = 0.3 s is stable.
    r = exact_roots(VEH, Controller.original(0.3), loop="kg")
    assert r[0].real == pytest.approx(0.1949, abs=1e-3)
    assert follower_stable(VEH, Controller.original(0.3))


def test_exact_roots_count_a_double_root_twice():
    """kP = kD = 0 (not a valid Controller, so through the internal on purpose): the double root
    at s = 0 of s^2 (tau s + 1) = 0 is counted with its multiplicity by the argument principle."""
    from platoon.design.stability import _exact_roots

    r = _exact_roots(0.0, 0.0, TAU, PHI, 0.0, -30.0, 150.0)
    assert len(r) == 3
    np.testing.assert_allclose(np.sort(r.real), [-1 / TAU, 0.0, 0.0], atol=1e-6)


def test_follower_stability_with_a_pole_on_the_counting_edge():
    """kP 0.5, kD 0.8, h 1.5 s: a real pole of the follower loop sits at s = -5.0013, on the left
    edge (-5 1/s) of the rectangle the verdict counts poles in, where the argument principle cannot
    count; the verdict must still come (from another edge) and agree with the Pade-8 poles and with
    the exact roots counted on a rectangle clear of that pole."""
    from platoon.design.stability import _exact_roots
    from platoon.design.study import string_peak_grid

    ctl = Controller(kp=0.5, kd=0.8, headway=1.5)
    with pytest.raises(DesignError, match="search rectangle"):  # the coincidence the fallback is for
        _exact_roots(0.5, 0.8, TAU, PHI, 1.5, -5.0, 60.0)
    wide = _exact_roots(0.5, 0.8, TAU, PHI, 1.5, -5.5, 60.0)
    assert np.min(np.abs(wide + 5.0013)) < 1e-3  # the pole behind the failure
    assert wide.real.max() < 0
    pade = characteristic_polynomial(VEH, loop="hkg", headway=1.5, pade_order=8).roots(0.5, 0.8)
    assert pade.real.max() < 0
    assert follower_stable(VEH, ctl)
    ss = string_stability(VEH, ctl)  # raised DesignError before
    assert ss.internally_stable
    assert ss.peak_gain == pytest.approx(float(string_peak_grid(VEH, 0.5, 0.8, 1.5, ctl.feedforward)), rel=1e-3)


# ---------------------------------------------------------------------------------------------
# string stability
# ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize("ff", FEEDFORWARDS)
def test_gamma_tends_to_one_at_low_frequency(ff):
    g = _gamma(np.array([1e-6]), *NEW, 0.6, ff)
    assert abs(g[0] - 1) < 1e-5


def test_ideal_feedforward_without_delay_is_one_over_h():
    # phi = 0, F = (tau s + 1)/(h s + 1): Gamma = 1/(h s + 1) exactly (Naus et al. 2010).
    w = np.logspace(-2, 2, 50)
    g = _gamma(w, 4.0, 2.0, 0.6, "ideal", delay=0.0)
    np.testing.assert_allclose(g, 1 / (1 + 0.6j * w), rtol=1e-12)


@pytest.mark.parametrize("ff", FEEDFORWARDS)
def test_gamma_matches_python_control_blocks(ff):
    kp, kd, h = 4.0, 2.0, 0.3
    num, den = control.pade(PHI, 10)
    D = control.tf(num, den)
    G = D * control.tf([1.0], [TAU, 1.0, 0.0, 0.0])
    K = control.tf([kd, kp], [1.0])
    H = control.tf([h, 1.0], [1.0])
    F = {"none": control.tf([0.0], [1.0]), "filtered": control.tf([1.0], [h, 1.0]),
         "ideal": control.tf([TAU, 1.0], [h, 1.0])}[ff]
    s2 = control.tf([1.0, 0.0, 0.0], [1.0])
    gam = control.minreal(G * (K + s2 * F) / (1 + H * K * G), verbose=False)
    w = np.linspace(0.05, 6.0, 40)
    expect = np.array([complex(gam(1j * wi)) for wi in w])
    np.testing.assert_allclose(_gamma(w, kp, kd, h, ff), expect, rtol=1e-6)


def test_peak_found_on_grid_is_the_supremum():
    ss = _ss(ORIGINAL, 0.3, "none")
    w = np.linspace(0.01, 20, 200001)
    brute = np.abs(_gamma(w, 4.0, 2.0, 0.3, "none")).max()
    assert ss.peak_gain == pytest.approx(brute, rel=1e-8)
    assert ss.peak_gain >= brute - 1e-12
    assert 1.9 < ss.peak_freq < 2.1 and not ss.string_stable


#: The README's string-stability table: sup|Gamma| at h = 0.3 s and 0.6 s, minimum string-stable h [s].
TABLE = [(ORIGINAL, "none", 2.492, 1.078, 0.707), (ORIGINAL, "filtered", 2.641, 1.133, 0.673),
         (ORIGINAL, "ideal", 1.331, 1.000, 0.429), (NEW, "none", 1.266, 1.195, 3.526),
         (NEW, "filtered", 1.268, 1.148, 1.246), (NEW, "ideal", 1.038, 1.000, 0.557)]


@pytest.mark.parametrize("gains,ff,peak03,peak06,hmin", TABLE)
def test_min_headway_table_brackets_and_stable_set_is_an_interval(gains, ff, peak03, peak06, hmin):
    """The published table, and the bisection's monotonicity assumption checked on a headway scan."""
    assert _ss(gains, 0.3, ff).peak_gain == pytest.approx(peak03, abs=5e-4)
    assert _ss(gains, 0.6, ff).peak_gain == pytest.approx(peak06, abs=5e-4)
    got = min_string_stable_headway(VEH, Controller(*gains, 0.6, ff))
    assert got == pytest.approx(hmin, abs=5e-4)
    hmin = got
    assert 0 < hmin < 5
    assert _ss(gains, hmin + 2e-3, ff).string_stable
    assert not _ss(gains, max(hmin - 2e-3, 0.0), ff).string_stable
    flags = [_ss(gains, h, ff).string_stable for h in np.linspace(0.05, 4.0, 9)]
    # One run of True: [h_min, h_max]; the original gains lose internal stability near h = 3.7 s.
    runs = np.flatnonzero(np.diff(np.concatenate([[0], np.array(flags, int), [0]])))
    assert len(runs) == 2 and flags[0] is False


def test_bad_input_named():
    """Messages name the parameter (as the CLI flag is named) and the allowed range."""
    with pytest.raises(DesignError, match=r"pade_order: must be an integer >= 1"):
        pade_coefficients(0.1, 0)
    with pytest.raises(DesignError, match=r"delay: must be a finite number >= 0"):
        pade_coefficients(-0.1, 1)
    with pytest.raises(DesignError, match="loop: must be one of kg, hkg"):
        characteristic_polynomial(loop="hk")
    with pytest.raises(DesignError, match="headway"):
        characteristic_polynomial(loop="hkg", headway=-1.0)
    with pytest.raises(DesignError, match="loop"):
        exact_roots(VEH, Controller.new(), loop="h")
    with pytest.raises(DesignError, match="h_max"):
        min_string_stable_headway(VEH, Controller.new(), h_max=0.0)
    with pytest.raises(PlatoonError, match="feedforward"):
        string_transfer_values(1j, TAU, PHI, 1.0, 1.0, 0.6, "perfect")
    assert issubclass(DesignError, ValueError)


# ---------------------------------------------------------------------------------------------
# string stability against a time-domain simulation of a 20-vehicle convoy (test-only oracle)
# ---------------------------------------------------------------------------------------------

def _convoy_peaks(kp, kd, h, ff, n=20, dt=0.005, t_end=70.0):
    """Peak |a| of the lead and each follower; exact ZOH of each vehicle's lag, the delay as a
    sample shift, the controller sampled every dt. Lead: the paper's ramp (0 -> 3 m/s^2 in
    5.13 s at 15.4 m/s cruise, then the mirror-image stop). Shares no code with platoon.*."""
    vmax, acc = 15.4, 3.0
    t = np.arange(0.0, t_end, dt)
    t1 = vmax / acc
    t_stop = 50.0
    a0 = np.where(t < t1, acc, 0.0) - np.where((t >= t_stop) & (t < t_stop + t1), acc, 0.0)
    v0 = np.concatenate([[0.0], np.cumsum(a0[:-1]) * dt])
    x0 = np.concatenate([[0.0], np.cumsum(v0[:-1] + 0.5 * a0[:-1] * dt) * dt])
    Ac = np.array([[0, 1, 0], [0, 0, 1], [0, 0, -1 / TAU]], float)
    Bc = np.array([0, 0, 1 / TAU], float)
    M = scipy.linalg.expm(np.block([[Ac, Bc[:, None]], [np.zeros((1, 4))]]) * dt)
    Ad, Bd = M[:3, :3], M[:3, 3]
    m = int(round(PHI / dt))
    alpha = math.exp(-dt / h)
    X = np.zeros((n, 3))  # x, v, a of followers 1..n
    W = np.zeros(n)
    buf = np.zeros((m, n))
    peaks = np.zeros(n)
    for k in range(len(t)):
        pre = np.concatenate([[[x0[k], v0[k], a0[k]]], X[:-1]])
        e = pre[:, 0] - X[:, 0] - h * X[:, 1]
        de = pre[:, 1] - X[:, 1] - h * X[:, 2]
        if ff == "none":
            f = 0.0
        elif ff == "filtered":
            f = W
        else:
            f = (TAU / h) * pre[:, 2] + (1 - TAU / h) * W
        u = kp * e + kd * de + f
        ud = buf[k % m].copy()
        buf[k % m] = u
        W = alpha * W + (1 - alpha) * pre[:, 2]
        X = X @ Ad.T + ud[:, None] * Bd[None, :]
        np.maximum(peaks, np.abs(X[:, 2]), out=peaks)
    return np.concatenate([[acc], peaks])


def _l1_norm(kp, kd, h, ff):
    """||gamma||_1 of the impulse response of Gamma (IFFT of the exact frequency response)."""
    dt, n = 1e-3, 2 ** 20
    w = 2 * np.pi * np.fft.rfftfreq(n, dt)
    G = np.concatenate([[1.0], _gamma(w[1:], kp, kd, h, ff)])
    return float(np.abs(np.fft.irfft(G, n)).sum())


@pytest.mark.parametrize("gains,h,ff", [
    (NEW, 0.6, "ideal"),       # sup|Gamma| = 1 (at w -> 0): string stable
    (ORIGINAL, 0.6, "ideal"),  # sup|Gamma| = 1
    (NEW, 1.5, "filtered"),    # above its minimum headway 1.246 s
])
def test_convoy_peaks_do_not_grow_when_string_stable(gains, h, ff):
    """Documented gap: sup|Gamma| <= 1 bounds the energy (L2) amplification. The peak (L-inf)
    amplification is bounded by ||gamma||_1 instead, which exceeds 1 when the impulse response
    has a negative lobe: 1.033 for the new gains with ideal feedforward at h = 0.6 s, where the
    first five followers' peaks grow by up to 1.2 % per vehicle before decaying. So per-vehicle
    ratios are asserted against ||gamma||_1 (a theorem the simulation must obey), and against 1
    down the convoy and end to end."""
    assert _ss(gains, h, ff).string_stable
    peaks = _convoy_peaks(*gains, h, ff)
    ratios = peaks[2:] / peaks[1:-1]
    l1 = _l1_norm(*gains, h, ff)
    assert 1.0 <= l1 < 1.04
    assert ratios.max() <= l1 + 2e-3
    assert ratios[8:].max() <= 1 + 1e-3
    assert peaks[-1] <= peaks[1]


@pytest.mark.parametrize("gains,h,ff", [
    (ORIGINAL, 0.3, "none"),      # sup|Gamma| = 2.49 at 2.0 rad/s
    (ORIGINAL, 0.3, "filtered"),  # 2.64
    (NEW, 0.6, "filtered"),       # 1.148 at 0.58 rad/s
    (NEW, 0.6, "none"),           # 1.195 at 0.29 rad/s
])
def test_convoy_peaks_grow_when_string_unstable(gains, h, ff):
    ss = _ss(gains, h, ff)
    assert not ss.string_stable and ss.peak_gain > 1.1
    peaks = _convoy_peaks(*gains, h, ff)
    ratios = peaks[2:] / peaks[1:-1]
    assert peaks[-1] > 1.2 * peaks[1]
    # Down the convoy the successive ratio approaches the amplification at the peak frequency,
    # which bounds it (a ratio above sup|Gamma| would contradict ||a_i|| <= ... only in L2;
    # peaks are a weaker norm, so only the growth is asserted strictly).
    assert ratios[-5:].min() > 1.0


# ---------------------------------------------------------------------------------------------
# cross-checks against the convoy simulator (platoon.model / platoon.simulate, written separately)
# ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize("gains,h,ff", [
    (ORIGINAL, 0.3, "none"), (NEW, 0.6, "filtered"),  # string unstable
    (NEW, 0.6, "ideal"), (NEW, 1.5, "filtered"),      # string stable
])
def test_string_stability_predicts_platoon_simulate(gains, h, ff):
    """20 vehicles on the paper's ramp through `platoon.simulate`: peaks grow down the convoy
    where sup|Gamma| > 1 and not (beyond the ||gamma||_1 allowance, see above) where it is 1."""
    import platoon as plat
    import profiles

    ss = _ss(gains, h, ff)
    conv = plat.Platoon.uniform(20, controller=plat.Controller(kp=gains[0], kd=gains[1], headway=h, feedforward=ff))
    resp = plat.simulate(profiles.ramp(dt=5e-3), conv, dt=5e-3, duration=90.0)
    # over the samples simulated: a string-unstable convoy this long leaves |a| <= 100 m/s^2, and
    # the simulator stops each vehicle there (diverged)
    peaks = np.array([s["peak_abs_accel_mps2"] for s in resp.summaries])
    ratios = peaks[1:] / peaks[:-1]
    if ss.string_stable:
        # Gap, documented: with sup|Gamma| = 1 only at w -> 0 (ideal feedforward, h = 0.6 s) the
        # simulator's ramp peaks still creep up 0.86 % at the first follower, 4 % in all by
        # vehicle 16, then fall; the bound that holds is ||gamma||_1 (1.033), asserted here.
        assert ratios.max() <= _l1_norm(*gains, h, ff) + 2e-3
        assert ratios[-3:].max() <= 1 + 1e-3 and peaks[-1] <= 1.05 * peaks[0]
    else:
        grown = ~resp.diverged[1:]  # among the vehicles still in bound, peaks grow down the convoy
        assert ratios[grown][-5:].min() > 1.0
        assert resp.diverged[-1] or peaks[-1] > 1.2 * peaks[0]  # and the end of the string grew or diverged


@pytest.mark.parametrize("gains", [NEW, ORIGINAL])
def test_min_headway_without_feedforward_matches_low_frequency_condition(gains):
    """Plain ACC (F = 0): Gamma = 1 / (1 + h s + s^2 (tau s + 1) e^(phi s) / K), so
    |Gamma|^2 = 1 - (h^2 - 2/kP) w^2 + O(w^4): string stability needs h >= sqrt(2 / kP)
    (0.7071 s for kP = 4, 3.5256 s for kP = 0.1609), the binding condition for both gain sets."""
    kp, kd = gains
    hmin = min_string_stable_headway(VEH, Controller(kp, kd, 0.6, "none"))
    assert hmin == pytest.approx(math.sqrt(2 / kp), abs=2e-4)
