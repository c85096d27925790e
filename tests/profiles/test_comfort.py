"""Comfort measures: ISO 8041-1 Annex B weighting factors, VDV closed forms, jerk."""

import math

import numpy as np
import pytest

from profiles import ProfileError, comfort

# ISO 8041-1:2017 Annex B, tabulated weighting factors (4 significant figures).
ANNEX_B = [("wd", 1.0, 1.011), ("wd", 1.995, 0.8913), ("wd", 15.85, 0.1266),
           ("wk", 1.0, 0.4825), ("wk", 6.31, 1.054)]


@pytest.mark.parametrize("name, f, factor", ANNEX_B)
def test_analog_weighting_matches_annex_b(name, f, factor):
    assert comfort.analog_gain(name, f)[0] == pytest.approx(factor, rel=6e-4)


@pytest.mark.parametrize("name, f, factor", ANNEX_B)
def test_digital_weighting_at_1khz_matches_annex_b(name, f, factor):
    assert comfort.digital_gain(name, f, 1000.0)[0] == pytest.approx(factor, rel=2e-3)


def test_band_filter_is_butterworth_1_to_32_hz():
    f = np.array([0.5, 1.0, 4.0, 8.0, 32.0])
    expected = 1 / np.sqrt(1 + (1.0 / f) ** 4) / np.sqrt(1 + (f / 32.0) ** 4)
    assert np.allclose(comfort.analog_gain("band", f), expected, rtol=1e-12)
    assert np.allclose(comfort.digital_gain("band", f, 1000.0), expected, rtol=5e-3)


def test_vdv_of_a_sine_closed_form_unweighted():
    # a = A sin(2 pi f t) over whole periods: integral of a^4 = 3 A^4 T / 8.
    dt, T, A, f = 1e-3, 10.0, 0.8, 2.0
    t = np.arange(0, T, dt)
    a = A * np.sin(2 * np.pi * f * t)
    assert comfort.vdv(a, dt, weighting=None) == pytest.approx(A * (3 * T / 8) ** 0.25, rel=1e-6)


def test_vdv_of_a_sine_band_limited():
    # Mid-band sine: after the start transient the filtered amplitude is A |H(f)|.
    dt, T, A, f = 1e-3, 40.0, 1.2, 8.0
    t = np.arange(0, T, dt)
    gain = 1 / math.sqrt(1 + (1 / f) ** 4) / math.sqrt(1 + (f / 32) ** 4)
    got = comfort.vdv(A * np.sin(2 * np.pi * f * t), dt)
    assert got == pytest.approx(A * gain * (3 * T / 8) ** 0.25, rel=5e-3)


def test_vdv_refuses_too_coarse_a_trace():
    assert comfort.min_sample_rate("band") == 320.0
    assert comfort.min_sample_rate("wd") == 1000.0
    with pytest.raises(ProfileError, match="too coarse"):
        comfort.vdv(np.zeros(100), 0.01)
    with pytest.raises(ProfileError, match="weighting"):
        comfort.vdv(np.zeros(100), 1e-3, weighting="wx")


def test_vdv_rejects_nan_and_empty():
    with pytest.raises(ProfileError, match="NaN"):
        comfort.vdv([0.0, float("nan"), 0.0], 1e-3)
    with pytest.raises(ProfileError, match="at least 2"):
        comfort.vdv([], 1e-3)


def test_jerk_measures_of_a_linear_acceleration():
    dt = 1e-3
    t = np.arange(0, 2 + dt / 2, dt)
    a = 0.5 * t  # jerk 0.5 m/s^3 throughout
    assert comfort.peak_jerk(a, dt) == pytest.approx(0.5)
    assert comfort.rms_jerk(a, dt) == pytest.approx(0.5)
    assert comfort.jerk_sq_integral(a, dt) == pytest.approx(0.25 * 2.0)
    # The paper's per-sample convention: jerk x dt at 1 ms.
    assert comfort.peak_jerk_per_sample(a) == pytest.approx(0.5e-3)


