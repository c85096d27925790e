"""`evaluation` command line: compare, pareto, bad input (one line, exit 2, nothing written)."""

import json
import subprocess
import sys

import pytest

from evaluation.cli import main


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def one_line_error(err):
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    return lines[0]


def test_compare_markdown_and_json(capsys):
    code, out, _ = run(capsys, "compare", "fig09")
    assert code == 0
    assert out.splitlines()[0].startswith("| scenario | vehicle | response_time_s |")
    assert len(out.splitlines()) == 2 + 5
    code, out, _ = run(capsys, "compare", "fig09", "--json")
    doc = json.loads(out)
    (sc,) = doc["scenarios"]
    assert sc["name"] == "fig09" and len(sc["vehicles"]) == 5
    assert {"peak_jerk_mps3", "peak_jerk_mps2_per_ms", "vdv_mps175", "driveability_score"} <= set(sc["vehicles"][0])
    assert sc["summary"]["collided"] is False


def test_compare_out_is_complete_and_reproducible(capsys, tmp_path):
    out = tmp_path / "cmp"
    assert run(capsys, "compare", "fig09", "--out", str(out))[0] == 0
    names = sorted(p.name for p in out.iterdir())
    assert names == ["01_fig09_series.png", "01_fig09_spider.png", "compare.csv", "compare.md"]
    first = {p.name: p.read_bytes() for p in out.iterdir()}
    assert run(capsys, "compare", "fig09", "--out", str(out))[0] == 0
    assert {p.name: p.read_bytes() for p in out.iterdir()} == first
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]   # no temporary folders left


def test_missing_scenario(capsys, tmp_path):
    code, out, err = run(capsys, "compare", str(tmp_path / "nope.yaml"), "--out", str(tmp_path / "o"))
    assert code == 2 and out == ""
    assert "nope.yaml" in one_line_error(err)
    assert not (tmp_path / "o").exists()


def test_unknown_key_in_limits_file(capsys, tmp_path):
    lim = tmp_path / "lim.yaml"
    lim.write_text("limits:\n  peak_jerk_mps3: {best: 0, worst: 4, source: x, wrost: 3}\n")
    code, out, err = run(capsys, "compare", "fig09", "--limits", str(lim), "--out", str(tmp_path / "o"))
    assert code == 2 and out == ""
    line = one_line_error(err)
    assert str(lim) in line and "limits.peak_jerk_mps3.wrost" in line and "did you mean worst" in line
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("body,match", [
    ("time_s,speed_mps\n0,0\n1,nan\n2,1\n", "finite"),
    ("time_s,speed_mps\n", "at least 2 data rows"),
])
def test_nan_or_empty_trace(capsys, tmp_path, body, match):
    (tmp_path / "trace.csv").write_text(body)
    sc = tmp_path / "sc.yaml"
    sc.write_text("profile: {kind: csv, file: trace.csv}\nplatoon: {vehicles: 2}\n")
    code, out, err = run(capsys, "compare", str(sc))
    assert code == 2 and out == ""
    assert match in one_line_error(err)


def test_bad_flag_is_one_line(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["pareto", "--vmax", "-1"])
    assert exc.value.code == 2
    assert "--vmax" in one_line_error(capsys.readouterr().err)


def test_pareto_json(capsys, tmp_path):
    code, out, _ = run(capsys, "pareto", "--distance", "720", "--vmax", "15.4", "--points", "4", "--convoy-points", "2",
                       "--json", "--out", str(tmp_path / "p"))
    assert code == 0
    doc = json.loads(out)
    labels = [p["label"] for p in doc["points"]]
    # front, lead-only and convoy-aware at smooth's T, the convoy-aware front, step/ramp/smooth
    assert {"step", "ramp", "smooth"} <= set(labels) and len(labels) == 4 + 1 + 1 + 2 + 3
    assert [p["kind"] for p in doc["points"]].count("convoy-front") == 2 and doc["convoy_points"] == 2
    for p in doc["points"]:
        assert {"label", "travel_time_s", "worst_peak_jerk_mps3", "worst_vdv_mps175", "worst_driveability_score", "dominated"} <= set(p)
    assert doc["max_jerk_mps3"] == 0.4 and doc["base"] == "fig16"
    assert sorted(p.name for p in (tmp_path / "p").iterdir()) == ["pareto.csv", "pareto.md", "pareto.png"]


def test_python_dash_m():
    res = subprocess.run([sys.executable, "-m", "evaluation", "--help"], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0 and "report" in res.stdout
