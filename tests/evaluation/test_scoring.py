"""0-10 scores from the limits file: interpolation, the cited limits, strict validation."""

import math

import pytest

from evaluation import scoring
from evaluation.driveability import PAPER_MEASURES
from evaluation.errors import LimitsError


def test_linear_clipped_interpolation():
    lim = scoring.Limit("peak_jerk_mps3", best=0.0, worst=4.0, source="x")
    assert lim.score(0.0) == 10.0
    assert lim.score(1.0) == pytest.approx(7.5)
    assert lim.score(4.0) == 0.0
    assert lim.score(-1.0) == 10.0 and lim.score(9.0) == 0.0
    assert lim.score(math.inf) == 0.0
    assert math.isnan(lim.score(math.nan))
    # higher is better, the value at `worst`: 0.0, not -0.0 (which a CSV would print as "-0.0")
    up = scoring.Limit("initial_bump_mps3", best=2.0, worst=0.0, source="x")
    assert math.copysign(1.0, up.score(0.0)) == 1.0 and up.score(1.0) == pytest.approx(5.0)


def test_log_clipped_interpolation():
    lim = scoring.Limit("vdv_mps175", best=0.01, worst=10.0, source="x", interpolation="log-clipped")
    assert lim.score(0.01) == 10.0 and lim.score(10.0) == 0.0
    assert lim.score(0.1) == pytest.approx(20 / 3) and lim.score(1.0) == pytest.approx(10 / 3)
    assert lim.score(0.0) == 10.0 and lim.score(-1.0) == 10.0 and lim.score(1e-9) == 10.0
    assert lim.score(math.inf) == 0.0 and lim.score(100.0) == 0.0
    assert math.isnan(lim.score(math.nan))
    up = scoring.Limit("initial_bump_mps3", best=2.0, worst=0.02, source="x", interpolation="log-clipped")
    assert up.score(0.2) == pytest.approx(5.0) and up.score(0.0) == 0.0 and up.score(math.inf) == 10.0
    with pytest.raises(LimitsError, match="log-clipped needs best and worst > 0"):
        scoring.Limit("vdv_mps175", best=0.0, worst=10.0, source="x", interpolation="log-clipped")
    with pytest.raises(LimitsError, match="interpolation must be one of"):
        scoring.Limit("vdv_mps175", best=0.0, worst=10.0, source="x", interpolation="cubic")


def test_smoother_profiles_score_higher_on_vdv():
    """VDV scores discriminate: the smooth profile's convoy above the ramp's, far above the step's."""
    lims = scoring.default_limits()
    # the limits are ISO 2631-1's, carried to a 60 s dose with eVDV = 1.4 a_w T^(1/4) (hand
    # calculation): the perception threshold, 0.015 m/s^2 peak (r.m.s. 0.015 / sqrt 2), and
    # "extremely uncomfortable", a_w = 2 m/s^2
    dose = 1.4 * 60.0 ** 0.25
    assert lims["vdv_mps175"].best == pytest.approx(dose * 0.015 / math.sqrt(2), rel=2e-3)
    assert lims["vdv_mps175"].worst == pytest.approx(dose * 2.0, rel=2e-3)
    # worst vehicle's band-limited VDV [m/s^1.75] of the packaged fig16 (smooth), fig14 (ramp),
    # both new gains, and of a step lead through the same convoy (evaluation.pareto), measured
    smooth, ramp, step = lims["vdv_mps175"].score(0.0136), lims["vdv_mps175"].score(0.159), lims["vdv_mps175"].score(2.86)
    assert smooth == 10.0 and smooth - ramp > 2.0 and ramp - step > 5.0


def test_user_file_interpolation_per_measure_and_default(tmp_path):
    p = write(tmp_path, "interpolation: log-clipped\nlimits:\n  peak_jerk_mps3: {best: 0.5, worst: 8, source: s}\n"
                        "  kick_mps2: {best: 0, worst: 2, source: s, interpolation: linear-clipped}\n")
    lims = scoring.load_limits(p)
    assert lims["peak_jerk_mps3"].interpolation == "log-clipped" and lims["peak_jerk_mps3"].score(2.0) == pytest.approx(5.0)
    assert lims["kick_mps2"].interpolation == "linear-clipped" and lims["kick_mps2"].score(1.0) == pytest.approx(5.0)
    assert lims["response_time_s"].interpolation == "linear-clipped"           # a default entry keeps its own


def test_higher_is_better_when_best_exceeds_worst():
    lim = scoring.Limit("initial_bump_mps3", best=2.0, worst=0.0, source="x")
    assert lim.score(1.0) == pytest.approx(5.0)
    assert lim.score(math.inf) == 10.0
    assert lim.score(0.0) == 0.0


def test_default_limits_are_complete_and_sourced():
    lims = scoring.default_limits()
    assert [lim.measure for lim in lims.limits] == list(scoring.MEASURES)
    for lim in lims.limits:
        assert len(lim.source) > 30, lim.measure