def test_compiled_filters_are_scipys_sosfilt_bit_for_bit():
    """`filter_trusted` (compiled sections, rows at once) and `filter_pair_trusted` (band and Wd in
    one pass) give `scipy.signal.sosfilt`'s numbers exactly, at several rates and magnitudes."""
    from scipy import signal

    rng = np.random.default_rng(0)
    rows = np.vstack([rng.standard_normal(3000) * 10.0 ** e for e in (-200, -3, 0, 5, 150)])
    for fs in (1000.0, 2500.0):
        for name in ("band", "wd", "wk"):
            sos = comfort.digital_weighting(name, fs)
            ref = signal.sosfilt(sos, rows, axis=-1)
            assert np.array_equal(comfort.filter_trusted(rows, 1 / fs, name), ref)
            assert np.array_equal(comfort.filter_trusted(rows[2], 1 / fs, name), ref[2])
        for row in rows:
            band, wd = comfort.filter_pair_trusted(row, 1 / fs)
            assert np.array_equal(band, signal.sosfilt(comfort.digital_weighting("band", fs), row))
            assert np.array_equal(wd, signal.sosfilt(comfort.digital_weighting("wd", fs), row))


def test_weighting_design_is_cached_but_handed_out_as_a_copy():
    first = comfort.digital_weighting("band", 1000.0)
    first[0, 0] = 99.0  # a caller's copy: the cache is not touched
    again = comfort.digital_weighting("band", 1000.0)
    assert again[0, 0] != 99.0 and np.array_equal(again, comfort._sections("band", 1000.0))
    with pytest.raises(ProfileError, match="weighting"):
        comfort.digital_weighting("wx", 1000.0)
    with pytest.raises(ProfileError, match="sample rate"):
        comfort.digital_weighting("band", -1.0)


def test_vdv_fourth_power_is_two_exact_squares():
    """eq. (4)'s a_w^4 is (a_w^2)^2: IEEE products, the same bits on every CPU (module notes)."""
    a = np.random.default_rng(1).standard_normal(5000)
    aw = comfort.weighted(a, 1e-3)
    in_order = float(np.cumsum(np.square(np.square(aw)))[-1])  # summed in sample order (module notes)
    assert comfort.vdv(a, 1e-3) == float((in_order * 1e-3) ** 0.25)
    # NumPy's pairwise sum differs in the last bits only (eq. 4's fourth root divides it by 4)
    assert comfort.vdv(a, 1e-3) == pytest.approx(float((np.sum(np.square(np.square(aw))) * 1e-3) ** 0.25), rel=1e-14)
    assert comfort.vdv(a, 1e-3) == pytest.approx(float((np.sum(aw**4) * 1e-3) ** 0.25), rel=1e-14)


def test_written_out_designs_are_scipys_to_the_last_bits():
    """The sections kept in the source (so that a command need not import scipy.signal) are the
    bilinear design scipy gives; another rate is designed when asked for.

    To the last bits, not every bit: scipy's design finds polynomial roots through LAPACK, whose
    last bits depend on the CPU (Wk's sections differ by up to 8e-16 relative on an AMD EPYC
    from those designed on the Intel Xeon that wrote them). The written-out numbers are the
    design, the same on every machine, which is why they are kept."""
    import numpy as np

    from profiles import comfort

    assert {name for name, _ in comfort._DESIGNED} == set(comfort.WEIGHTINGS)
    for (name, fs), rows in comfort._DESIGNED.items():
        np.testing.assert_allclose(np.array(rows), comfort.design_sections(name, fs), rtol=1e-14, atol=0,
                                   err_msg=f"{name} at {fs} Hz")
    np.testing.assert_array_equal(comfort.digital_weighting("band", 800.0), comfort.design_sections("band", 800.0))


def test_vdv_on_the_default_grid_needs_no_scipy_signal():
    import subprocess
    import sys

    code = ("import sys, numpy as np; from profiles import comfort; "
            "comfort.vdv(np.sin(np.arange(3000) * 0.01), 1e-3); print('scipy.signal' in sys.modules)")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0 and proc.stdout.strip() == "False"


def _sign_changes_loop(a, dead_band):
    """An independent count: walk the trace, remember the last side beyond the dead band."""
    side, changes = 0, 0
    for x in a:
        s = 1 if x > dead_band else -1 if x < -dead_band else 0
        if s and side and s != side:
            changes += 1
        side = s or side
    return changes


def _traces():
    rng = np.random.default_rng(5)
    t = np.arange(4000) * 1e-3
    yield np.sin(2 * np.pi * 1.3 * t) * 3.0                       # crosses the comfort band
    yield np.cumsum(rng.standard_normal(4000)) * 0.05              # a random walk
    yield rng.standard_normal(4000) * 1e-150                       # tiny values
    yield np.where(rng.random(4000) < 0.5, 0.0, rng.choice([0.1, -0.1, 2.5, -2.5, 0.2], 4000))  # on the thresholds
    yield np.r_[np.zeros(10), 1.0, np.zeros(10)]                   # an impulse, short


