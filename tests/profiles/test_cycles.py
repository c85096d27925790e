"""Drive cycles: EPA figures for the packaged schedules, grid methods, user CSV files."""

import numpy as np
import pytest

import profiles
from profiles import ProfileError, cycles

MILE, MPH = 1609.344, 0.44704

# EPA's published figures for the schedules: duration [s], distance [mi], peak [mph].
EPA = {"us06": (600, 8.01, 80.3), "udds": (1369, 7.45, 56.7), "hwfet": (765, 10.26, 59.9)}


@pytest.mark.parametrize("name", sorted(EPA))
def test_packaged_cycle_matches_epa_figures(name):
    duration, miles, peak = EPA[name]
    prof = cycles.load(name, dt=0.01)
    assert prof.duration == duration
    assert round(prof.distance / MILE, 2) == miles
    assert round(prof.peak_speed / MPH, 1) == peak


def test_us06_at_1ms_default():
    prof = profiles.cycles.load("US06")
    assert prof.dt == pytest.approx(1e-3)
    assert prof.n_samples == 600_001
    assert prof.smoothness == 2 and prof.meta["interpolation"] == "smoothed"


def test_methods():
    t, v = cycles.read_csv(cycles._packaged("us06"))
    steepest = np.diff(v).max()  # [m/s^2] over 1 s
    smooth = cycles.load("us06", dt=0.01)
    pchip = cycles.load("us06", dt=0.01, method="pchip")
    linear = cycles.load("us06", dt=0.01, method="linear")
    # Averaging never steepens; the distance is kept exactly.
    assert smooth.peak_accel <= steepest + 1e-9
    assert smooth.distance == pytest.approx(np.trapezoid(v, t), rel=1e-9)
    # PCHIP interpolates every sample; linear leaves jerk unbounded.
    assert np.allclose(pchip.v[::100], v, atol=1e-9)
    assert pchip.peak_accel > steepest
    assert linear.smoothness == 1 and np.isinf(linear.peak_jerk)
    for prof in (smooth, pchip, linear):
        assert prof.v.min() >= 0.0


def test_user_csv_units_from_header_or_flag(tmp_path):
    (tmp_path / "kmh.csv").write_text("time [s],speed [km/h]\n0,0\n1,36\n2,36\n3,0\n")
    (tmp_path / "bare.csv").write_text("time,speed\n0,0\n1,10\n2,10\n3,0\n")
    by_header = cycles.load(tmp_path / "kmh.csv", dt=0.01)
    assert by_header.peak_speed == pytest.approx(10.0, rel=1e-9)
    by_flag = cycles.load(tmp_path / "bare.csv", dt=0.01, speed_unit="mph")
    assert by_flag.peak_speed == pytest.approx(10 * MPH, rel=1e-9)
    with pytest.raises(ProfileError, match="speed unit unknown"):
        cycles.load(tmp_path / "bare.csv")


@pytest.mark.parametrize("body, match", [
    ("time_s,speed_mps\n0,0\n2,1\n1,0\n", r"bad.csv:4: time must be strictly increasing"),
    ("time_s,speed_mps\n0,0\n1,-1\n2,0\n", r"bad.csv:3: speed must be >= 0"),
    ("time_s,speed_mps\n0,0\n1\n2,0\n", r"bad.csv:3: missing column"),
    ("time_s,speed_mps\n0,0\n1,x\n2,0\n", r"bad.csv:3: not a number"),
    ("time_s\n0\n1\n", r"bad.csv:1: header needs"),
    ("", r"bad.csv: empty file"),
])
def test_malformed_csv_names_file_and_line(tmp_path, body, match):
    (tmp_path / "bad.csv").write_text(body)
    with pytest.raises(ProfileError, match=match):
        cycles.load(tmp_path / "bad.csv")


def test_unknown_cycle_and_missing_file():
    with pytest.raises(ProfileError, match="unknown name 'us07'"):
        cycles.load("us07")
    with pytest.raises(ProfileError, match="no such file"):
        cycles.load("missing.csv")