def test_default_limits_encode_the_cited_values():
    lims = scoring.default_limits()
    # Wei et al. as cited by the paper: 2 m/s^3 acceptable jerk -> mid-scale.
    assert lims["peak_jerk_mps3"].score(2.0) == pytest.approx(5.0)
    # ISO 2631-1 comfort over one 60 s trip, eVDV = 1.4 a_w T^(1/4): perception (0.015 m/s^2 peak,
    # r.m.s. / sqrt 2) scores 10, "extremely uncomfortable" (2 m/s^2) scores 0, log in between.
    vdv = lims["vdv_mps175"]
    assert vdv.interpolation == "log-clipped"
    assert vdv.best == pytest.approx(1.4 * 0.015 / math.sqrt(2) * 60**0.25, rel=2e-3)
    assert vdv.worst == pytest.approx(1.4 * 2.0 * 60**0.25, rel=2e-3)
    assert vdv.score(1.4 * 0.315 * 60**0.25) == pytest.approx(3.5, abs=0.05)     # "not uncomfortable" bound
    assert vdv.score(math.sqrt(vdv.best * vdv.worst)) == pytest.approx(5.0)       # geometric mean: mid-scale
    # ISO 2631-1 Annex C comfort reactions: < 0.315 not uncomfortable, > 2 extremely uncomfortable.
    assert lims["rms_weighted_accel_mps2"].score(0.315) == 10.0
    assert lims["rms_weighted_accel_mps2"].score(2.0) == 0.0
    # The paper's comfortable +-2.5 m/s^2 band -> mid-scale.
    assert lims["peak_abs_accel_mps2"].score(2.5) == pytest.approx(5.0)


def test_score_and_overall_of_a_row():
    lims = scoring.default_limits()
    row = {"response_time_s": 0.0, "initial_bump_mps3": 2.0, "kick_mps2": 0.0, "stumble_mps2": 0.0,
           "peak_jerk_mps3": 4.0, "vdv_mps175": 0.0, "min_gap_m": 3.0}
    scores = lims.score(row)
    assert scores["score_peak_jerk"] == 0.0 and scores["score_kick"] == 10.0
    assert "score_min_gap" not in scores
    assert lims.overall(row) == pytest.approx(50.0 / 6)
    assert len(PAPER_MEASURES) == 6


def write(tmp_path, text):
    p = tmp_path / "lim.yaml"
    p.write_text(text)
    return p


def test_user_file_overrides_some_measures(tmp_path):
    p = write(tmp_path, "limits:\n  peak_jerk_mps3: {best: 0.5, worst: 2.94, source: Hoberock 1977 0.3 g/s}\n")
    lims = scoring.load_limits(p)
    assert lims["peak_jerk_mps3"].worst == 2.94
    assert lims["vdv_mps175"].worst == 7.79          # kept from the defaults
    assert lims["vdv_mps175"].interpolation == "log-clipped"
    assert str(p) in lims.origin


@pytest.mark.parametrize("text,match", [
    ("limits:\n  peak_jerk: {best: 0, worst: 4, source: s}\n", r"limits\.peak_jerk: unknown key \(did you mean peak_jerk_mps3\?\)"),
    ("limits:\n  peak_jerk_mps3: {best: 0, wrost: 4, source: s}\n", r"limits\.peak_jerk_mps3\.wrost: unknown key \(did you mean worst\?\)"),
    ("limitz:\n  peak_jerk_mps3: {best: 0, worst: 4, source: s}\n", r"limitz: unknown key"),
    ("limits:\n  peak_jerk_mps3: {best: 0, source: s}\n", r"limits\.peak_jerk_mps3\.worst: missing"),
    ("limits:\n  peak_jerk_mps3: {best: 0, worst: four, source: s}\n", r"worst: must be a finite number"),
    ("limits:\n  peak_jerk_mps3: {best: 1, worst: 1, source: s}\n", r"best and worst must differ"),
    ("limits:\n  peak_jerk_mps3: {best: 0, worst: 4}\n", r"source: missing"),
    ("limits:\n  peak_jerk_mps3: {best: 0, worst: 4, source: s}\ninterpolation: cubic\n", r"interpolation: must be"),
    ("limits:\n  peak_jerk_mps3: {best: 0, worst: 4, source: s, interpolation: log}\n",
     r"limits\.peak_jerk_mps3\.interpolation: must be one of linear-clipped, log-clipped"),
    ("limits:\n  peak_jerk_mps3: {best: 0, worst: 4, source: s, interpolation: log-clipped}\n",
     r"limits\.peak_jerk_mps3\.best: must be > 0 for log-clipped"),
    ("limits:\n  peak_jerk_mps3: {best: 0, worst: 4, source: s, interpolaton: log-clipped}\n",
     r"limits\.peak_jerk_mps3\.interpolaton: unknown key \(did you mean interpolation\?\)"),
    ("limits: [1, 2]\n", r"limits: must be a non-empty mapping"),
    ("- 1\n", r"must be a mapping"),
    ("limits: {a: [\n", r"not valid YAML"),
])
def test_bad_user_files_name_file_and_key(tmp_path, text, match):
    p = write(tmp_path, text)
    with pytest.raises(LimitsError, match=match) as err:
        scoring.load_limits(p)
    assert str(err.value).startswith(str(p) + ":")
    assert "\n" not in str(err.value)


def test_missing_file(tmp_path):
    with pytest.raises(LimitsError, match="no such file"):
        scoring.load_limits(tmp_path / "nope.yaml")


def test_limits_are_parsed_once_and_an_edited_file_again(tmp_path):
    assert scoring.load_limits() is scoring.load_limits() is scoring.default_limits()
    f = tmp_path / "lim.yaml"
    f.write_text("limits:\n  kick_mps2: {best: 0.1, worst: 4.0, source: test}\n")
    first = scoring.load_limits(f)
    assert scoring.load_limits(f) is first and scoring.load_limits(str(f)) == first
    f.write_text("limits:\n  kick_mps2: {best: 0.2, worst: 5.0, source: test, note: edited}\n")
    edited = scoring.load_limits(f)
    assert edited["kick_mps2"].worst == 5.0
    f.write_text("limits:\n  kick_mps2: {best: 0.2, worst: 5.0, sauce: x}\n")
    for _ in range(2):  # a bad file fails every time, with its message
        with pytest.raises(LimitsError, match="sauce"):
            scoring.load_limits(f)