def test_trace_pass_is_sosfilt_summed_in_order_and_independent_counts():
    """`trace_pass`'s one compiled pass against scipy.signal.sosfilt of each weighting, the sums
    taken in sample order (np.cumsum), and counts by other code."""
    from scipy import signal

    for fs in (1000.0, 2000.0):
        for a in _traces():
            tp = comfort.trace_pass(a, 1 / fs, "band", "wd", 2.5, 0.1)
            band = signal.sosfilt(comfort.digital_weighting("band", fs), a)
            wd = signal.sosfilt(comfort.digital_weighting("wd", fs), a)
            assert tp.dose_sum == float(np.cumsum(np.square(np.square(band)))[-1])
            assert tp.square_sum == float(np.cumsum(np.square(wd))[-1])
            assert tp.peak == a.max() and tp.outside == int(np.sum(np.abs(a) > 2.5))
            assert tp.sign_changes == _sign_changes_loop(a, 0.1) == comfort.sign_changes(a, 0.1)
            # and the public measures of the same trace, which share the sums
            assert comfort.dose_of_sum(tp.dose_sum, 1 / fs) == comfort.vdv(a, 1 / fs)
            assert comfort.rms_of_sum(tp.square_sum, a.size) == comfort.rms(comfort.weighted(a, 1 / fs, "wd"))


def test_trace_pass_without_a_weighting_and_without_numba(monkeypatch):
    """A weighting left out (a grid too coarse for it) is None; the NumPy path (no kernels) gives
    the compiled pass's numbers bit for bit."""
    a = next(_traces())
    compiled = comfort.trace_pass(a, 1e-3, "band", "wd", 2.5, 0.1)
    only_band = comfort.trace_pass(a, 1e-3, "band", None, 2.5, 0.1)
    assert only_band.square_sum is None and only_band.dose_sum == compiled.dose_sum
    assert only_band[2:] == compiled[2:]
    neither = comfort.trace_pass(a, 1e-3, None, None, 2.5, 0.1)
    assert neither.dose_sum is None and neither.square_sum is None and neither[2:] == compiled[2:]
    want = [(comfort.trace_pass(a, 1e-3, "band", "wd", 2.5, 0.1), comfort.power_sums(a)) for a in _traces()]
    for name in ("_pass_kernel", "_sums_kernel", "_sos_kernel", "_pair_kernel"):
        monkeypatch.setattr(comfort, name, lambda: None)
    got = [(comfort.trace_pass(a, 1e-3, "band", "wd", 2.5, 0.1), comfort.power_sums(a)) for a in _traces()]
    assert got == want


def test_compiled_pass_and_sums_are_their_python_source_bit_for_bit():
    """The kernels run as Python (what NUMBA_DISABLE_JIT runs) give the machine code's numbers."""
    if comfort._pass_kernel() is None:
        pytest.skip("numba not available")
    sa, sb = comfort._sections("band", 1000.0), comfort._sections("wd", 1000.0)
    for a in _traces():
        a = a[:1500]
        assert comfort._pass_kernel()(sa, sb, a, 2.5, 0.1) == comfort.trace_pass_steps(sa, sb, a, 2.5, 0.1)
        assert comfort._sums_kernel()(a) == comfort.power_sums_steps(a)


def test_power_sums_dose_and_rms_of_closed_forms():
    """Sums in sample order against exact sums (math.fsum) and closed forms: a sine of amplitude
    A over whole periods has mean square A^2 / 2 and mean fourth power 3 A^4 / 8."""
    t = np.arange(100_000) * 1e-3
    a = 2.0 * np.sin(2 * np.pi * 0.5 * t)
    s4, s2 = comfort.power_sums(a)
    assert s2 == pytest.approx(math.fsum(a * a), rel=1e-13) and s4 == pytest.approx(math.fsum(a**4), rel=1e-13)
    assert comfort.rms(a) == pytest.approx(2.0 / math.sqrt(2), rel=1e-12)
    assert comfort.dose(a, 1e-3) == pytest.approx((3 * 2.0**4 / 8 * 100.0) ** 0.25, rel=1e-12)
    assert comfort.power_sums(np.zeros(0)) == (0.0, 0.0)
