"""`platoon simulate` command line: outputs, JSON, reproducibility and bad input (issue items 5, 9)."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from platoon.cli import main

SMALL = """
    description: small test convoy
    profile: {kind: ramp, distance: 60, vmax: 10, accel: 3}
    platoon:
      vehicles: 3
      controller: {gains: original, headway: 0.6}
    simulation: {dt: 0.001, duration: 15}
    """


@pytest.fixture
def small(tmp_path):
    path = tmp_path / "small.yaml"
    path.write_text(textwrap.dedent(SMALL))
    return path


def test_simulate_writes_outputs_and_json(small, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["simulate", str(small), "--out", str(out), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert sorted(p.name for p in out.iterdir()) == ["convoy.png", "summary.json", "summary.md", "trajectories.npz"]
    assert json.loads((out / "summary.json").read_text()) == doc
    assert doc["scenario"] == "small" and doc["n_vehicles"] == 3 and doc["dt_s"] == 0.001
    assert len(doc["vehicles"]) == 3
    for row in doc["vehicles"]:
        for key in ("peak_accel_mps2", "peak_decel_mps2", "peak_jerk_mps3", "peak_jerk_mps2_per_ms", "min_gap_m"):
            assert isinstance(row[key], float)
    last, first = doc["vehicles"][-1], doc["vehicles"][0]
    amp = max(last["peak_accel_mps2"], last["peak_decel_mps2"]) / max(first["peak_accel_mps2"], first["peak_decel_mps2"])
    assert doc["string_amplification"] == pytest.approx(amp)
    with np.load(out / "trajectories.npz") as data:
        assert data["time_s"][-1] == pytest.approx(15.0)
        assert data["a3_mps2"].max() == pytest.approx(doc["vehicles"][2]["peak_accel_mps2"])
    assert (out / "convoy.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_same_input_same_bytes_and_table_output(small, tmp_path, capsys):
    a, b = tmp_path / "a", tmp_path / "b"
    assert main(["simulate", str(small), "--out", str(a)]) == 0
    text = capsys.readouterr().out
    assert "| vehicle | peak accel [m/s^2] |" in text and "string amplification" in text
    assert main(["simulate", str(small), "--out", str(b)]) == 0
    for name in ("trajectories.npz", "summary.json", "convoy.png"):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
    # rerun into an existing folder replaces it
    assert main(["simulate", str(small), "--out", str(a), "--format", "csv", "--no-plot", "--every", "10"]) == 0
    assert sorted(p.name for p in a.iterdir()) == ["summary.json", "summary.md", "trajectories.csv"]
    rows = (a / "trajectories.csv").read_text().splitlines()
    assert len(rows) == 1 + 1501 and rows[2].startswith("0.01,")


def test_set_overrides_and_packaged_names(small, tmp_path, capsys):
    out = tmp_path / "o"
    assert main(["simulate", str(small), "--out", str(out), "--json", "--no-plot",
                 "--set", "platoon.vehicles=2", "--set", "platoon.controller.headway=0.8"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["n_vehicles"] == 2 and doc["controller"]["headway_s"] == 0.8
    assert main(["simulate", "--list"]) == 0
    assert capsys.readouterr().out.split() == ["fig05", "fig06", "fig07", "fig09", "fig14", "fig16", "fig18",
                                               "fig19", "fig20", "fig21"]


BAD = {
    "unknown key": ("platoon: {vehicles: 2, controler: {kp: 1}}", ["platoon.controler: unknown key (did you mean controller?)"]),
    "wrong type": ("platoon: {vehicles: two}", ["platoon.vehicles: must be an integer in 1..10,000 (the budget: the work grows as vehicles x samples), got 'two'"]),
    "negative lag": ("platoon: {vehicle: {lag: -0.5}}", ["platoon.vehicle.lag: must be > 0 s, got -0.5"]),
    "negative delay": ("platoon: {vehicle: {delay: -0.1}}", ["platoon.vehicle.delay: must be >= 0 s, got -0.1"]),
    "negative headway": ("platoon: {controller: {headway: -0.6}}", ["platoon.controller.headway: must be >= 0 s, got -0.6"]),
    "negative gain": ("platoon: {controller: {kp: -4, kd: -2}}", ["platoon.controller.kp: must be > 0 1/s^2, got -4",
                                                                  "platoon.controller.kd: must be >= 0 1/s, got -2"]),
    "zero vehicles": ("platoon: {vehicles: 0}", ["platoon.vehicles: must be an integer in 1..10,000 (the budget: the work grows as vehicles x samples), got 0"]),
    "dt vs delay": ("simulation: {dt: 0.003}", ["simulation.dt: 0.003 s does not divide the delay 0.1 s"]),
    "short duration": ("simulation: {duration: 5}", ["simulation.duration: must be >= the profile's duration"]),
    "missing cycle": ("profile: {kind: cycle, name: nedc}", ["profile.name: unknown cycle 'nedc'"]),
    "missing csv": ("profile: {kind: csv, file: gone.csv}", ["profile.file: no such file"]),
}


@pytest.mark.parametrize("case", list(BAD))
def test_bad_input_one_line_per_problem_exit_2_no_output(case, tmp_path, capsys):
    patch, expected = BAD[case]
    base = "profile: {kind: ramp, distance: 60, vmax: 10, accel: 3}\n"
    path = tmp_path / "bad.yaml"
    path.write_text(base + patch + "\n" if not patch.startswith("profile") else patch + "\n")
    out = tmp_path / "out"
    assert main(["simulate", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == len(expected)
    for line, want in zip(err, expected):
        assert line.startswith(str(path) + ": ") or line.startswith("bad.yaml: ") or "bad.yaml: " in line
        assert want in line
    assert not out.exists() and [p.name for p in tmp_path.iterdir()] == ["bad.yaml"]


def test_many_problems_at_once_and_usage_errors(tmp_path, capsys):
    path = tmp_path / "x.yaml"
    path.write_text("profile: {kind: ramp, accell: 3}\nplatoon: {vehicles: 0, vehicle: {lag: -1}}\n")
    assert main(["simulate", str(path), "--set", "simulation.dt=-1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert sorted(err) == sorted([f"{path}: profile.accell: unknown key (did you mean accel?)",
                                  f"{path}: platoon.vehicles: must be an integer in 1..10,000 (the budget: the work grows as vehicles x samples), got 0",
                                  f"{path}: platoon.vehicle.lag: must be > 0 s, got -1",
                                  "--set: simulation.dt: must be > 0 s, got -1"])
    for bad in (["--format", "xls"], ["--every", "0"]):
        with pytest.raises(SystemExit) as exc:
            main(["simulate", str(path), *bad])
        assert exc.value.code == 2
        assert len(capsys.readouterr().err.strip().splitlines()) == 1
    assert main(["simulate", "nosuchfig"]) == 2
    assert "nosuchfig: no such scenario file" in capsys.readouterr().err


def test_python_dash_m_entry_point(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "platoon", "simulate", "fig14", "--set", "platoon.vehicles=-1"],
                          capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert proc.stderr.strip() == "--set: platoon.vehicles: must be an integer in 1..10,000 (the budget: the work grows as vehicles x samples), got -1"
    assert not (tmp_path / "out").exists()


def _same_scenario(a, b) -> None:
    assert (a.name, a.description, a.dt, a.duration) == (b.name, b.description, b.dt, b.duration)
    assert a.platoon == b.platoon
    np.testing.assert_array_equal(a.profile.v, b.profile.v)
    np.testing.assert_array_equal(a.profile.a, b.profile.a)


@pytest.mark.parametrize("name", ["fig05", "fig09", "fig16", "fig19", "fig21"])
def test_show_prints_yaml_that_loads_into_the_same_scenario(name, tmp_path, capsys):
    from platoon.scenario import load_scenario

    assert main(["show", name]) == 0
    text = capsys.readouterr().out
    assert text.startswith(f"# {name}: resolved from") and "\nextends:" not in text
    saved = tmp_path / "copy.yaml"  # saved elsewhere: nothing may depend on the packaged folder
    saved.write_text(text)
    _same_scenario(load_scenario(saved), load_scenario(name))


def test_show_applies_set_and_keeps_a_csv_trace_found(tmp_path, capsys):
    from platoon.scenario import load_scenario

    (tmp_path / "data").mkdir()
    t = np.arange(0, 31.0)
    v = np.clip(np.minimum(t, 30 - t), 0, 8)
    (tmp_path / "data" / "trace.csv").write_text("time_s,speed_mps\n" + "".join(f"{a},{b}\n" for a, b in zip(t, v)))
    user = tmp_path / "user.yaml"
    user.write_text("extends: fig16\nprofile: {kind: csv, file: data/trace.csv, distance: null, vmax: null}\nsimulation: {duration: 60}\n")
    assert main(["show", str(user), "--set", "platoon.controller.headway=0.9", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["platoon"]["controller"]["headway"] == 0.9 and doc["simulation"] == {"dt": 0.001, "duration": 60}
    assert doc["profile"]["file"] == str(tmp_path / "data" / "trace.csv")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    assert main(["show", str(user), "--set", "platoon.controller.headway=0.9"]) == 0
    (elsewhere / "copy.yaml").write_text(capsys.readouterr().out)
    _same_scenario(load_scenario(elsewhere / "copy.yaml"),
                   load_scenario(user, overrides=["platoon.controller.headway=0.9"]))


def test_show_bad_input_and_list_json(tmp_path, capsys):
    assert main(["show", "nosuchscenario"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "nosuchscenario: no such scenario file" in err
    assert main(["show", "fig16", "--set", "platoon.controller.headway=-1"]) == 2
    assert "platoon.controller.headway: must be >= 0 s" in capsys.readouterr().err
    assert main(["simulate", "--list", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["name"] for r in rows][:2] == ["fig05", "fig06"] and len(rows) == 10
    assert all(r["file"] == f"{r['name']}.yaml" and r["description"].startswith("Fig") for r in rows)
