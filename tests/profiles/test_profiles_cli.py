"""The `profiles` command line: output, JSON keys, bad input (one line, exit 2, no file)."""

import json
import subprocess
import sys

import pytest

from profiles import VelocityProfile
from profiles.cli import main


def run(*argv):
    return subprocess.run([sys.executable, "-m", "profiles", *argv], capture_output=True, text=True, timeout=120)


def test_show_json_has_the_documented_keys(capsys):
    assert main(["show", "smooth", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    for key in ("travel_time_s", "distance_m", "peak_speed_mps", "peak_accel_mps2", "peak_decel_mps2",
                "peak_jerk_mps3", "rms_jerk_mps3", "jerk_sq_integral_m2ps5", "vdv_mps175", "duration_s", "unbounded"):
        assert key in doc
    assert doc["travel_time_s"] == pytest.approx(60.184, abs=1e-9)  # the motion ends at 60.1834 s: next 1 ms sample
    assert doc["duration_s"] == pytest.approx(60.184, abs=1e-9) and doc["unbounded"] == []
    assert doc["peak_jerk_mps3"] == pytest.approx(6 * 15.4 / (1.5 * 15.4 / 1.72) ** 2, rel=1e-6)


def test_step_jerk_is_reported_unbounded(capsys):
    assert main(["show", "step", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["peak_jerk_mps3"] is None and "peak_jerk_mps3" in doc["unbounded"]
    assert main(["show", "step"]) == 0
    assert "inf m/s^3" in capsys.readouterr().out


def test_show_reports_the_peak_when_vmax_is_not_reached(capsys):
    assert main(["show", "ramp", "--distance", "50"]) == 0
    out = capsys.readouterr().out
    assert "too short to reach vmax" in out and "9.274 m/s" in out  # sqrt(2 * 50 * 1.72 / 2)


def test_table2_and_list(capsys):
    assert main(["table2", "--json"]) == 0
    rows = {r["profile"]: r for r in json.loads(capsys.readouterr().out)}
    assert [int(rows[k]["travel_time_s"]) for k in ("step", "ramp", "smooth")] == [46, 55, 60]
    assert [rows[k]["paper_time_s"] for k in ("step", "ramp", "smooth")] == [46.1582, 55.7001, 60.2573]
    assert rows["step"]["peak_jerk_mps3"] is None and "peak_jerk_mps3" in rows["step"]["unbounded"]
    assert main(["table2"]) == 0
    out = capsys.readouterr().out
    assert "60.2573" in out and "60.184" in out and "-0.12" in out
    assert main(["list"]) == 0
    assert "us06" in capsys.readouterr().out
    assert main(["list", "--json"]) == 0
    listing = json.loads(capsys.readouterr().out)
    assert [a["name"] for a in listing["analytic"]] == ["step", "ramp", "smooth"]
    us06 = next(c for c in listing["cycles"] if c["name"] == "us06")
    assert us06["duration_s"] == 600.0 and us06["distance_m"] / 1609.344 == pytest.approx(8.01, abs=0.01)


def test_export_round_trip(tmp_path):
    out = tmp_path / "ramp.csv"
    assert main(["export", "ramp", "--accel", "3", "--dt", "0.01", "--out", str(out)]) == 0
    prof = VelocityProfile.from_csv(out)
    assert prof.travel_time == pytest.approx(51.89, abs=0.01)


def test_show_plot_writes_png(tmp_path, capsys):
    png = tmp_path / "p.png"
    assert main(["show", "us06", "--dt", "0.01", "--plot", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    out, err = capsys.readouterr()
    assert "wrote" not in out and err == f"profiles show: wrote {png}\n"   # stdout holds only the table


@pytest.mark.parametrize("argv, flag", [
    (["show", "ramp", "--distance", "0"], "--distance"),
    (["show", "ramp", "--distance", "-3"], "--distance"),
    (["show", "ramp", "--vmax", "nan"], "--vmax"),
    (["show", "ramp", "--accel", "0"], "--accel"),
    (["show", "smooth", "--rise-time", "-1"], "--rise-time"),
    (["show", "smooth", "--accel", "2"], "--accel"),
    (["show", "warp"], "NAME"),
    (["export", "ramp", "--out", "x.txt"], "--out"),
])
def test_bad_input_is_one_line_exit_2(argv, flag):
    res = run(*argv)
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and flag in lines[0] and "Traceback" not in res.stderr


@pytest.mark.parametrize("body, where", [
    ("time_s,speed_mps\n0,0\n2,1\n1,0\n", ":4:"),
    ("time_s,speed_mps\n0,0\n1,-2\n2,0\n", ":3:"),
    ("time_s\n0\n1\n", ":1:"),
])
def test_malformed_csv_leaves_no_output_file(tmp_path, body, where):
    src = tmp_path / "in.csv"
    src.write_text(body)
    out = tmp_path / "out.json"
    res = run("export", "--csv", str(src), "--out", str(out))
    assert res.returncode == 2 and where in res.stderr and len(res.stderr.strip().splitlines()) == 1
    assert not out.exists()


def test_unwritable_output_is_one_line_exit_2(tmp_path):
    (tmp_path / "plain").write_text("a file, not a folder")
    for argv in (["export", "ramp", "--out", str(tmp_path / "plain" / "x.csv")],
                 ["show", "smooth", "--plot", str(tmp_path / "plain" / "x.png")]):
        res = run(*argv)
        assert res.returncode == 2 and "Traceback" not in res.stderr
        assert res.stderr.strip().splitlines() == [res.stderr.strip()] and "plain" in res.stderr


def test_absurd_parameters_are_refused_before_allocating():
    res = run("show", "smooth", "--peak-accel", "1e-9")
    assert res.returncode == 2 and "--peak-accel: must be a finite number in [0.001, 1000]" in res.stderr
    res = run("show", "smooth", "--peak-accel", "1e-3", "--distance", "1e7", "--vmax", "100")
    assert res.returncode == 2 and "more than the budget of 20,000,000" in res.stderr
