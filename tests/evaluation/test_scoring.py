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
    # ISO 2631-1 health guidance caution zone 8.5-17 m/s^1.75.
    assert lims["vdv_mps175"].score(8.5) == pytest.approx(5.0)
    assert lims["vdv_mps175"].score(17.0) == 0.0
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
    assert lims["vdv_mps175"].worst == 17.0          # kept from the defaults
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
    with pytest.raises(LimitsError, match="cannot read"):
        scoring.load_limits(tmp_path / "nope.yaml")
