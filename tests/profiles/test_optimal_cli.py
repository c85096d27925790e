"""Tests of `profiles optimise` (profiles.optimise_cli), through the `profiles` entry point."""

from __future__ import annotations

import csv
import json

import pytest

from profiles.cli import main

# The cubic (smooth) profile at its defaults: each phase has integral j^2 = 12 V^2 / T_r^3 with
# T_r = 1.5 V / a_peak (hand calculation, profiles.analytic), so 24 V^2 / T_r^3 = 2.3497 m^2/s^5.
CUBIC_JERK_SQ = 24 * 15.4**2 / (1.5 * 15.4 / 1.72) ** 3


def run(argv, capsys):
    try:
        code = main(["optimise", *argv])
    except SystemExit as exc:  # argparse: a bad flag value
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


FAST = ["--intervals", "60"]


def test_json_front_with_solver_report_and_references(capsys):
    code, out, err = run(["--distance", "720", "--vmax", "15.4", "--points", "4", "--json", *FAST], capsys)
    assert code == 0 and err == ""
    doc = json.loads(out)  # nothing but the JSON object on stdout (IPOPT is silent)
    assert len(doc["front"]) == 4
    keys = {"travel_time_s", "peak_accel_mps2", "peak_decel_mps2", "peak_jerk_mps3", "jerk_sq_integral_m2ps5",
            "vdv_mps175", "status", "iterations", "solve_time_s", "unbounded"}
    for p in doc["front"]:
        assert keys <= set(p)
        assert p["status"] == "Solve_Succeeded" and p["iterations"] > 0 and p["solve_time_s"] > 0
    assert doc["limits"] == {"max_speed_mps": 15.4, "max_accel_mps2": 2.5, "max_decel_mps2": 2.5, "max_jerk_mps3": None}
    refs = {r["label"]: r for r in doc["references"]}
    assert refs["step"]["peak_jerk_mps3"] is None and refs["ramp"]["jerk_sq_integral_m2ps5"] is None  # inf -> null
    assert "peak_jerk_mps3" in refs["step"]["unbounded"] and "jerk_sq_integral_m2ps5" in refs["ramp"]["unbounded"]
    assert refs["smooth"]["jerk_sq_integral_m2ps5"] == pytest.approx(CUBIC_JERK_SQ, rel=1e-3)
    assert refs["smooth"]["dominated_by"] is not None  # the optimum beats the paper's smooth profile


def test_table_has_units_and_the_papers_profiles(capsys):
    code, out, _ = run(["--points", "3", "--jmax", "2", *FAST], capsys)
    assert code == 0
    for head in ("travel time [s]", "peak accel [m/s^2]", "peak decel [m/s^2]", "peak jerk [m/s^3]",
                 "integral j^2 [m^2/s^5]", "VDV [m/s^1.75]"):
        assert head in out
    for name in ("step", "ramp", "smooth"):
        assert f"\n  {name} " in out
    assert "minimum travel time under these limits: 54.1632 s" in out


def test_objective_time_gives_one_point(capsys):
    code, out, _ = run(["--objective", "time", "--jmax", "2", "--json"], capsys)
    assert code == 0
    front = json.loads(out)["front"]
    assert len(front) == 1 and 0 <= front[0]["travel_time_s"] - 54.16324675 <= 1e-3 + 1e-8


def test_time_below_minimum_is_infeasible_exit_2(capsys, tmp_path):
    out_dir = tmp_path / "res"
    code, out, err = run(["--time", "40", "--jmax", "2", "--out", str(out_dir)], capsys)
    assert code == 2 and out == ""
    assert err.startswith("profiles optimise: error: --time: infeasible: the minimum travel time under these limits "
                          "is 54.1632 s")
    assert len(err.strip().splitlines()) == 1
    assert not out_dir.exists() and list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("flag, value", [("--amax", "nan"), ("--dmax", "0"), ("--vmax", "-3"), ("--vmax", "nan"),
                                         ("--jmax", "nan"), ("--jmax", "-1"), ("--distance", "x"), ("--points", "0"),
                                         ("--time", "inf"), ("--slack", "1"), ("--objective", "fuel"),
                                         ("--intervals", "5")])
def test_bad_values_name_the_flag_exit_2(capsys, flag, value):
    code, out, err = run([flag, value], capsys)
    assert code == 2 and out == ""
    assert err.startswith(f"profiles optimise: error: argument {flag}: ")
    assert len(err.strip().splitlines()) == 1


def test_solver_failure_exit_1_names_status_and_writes_nothing(capsys, tmp_path):
    out_dir = tmp_path / "res"
    code, out, err = run(["--points", "3", "--max-iter", "2", "--out", str(out_dir), *FAST], capsys)
    assert code == 1 and out == ""
    assert "Maximum_Iterations_Exceeded" in err and len(err.strip().splitlines()) == 1
    assert list(tmp_path.iterdir()) == []  # no folder, no temporary left behind


def test_out_folder_is_complete_and_reproducible(capsys, tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    for d in (a, b):
        code, out, _ = run(["--distance", "100", "--vmax", "10", "--points", "3", "--jmax", "2", "--out", str(d), *FAST],
                           capsys)
        assert code == 0
    names = sorted(p.name for p in a.iterdir())
    assert names == ["front.csv", "opt-01.csv", "opt-02.csv", "opt-03.csv", "pareto.png", "references.csv"]
    for name in names:
        assert (a / name).read_bytes() == (b / name).read_bytes(), name  # same input, same bytes
    head = (a / "front.csv").read_text().splitlines()[0]
    assert head == ("label,travel_time_s,peak_accel_mps2,peak_decel_mps2,peak_jerk_mps3,jerk_sq_integral_m2ps5,"
                    "vdv_mps175,status,iterations,profile_csv")
    with open(a / "references.csv", newline="") as fh:
        refs = {r["label"]: r for r in csv.DictReader(fh)}
    assert refs["step"]["peak_accel_mps2"] == "inf" and refs["ramp"]["peak_jerk_mps3"] == "inf"
    assert 0 <= float(refs["smooth"]["travel_time_s"]) - (100 / 10 + 1.5 * 10 / 1.72) <= 1e-3 + 1e-9  # next sample
    assert list(refs["smooth"])[-1] == "dominated_by"
    assert (a / "pareto.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # rerun into an existing folder replaces it whole
    code, _, _ = run(["--distance", "100", "--vmax", "10", "--points", "2", "--jmax", "2", "--out", str(a), *FAST], capsys)
    assert code == 0 and not (a / "opt-03.csv").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a", "b"]


def test_single_profile_at_a_given_time(capsys):
    code, out, _ = run(["--time", "60.184", "--amax", "1.72", "--dmax", "1.72", "--json", *FAST], capsys)
    assert code == 0
    doc = json.loads(out)
    (p,) = doc["front"]
    assert p["travel_time_s"] == pytest.approx(60.184)
    assert p["jerk_sq_integral_m2ps5"] < 0.85 * CUBIC_JERK_SQ
    assert p["peak_accel_mps2"] <= 1.72 + 1e-9 and p["peak_decel_mps2"] <= 1.72 + 1e-9
