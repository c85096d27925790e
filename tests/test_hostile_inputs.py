"""A battery of hostile inputs across the three command lines and the Python API (issue 12, items 4-5).

The promise: bad input never produces a traceback or a half-written file. A command gets exit
status 2 and exactly one line on stderr naming the flag, file or key (and the allowed range),
and writes nothing; a library function raises a ValueError subclass naming the parameter.
Resource bombs are refused before anything is allocated.

Commands run in-process through each package's ``main(argv)`` (fast).
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np
import pytest

import evaluation.cli as ecli
import platoon.cli as pcli
import profiles
import profiles.cli as prcli
from profiles import ProfileLimits, VelocityProfile, comfort, cycles

BAD_NUMBERS = ["0", "-1", "nan", "inf", "1e-300", "1e308", "abc"]


# --------------------------------------------------------------------------------------------- helpers
def call(main, argv, capsys):
    try:
        rc = main(argv)
    except SystemExit as exc:
        rc = exc.code
    cap = capsys.readouterr()
    return rc, cap.err


def assert_refused(rc, err, *names):
    """Exit 2, one line on stderr, no traceback, the line naming one of `names`."""
    lines = err.strip().splitlines()
    assert rc == 2, (rc, err)
    assert "Traceback" not in err, err
    assert len(lines) == 1, err
    assert any(n.lower() in lines[0].lower() for n in names), (names, lines[0])


def assert_nothing_written(folder: Path, out: Path, before: set[str]):
    assert not out.exists(), f"{out} was written"
    left = {p.name for p in folder.iterdir()} - before
    assert not left, f"left behind: {left}"


def refused(main, argv, capsys, tmp_path, *names, out_name="out"):
    before = {p.name for p in tmp_path.iterdir()}
    rc, err = call(main, argv, capsys)
    assert_refused(rc, err, *names)
    assert_nothing_written(tmp_path, tmp_path / out_name, before)
    return err


def _flag_cases(flags_values, bad=BAD_NUMBERS, skip=()):
    return [(flag, v) for flag in flags_values for v in bad if (flag, v) not in skip]


# --------------------------------------------------------------------------------------------- profiles CLI
SHOW_FLAGS = {"--distance": "ramp", "--vmax": "ramp", "--accel": "ramp", "--decel": "ramp",
              "--peak-accel": "smooth", "--peak-decel": "smooth", "--rise-time": "smooth",
              "--fall-time": "smooth", "--dt": "ramp"}


@pytest.mark.parametrize("flag, value", _flag_cases(SHOW_FLAGS))
def test_profiles_export_numeric_flags(flag, value, capsys, tmp_path):
    """Each numeric flag of `profiles export` out of range: exit 2, nothing written."""
    out = tmp_path / "out.csv"
    refused(prcli.main, ["export", SHOW_FLAGS[flag], flag, value, "--out", str(out)], capsys, tmp_path,
            flag, "dt", "grid", out_name="out.csv")


OPT_FLAGS = ["--distance", "--vmax", "--amax", "--dmax", "--jmax", "--points", "--slack", "--time", "--intervals",
             "--max-iter"]
# in range of an open interval (0, x]: refused later, by the motion's grid or its feasibility
_OPT_IN_RANGE = {("--distance", "1e-300"), ("--vmax", "1e-300"), ("--time", "1e-300")}


@pytest.mark.parametrize("flag, value", _flag_cases(OPT_FLAGS, skip=_OPT_IN_RANGE))
def test_profiles_optimise_numeric_flags(flag, value, capsys, tmp_path):
    refused(prcli.main, ["optimise", flag, value, "--out", str(tmp_path / "out")], capsys, tmp_path, flag)


@pytest.mark.parametrize("argv, names", [
    (["optimise", "--intervals", "10000000"], ("--intervals", "5000")),
    (["optimise", "--points", "1000000"], ("--points", "500")),
    (["optimise", "--max-iter", "1000000000"], ("--max-iter",)),
    (["optimise", "--distance", "1e-300"], ("--distance",)),
    (["optimise", "--distance", "0.002", "--vmax", "1000", "--jmax", "1e4", "--amax", "1000"], ("--distance",)),
    (["optimise", "--distance", "0.001"], ("--distance",)),
    (["optimise", "--vmax", "1e-300"], ("grid", "budget")),
    (["optimise", "--time", "1e-300"], ("--time", "minimum")),
    (["optimise", "--time", "1e6", "--jmax", "2"], ("grid", "budget")),
    (["optimise", "--time", "40"], ("--time: infeasible", "52.9132")),
    (["optimise", "--time", "52.91321"], ("--time: infeasible",)),
    (["show", "ramp", "--dt", "100"], ("--dt",)),
    (["show", "ramp", "--dt", "5"], ("dt", "100 samples")),
    (["show", "us06", "--dt", "5"], ("dt", "sample step")),
    (["show", "ramp", "--dt", "1e-300"], ("dt", "budget")),
    (["show", "ramp", "--distance", "1e7", "--vmax", "1000", "--accel", "1e-3"], ("budget",)),
    (["show", "ramp", "--vmax", "1e308"], ("--vmax", "1000")),
    (["show", "ramp", "--accel", "1e-300"], ("--accel",)),
    (["show", "ramp", "--distance", "1e308"], ("--distance",)),
    (["show", "nosuch"], ("NAME",)),
    (["show", "ramp", "--peak-accel", "1"], ("--peak-accel",)),
    (["show", "smooth", "--peak-accel", "1", "--rise-time", "2"], ("rise_time", "peak_accel")),
    (["show", "--csv", "x.csv", "ramp"], ("NAME or --csv",)),
    (["export", "ramp", "--out", "OUT.txt"], ("--out",)),
    (["nosuchcommand"], ("invalid choice",)),
])
def test_profiles_resource_and_range_requests(argv, names, capsys, tmp_path):
    argv = [a.replace("OUT", str(tmp_path / "out")) for a in argv] + (
        ["--out", str(tmp_path / "out")] if argv[0] == "optimise" else [])
    refused(prcli.main, argv, capsys, tmp_path, *names)


# --------------------------------------------------------------------------------------------- files
def _write(kind: str, path: Path, good: str) -> Path:
    """A hostile file of `kind` at path (or a folder, or nothing)."""
    if kind == "empty":
        path.write_bytes(b"")
    elif kind == "binary":
        path.write_bytes(b"\x89PNG\r\n\x1a\n\xff\xfe\x00\x01" * 20)
    elif kind == "bom-garbage":
        path.write_bytes(b"\xef\xbb\xbf" + b"%%% not what it should be: [\n")
    elif kind == "truncated":
        path.write_text(good[: len(good) * 2 // 3])
    elif kind == "huge":
        with open(path, "wb") as fh:  # sparse: costs no disk, only its size counts
            fh.truncate(300 * 2**20)
    elif kind == "folder":
        path.mkdir()
    elif kind == "missing":
        pass
    return path


FILE_KINDS = ["empty", "binary", "bom-garbage", "truncated", "huge", "folder", "missing"]

GOOD_SCENARIO = ("description: a hostile test\nprofile:\n  kind: ramp\n  distance: 100\n  vmax: 10\n"
                 "platoon:\n  vehicles: 2\n  controller: {gains: new, headway: 0.6}\nsimulation:\n  dt: 0.01\n")
GOOD_TRACE = "time_s,speed_mps\n0,0\n1,1\n2,2\n3,3\n4,2\n5,1\n6,0.5\n7,0\n"
GOOD_LIMITS = Path(__file__).resolve().parent.parent.joinpath("evaluation", "data", "limits.yaml")


@pytest.mark.parametrize("kind", FILE_KINDS)
def test_platoon_simulate_scenario_file(kind, capsys, tmp_path):
    src = _write(kind, tmp_path / "sc.yaml", GOOD_SCENARIO)
    if kind == "truncated":  # cut inside a flow mapping: not valid YAML
        src.write_text(GOOD_SCENARIO.replace("headway: 0.6}", "headway: 0.6"))
    refused(pcli.main, ["simulate", str(src), "--out", str(tmp_path / "out"), "--no-plot"], capsys, tmp_path,
            "sc.yaml")


@pytest.mark.parametrize("kind", FILE_KINDS)
def test_evaluation_compare_scenario_file(kind, capsys, tmp_path):
    src = _write(kind, tmp_path / "sc.yaml", GOOD_SCENARIO)
    if kind == "truncated":
        src.write_text(GOOD_SCENARIO.replace("headway: 0.6}", "headway: 0.6"))
    refused(ecli.main, ["compare", str(src), "--out", str(tmp_path / "out")], capsys, tmp_path, "sc.yaml")


@pytest.mark.parametrize("kind", FILE_KINDS)
def test_profiles_show_speed_trace(kind, capsys, tmp_path):
    src = _write(kind, tmp_path / "trace.csv", GOOD_TRACE)
    refused(prcli.main, ["export", "--csv", str(src), "--out", str(tmp_path / "out.csv")], capsys, tmp_path,
            "trace.csv", out_name="out.csv")


@pytest.mark.parametrize("kind", FILE_KINDS)
def test_evaluation_limits_file(kind, capsys, tmp_path):
    src = _write(kind, tmp_path / "lim.yaml", GOOD_LIMITS.read_text())
    if kind == "truncated":  # cut inside the last key name
        lines = GOOD_LIMITS.read_text().splitlines()
        cut = max(i for i, line in enumerate(lines) if line.strip().startswith("best:"))
        src.write_text("\n".join(lines[:cut]) + "\n    be")
    refused(ecli.main, ["compare", "fig16", "--limits", str(src), "--out", str(tmp_path / "out")], capsys, tmp_path,
            "lim.yaml")


def _profile_files(tmp_path):
    prof = profiles.ramp(20.0, 5.0, dt=0.01)
    prof.to_csv(tmp_path / "good.csv")
    prof.to_json(tmp_path / "good.json")
    return (tmp_path / "good.csv").read_text(), (tmp_path / "good.json").read_text()


@pytest.mark.parametrize("kind", FILE_KINDS)
@pytest.mark.parametrize("reader", ["from_csv", "from_json", "read_csv"])
def test_api_file_readers(kind, reader, tmp_path):
    good_csv, good_json = _profile_files(tmp_path)
    good = {"from_csv": good_csv, "from_json": good_json, "read_csv": GOOD_TRACE}[reader]
    src = _write(kind, tmp_path / "bad.dat", good)
    fn = {"from_csv": VelocityProfile.from_csv, "from_json": VelocityProfile.from_json,
          "read_csv": cycles.read_csv}[reader]
    with pytest.raises(profiles.ProfileError, match="bad.dat") as info:
        fn(src)
    assert len(str(info.value).splitlines()) == 1


def test_binary_file_names_byte_and_offset(tmp_path):
    (tmp_path / "trace.csv").write_bytes(b"tim\xffe_s,speed_mps\n")
    with pytest.raises(profiles.ProfileError, match=r"trace.csv: not UTF-8 text \(byte 0xff at offset 3\)"):
        cycles.read_csv(tmp_path / "trace.csv")


def test_truncated_profile_csv_names_the_line(tmp_path):
    good_csv, _ = _profile_files(tmp_path)
    lines = good_csv.splitlines()
    (tmp_path / "cut.csv").write_text("\n".join(lines[:10]) + "\n" + lines[10][:5])
    with pytest.raises(profiles.ProfileError, match=r"cut.csv:11: expected 5 columns"):
        VelocityProfile.from_csv(tmp_path / "cut.csv")


@pytest.mark.parametrize("reader", ["from_csv", "read_csv"])
def test_bom_is_read(reader, tmp_path):
    """A BOM in front of a good file is not an error."""
    good_csv, _ = _profile_files(tmp_path)
    good = good_csv if reader == "from_csv" else GOOD_TRACE
    (tmp_path / "bom.csv").write_bytes(b"\xef\xbb\xbf" + good.encode())
    fn = VelocityProfile.from_csv if reader == "from_csv" else cycles.read_csv
    fn(tmp_path / "bom.csv")


def test_bom_scenario_is_read(tmp_path):
    import platoon

    (tmp_path / "sc.yaml").write_bytes(b"\xef\xbb\xbf" + GOOD_SCENARIO.encode())
    assert len(platoon.load_scenario(tmp_path / "sc.yaml").platoon.vehicles) == 2


# --------------------------------------------------------------------------------------------- YAML bombs
def _bomb(levels=9, width=9) -> str:
    lines = ["a0: &a0 [" + ",".join(['"lol"'] * width) + "]"]
    lines += [f"a{i}: &a{i} [" + ",".join([f"*a{i - 1}"] * width) + "]" for i in range(1, levels)]
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("body, what", [
    (_bomb(), "alias bomb"),
    ("a: &a x\n" + "".join(f"k{i}: *a\n" for i in range(150)), "more than 100 aliases"),
    (_bomb(5, 20), "alias bomb"),
    ("x: " + "[" * 5000 + "]" * 5000 + "\n", "nested"),
])
def test_yaml_alias_bomb_is_refused_quickly(body, what, capsys, tmp_path):
    (tmp_path / "bomb.yaml").write_text(body)
    err = refused(pcli.main, ["simulate", str(tmp_path / "bomb.yaml"), "--out", str(tmp_path / "out")], capsys,
                  tmp_path, "bomb.yaml")
    assert what in err or "not valid YAML" in err


def test_yaml_alias_bomb_in_a_set_value(capsys, tmp_path):
    bomb = "[&a 1, " + ", ".join(["*a"] * 150) + "]"
    err = refused(pcli.main, ["simulate", "fig16", "--out", str(tmp_path / "out"), "--set", f"platoon.vehicles={bomb}"],
                  capsys, tmp_path, "--set platoon.vehicles")
    assert "more than 100 aliases" in err


def test_huge_set_value_is_refused(capsys, tmp_path):
    refused(pcli.main, ["simulate", "fig16", "--out", str(tmp_path / "out"), "--set", "description=" + "x" * 20000],
            capsys, tmp_path, "--set description")


# --------------------------------------------------------------------------------------------- scenario keys
SET_CASES = [
    ("platoon.vehicles=abc", "platoon.vehicles"),
    ("platoon.vehicles=10000000", "platoon.vehicles"),
    ("platoon.vehicles=1.5", "platoon.vehicles"),
    ("platoon.vehicles=true", "platoon.vehicles"),
    ("platoon.vehicles=[1]", "platoon.vehicles"),
    ("simulation.duration=1000000", "duration"),
    ("simulation.duration=-1", "simulation.duration"),
    ("simulation.duration=abc", "simulation.duration"),
    ("simulation.dt=1e-9", "dt"),
    ("simulation.dt=abc", "simulation.dt"),
    ("simulation.dt=1e308", "dt"),
    ("simulation.dt=0", "dt"),
    ("platoon.controller.headway=abc", "platoon.controller.headway"),
    ("platoon.controller.headway=1e308", "platoon.controller.headway"),
    ("platoon.controller.headway=-1", "platoon.controller.headway"),
    ("platoon.controller.kp=1e308", "platoon.controller.kp"),
    ("platoon.controller.kp=abc", "platoon.controller.kp"),
    ("platoon.controller.kd=-1", "platoon.controller.kd"),
    ("platoon.controller.kd=[1, 2]", "platoon.controller.kd"),
    ("platoon.controller.gains=5", "platoon.controller.gains"),
    ("platoon.controller.feedforward=x", "platoon.controller.feedforward"),
    ("platoon.controller=5", "platoon.controller"),
    ("platoon.vehicle.lag=abc", "platoon.vehicle.lag"),
    ("platoon.vehicle.lag=-1", "platoon.vehicle.lag"),
    ("platoon.vehicle.length=nan", "platoon.vehicle.length"),
    ("platoon.vehicle.standstill_gap=[1]", "platoon.vehicle.standstill_gap"),
    ("platoon.vehicle=abc", "platoon.vehicle"),
    ("platoon.vehicle.colour=red", "platoon.vehicle.colour"),
    ("platoon.lead=3", "platoon.lead"),
    ("platoon.per_vehicle.1.vehicle.lag=abc", "platoon.per_vehicle.1.vehicle.lag"),
    ("platoon.per_vehicle.1.controller.kp=1e308", "platoon.per_vehicle.1.controller.kp"),
    ("platoon.per_vehicle.99.vehicle.lag=0.5", "platoon.per_vehicle.99"),
    ("platoon.per_vehicle.0.vehicle.lag=0.5", "platoon.per_vehicle.0"),
    ("platoon.per_vehicle.x.vehicle.lag=0.5", "platoon.per_vehicle.x"),
    ("platoon.per_vehicle=7", "platoon.per_vehicle"),
    ("profile.distance=1e308", "distance"),
    ("profile.distance=-5", "distance"),
    ("profile.vmax=abc", "profile.vmax"),
    ("profile.kind=42", "profile.kind"),
    ("profile=7", "profile"),
    ("platoon=[]", "platoon"),
    ("description=[1]", "description"),
    ("name=5", "name"),
    ("simulation=3", "simulation"),
    ("nosuchkey=1", "nosuchkey"),
    ("platoon.vehicles", "--set"),
    ("=1", "--set"),
]


@pytest.mark.parametrize("item, name", SET_CASES + [("platoon.vehicle.delay=1e308", "platoon.vehicle.delay")])
def test_set_on_a_packaged_scenario(item, name, capsys, tmp_path):
    refused(pcli.main, ["simulate", "fig16", "--out", str(tmp_path / "out"), "--no-plot", "--set", item], capsys,
            tmp_path, name)


@pytest.mark.parametrize("item, name", SET_CASES[:12] + SET_CASES[29:35])
def test_set_on_a_scenario_file(item, name, capsys, tmp_path):
    (tmp_path / "sc.yaml").write_text(GOOD_SCENARIO)
    refused(pcli.main, ["simulate", str(tmp_path / "sc.yaml"), "--out", str(tmp_path / "out"), "--no-plot",
                        "--set", item], capsys, tmp_path, name)


# --------------------------------------------------------------------------------------------- platoon design
DESIGN_FLAGS = ["--sigma", "--zeta", "--omega-max", "--kp", "--kd", "--headway", "--lag", "--delay"]
# inside an interval open at 0 (or closed at 0): valid values, not hostile
_DESIGN_IN_RANGE = {("--kp", "1e-300"), ("--zeta", "1e-300"), ("--sigma", "0"), ("--kd", "0"), ("--headway", "0"),
                    ("--delay", "0"), ("--sigma", "1e-300"), ("--kd", "1e-300"), ("--headway", "1e-300"),
                    ("--delay", "1e-300")}


@pytest.mark.parametrize("flag, value", _flag_cases(DESIGN_FLAGS, skip=_DESIGN_IN_RANGE))
def test_platoon_design_numeric_flags(flag, value, capsys, tmp_path):
    names = (flag, "omega_max") if flag == "--omega-max" else (flag,)
    refused(pcli.main, ["design", flag, value, "--out", str(tmp_path / "out")], capsys, tmp_path, *names)


@pytest.mark.parametrize("flag, value", [("--pade-order", "0"), ("--pade-order", "13"), ("--pade-order", "x"),
                                         ("--n-points", "1000000000"), ("--n-points", "2"), ("--n-points", "1.5"),
                                         ("--loop", "x"), ("--feedforward", "x")])
def test_platoon_design_other_flags(flag, value, capsys, tmp_path):
    refused(pcli.main, ["design", flag, value, "--out", str(tmp_path / "out")], capsys, tmp_path, flag)


# --------------------------------------------------------------------------------------------- evaluation
EVAL_FLAGS = ["--distance", "--vmax", "--amax", "--dmax", "--jmax", "--points"]


@pytest.mark.parametrize("flag, value", _flag_cases(EVAL_FLAGS, skip={("--distance", "1e-300"),
                                                                       ("--vmax", "1e-300")}))
def test_evaluation_pareto_numeric_flags(flag, value, capsys, tmp_path):
    refused(ecli.main, ["pareto", flag, value, "--out", str(tmp_path / "out")], capsys, tmp_path, flag)


@pytest.mark.parametrize("argv, names", [
    (["pareto", "--points", "1000000"], ("--points", "50")),
    (["report", "--points", "1000000"], ("--points", "50")),
    (["report", "--points", "0"], ("--points",)),
    (["pareto", "--objective", "x"], ("--objective",)),
    (["pareto", "--scenario", "nosuch.yaml"], ("nosuch.yaml",)),
    (["compare", "nosuch.yaml"], ("nosuch.yaml",)),
])
def test_evaluation_requests(argv, names, capsys, tmp_path):
    refused(ecli.main, argv + ["--out", str(tmp_path / "out")], capsys, tmp_path, *names)


# --------------------------------------------------------------------------------------------- unwritable, interrupted
def test_unwritable_out_profiles_export(capsys, tmp_path):
    (tmp_path / "file").write_text("x")
    rc, err = call(prcli.main, ["export", "ramp", "--dt", "0.01", "--out", str(tmp_path / "file" / "a.csv")], capsys)
    assert_refused(rc, err, "file")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]


def test_unwritable_out_profiles_optimise(capsys, tmp_path):
    (tmp_path / "file").write_text("x")
    for out in (tmp_path / "file", tmp_path / "file" / "sub"):
        rc, err = call(prcli.main, ["optimise", "--objective", "time", "--out", str(out)], capsys)
        assert_refused(rc, err, "--out", "file")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]


def test_unwritable_out_platoon_simulate(capsys, tmp_path):
    (tmp_path / "file").write_text("x")
    (tmp_path / "sc.yaml").write_text(GOOD_SCENARIO)
    rc, err = call(pcli.main, ["simulate", str(tmp_path / "sc.yaml"), "--no-plot", "--out",
                               str(tmp_path / "file" / "sub")], capsys)
    assert_refused(rc, err, "--out", "file")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file", "sc.yaml"]


def test_unwritable_out_platoon_design(capsys, tmp_path):
    (tmp_path / "file").write_text("x")
    rc, err = call(pcli.main, ["design", "--n-points", "16", "--out", str(tmp_path / "file" / "sub")], capsys)
    assert_refused(rc, err, "--out", "file")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]


def test_interrupted_profiles_export_leaves_nothing(capsys, tmp_path, monkeypatch):
    import profiles.fileio as fileio

    def boom():
        raise KeyboardInterrupt

    monkeypatch.setattr(fileio, "_umask", boom)  # called after the data is written, before the rename
    rc, err = call(prcli.main, ["export", "ramp", "--dt", "0.01", "--out", str(tmp_path / "out.csv")], capsys)
    assert rc == 130 and "interrupted" in err and len(err.strip().splitlines()) == 1
    assert list(tmp_path.iterdir()) == []


def test_interrupted_profiles_optimise_leaves_nothing(capsys, tmp_path, monkeypatch):
    import profiles.fileio as fileio

    def boom():
        raise KeyboardInterrupt

    monkeypatch.setattr(fileio, "_umask", boom)
    rc, err = call(prcli.main, ["optimise", "--objective", "time", "--out", str(tmp_path / "out")], capsys)
    assert rc == 130 and "interrupted" in err
    assert list(tmp_path.iterdir()) == []


def test_interrupted_platoon_design_leaves_nothing(capsys, tmp_path, monkeypatch):
    import profiles.fileio as fileio

    def boom():
        raise KeyboardInterrupt

    monkeypatch.setattr(fileio, "_umask", boom)
    rc, err = call(pcli.main, ["design", "--n-points", "16", "--out", str(tmp_path / "out")], capsys)
    assert rc == 2 and "interrupted" in err
    assert list(tmp_path.iterdir()) == []


def test_interrupted_profile_write_api_leaves_previous_file(tmp_path, monkeypatch):
    import profiles.fileio as fileio

    prof = profiles.ramp(20.0, 5.0, dt=0.01)
    prof.to_csv(tmp_path / "p.csv")
    before = (tmp_path / "p.csv").read_bytes()

    def boom():
        raise KeyboardInterrupt

    monkeypatch.setattr(fileio, "_umask", boom)
    with pytest.raises(KeyboardInterrupt):
        profiles.step(20.0, 5.0, dt=0.01).to_csv(tmp_path / "p.csv")
    assert (tmp_path / "p.csv").read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["p.csv"]


# --------------------------------------------------------------------------------------------- Python API
def _lim():
    return ProfileLimits(15.4, 2.5, 2.5)


def _optimal():
    from profiles import optimal

    return optimal


API_CASES = {
    "ramp('x')": lambda: profiles.ramp("x"),
    "ramp(1e308)": lambda: profiles.ramp(1e308),
    "ramp(vmax=1e308)": lambda: profiles.ramp(720, 1e308),
    "ramp(accel=1e-300)": lambda: profiles.ramp(accel=1e-300),
    "ramp(decel=nan)": lambda: profiles.ramp(decel=math.nan),
    "ramp(dt=100)": lambda: profiles.ramp(dt=100),
    "ramp(dt=5)": lambda: profiles.ramp(dt=5),
    "ramp(dt=[1])": lambda: profiles.ramp(dt=[1]),
    "ramp(dt=True)": lambda: profiles.ramp(dt=True),
    "step(vmax=None)": lambda: profiles.step(720, None),
    "step(dt=1e-300)": lambda: profiles.step(dt=1e-300),
    "cubic(rise_time=-1)": lambda: profiles.cubic(rise_time=-1),
    "cubic(rise_time=1e308)": lambda: profiles.cubic(rise_time=1e308),
    "cubic(both)": lambda: profiles.cubic(peak_accel=1, rise_time=1),
    "cubic(peak_decel='x')": lambda: profiles.cubic(peak_decel="x"),
    "table2(distance='x')": lambda: profiles.table2("x"),
    "to_grid([], [])": lambda: cycles.to_grid([], []),
    "to_grid(shapes)": lambda: cycles.to_grid([0, 1], [1]),
    "to_grid(2-D)": lambda: cycles.to_grid([[0, 1]], [[0, 1]]),
    "to_grid(str)": lambda: cycles.to_grid(["a", "b"], [0, 1]),
    "to_grid('abc')": lambda: cycles.to_grid("abc", "abc"),
    "to_grid(None)": lambda: cycles.to_grid(None, None),
    "to_grid(dt='x')": lambda: cycles.to_grid([0, 1], [0, 1], dt="x"),
    "to_grid(decreasing)": lambda: cycles.to_grid([1, 0], [0, 0]),
    "to_grid(negative v)": lambda: cycles.to_grid([0, 1], [0, -1]),
    "to_grid(nan)": lambda: cycles.to_grid([0, np.nan], [0, 1]),
    "to_grid(method)": lambda: cycles.to_grid([0, 1, 2], [0, 1, 0], method="cubic"),
    "to_grid(method list)": lambda: cycles.to_grid([0, 1, 2], [0, 1, 0], method=["x"]),
    "to_grid(dt > step)": lambda: cycles.to_grid([0, 1, 2], [0, 1, 0], dt=2),
    "to_grid(huge t)": lambda: cycles.to_grid([0, 1e300], [0, 0]),
    "load(123)": lambda: cycles.load(123),
    "load(None)": lambda: cycles.load(None),
    "load('nope')": lambda: cycles.load("nope"),
    "load('\\0')": lambda: cycles.load("a\0b"),
    "load('')": lambda: cycles.load(""),
    "load(dt=0)": lambda: cycles.load("us06", dt=0),
    "load(method=3)": lambda: cycles.load("us06", method=3),
    "read_csv(unit)": lambda: cycles.read_csv("x.csv", speed_unit="furlong"),
    "read_csv(123)": lambda: cycles.read_csv(123),
    "VP(shapes)": lambda: VelocityProfile(t=[0, 1], x=[0], v=[0, 1], a=[0, 0], j=[0, 0]),
    "VP(str)": lambda: VelocityProfile(t=["a", "b"], x=[0, 1], v=[0, 1], a=[0, 0], j=[0, 0]),
    "VP(None)": lambda: VelocityProfile(t=None, x=[0, 1], v=[0, 1], a=[0, 0], j=[0, 0]),
    "VP(ragged)": lambda: VelocityProfile(t=[0, [1, 2]], x=[0, 1], v=[0, 1], a=[0, 0], j=[0, 0]),
    "VP(2-D)": lambda: VelocityProfile(t=[[0, 1]], x=[[0, 1]], v=[[0, 1]], a=[[0, 0]], j=[[0, 0]]),
    "VP(t0)": lambda: VelocityProfile(t=[1, 2], x=[0, 1], v=[0, 1], a=[0, 0], j=[0, 0]),
    "VP(flat t)": lambda: VelocityProfile(t=[0, 0], x=[0, 1], v=[0, 1], a=[0, 0], j=[0, 0]),
    "VP(name)": lambda: VelocityProfile(t=[0, 1], x=[0, 1], v=[0, 1], a=[0, 0], j=[0, 0], name=3),
    "VP(smoothness)": lambda: VelocityProfile(t=[0, 1], x=[0, 1], v=[0, 1], a=[0, 0], j=[0, 0], smoothness="x"),
    "VP(meta)": lambda: VelocityProfile(t=[0, 1], x=[0, 1], v=[0, 1], a=[0, 0], j=[0, 0], meta=5),
    "VP(dict)": lambda: VelocityProfile(t={}, x=[0, 1], v=[0, 1], a=[0, 0], j=[0, 0]),
    "from_samples('abc')": lambda: VelocityProfile.from_samples("abc", [1]),
    "from_samples(v<0)": lambda: VelocityProfile.from_samples([0, 1, 2], [0, 1, -1]),
    "from_samples(x0)": lambda: VelocityProfile.from_samples([0, 1, 2], [0, 1, 1], x0="x"),
    "from_json(123)": lambda: VelocityProfile.from_json(123),
    "from_json('{')": lambda: VelocityProfile.from_json("{"),
    "from_json('{}')": lambda: VelocityProfile.from_json("{}"),
    "from_json(list)": lambda: VelocityProfile.from_json('{"t": "abc", "x": 1, "v": 1, "a": 1, "j": 1}'),
    "from_json(nested)": lambda: VelocityProfile.from_json('{"t": ' + "[" * 100000 + "]" * 100000 + "}"),
    "from_csv(None)": lambda: VelocityProfile.from_csv(None),
    "resample(0)": lambda: profiles.ramp(dt=0.01).resample(0),
    "resample('x')": lambda: profiles.ramp(dt=0.01).resample("x"),
    "resample(1e9)": lambda: profiles.ramp(dt=0.01).resample(1e9),
    "resample(1e-300)": lambda: profiles.ramp(dt=0.01).resample(1e-300),
    "at_time('x')": lambda: profiles.ramp(dt=0.01).at_time("x"),
    "at_time(nan)": lambda: profiles.ramp(dt=0.01).at_time(math.nan),
    "window('a', 2)": lambda: profiles.ramp(dt=0.01).window("a", 2),
    "window(5, 1)": lambda: profiles.ramp(dt=0.01).window(5, 1),
    "vdv('abc')": lambda: comfort.vdv("abc", 0.001),
    "vdv(dt='x')": lambda: comfort.vdv([1, 2], "x"),
    "vdv(2-D)": lambda: comfort.vdv([[1, 2]], 0.001),
    "vdv(nan)": lambda: comfort.vdv([1, math.nan], 0.001),
    "vdv(weighting list)": lambda: comfort.vdv([1, 2, 3], 0.001, weighting=["x"]),
    "vdv(weighting)": lambda: comfort.vdv([1, 2, 3], 0.001, weighting="zz"),
    "vdv(coarse)": lambda: comfort.vdv([1, 2, 3], 1.0),
    "jerk(None)": lambda: comfort.jerk(None, 0.001),
    "peak_jerk(dt=-1)": lambda: comfort.peak_jerk([1, 2], -1),
    "rms_jerk(dt=inf)": lambda: comfort.rms_jerk([1, 2], math.inf),
    "peak_jerk_per_sample({})": lambda: comfort.peak_jerk_per_sample({}),
    "limits('x')": lambda: ProfileLimits("x", 1, 1),
    "limits(1e308)": lambda: ProfileLimits(1e308, 1, 1),
    "limits(accel 1e-300)": lambda: ProfileLimits(15, 1e-300, 1),
    "limits(jerk 0)": lambda: ProfileLimits(15, 2, 2, 0),
    "limits(jerk 1e308)": lambda: ProfileLimits(15, 2, 2, 1e308),
    "limits(True)": lambda: ProfileLimits(True, 2, 2),
    "solve(n_intervals=1e7)": lambda: _optimal().solve_profile(720, _lim(), n_intervals=10_000_000),
    "solve(n_intervals=5.5)": lambda: _optimal().solve_profile(720, _lim(), n_intervals=5.5),
    "solve(limits='x')": lambda: _optimal().solve_profile(720, "limits"),
    "solve(objective=3)": lambda: _optimal().solve_profile(720, _lim(), objective=3),
    "solve(T below min)": lambda: _optimal().solve_profile(720, _lim(), travel_time=1.0),
    "solve(T huge)": lambda: _optimal().solve_profile(720, _lim(), travel_time=1e6),
    "solve(T 'x')": lambda: _optimal().solve_profile(720, _lim(), travel_time="x"),
    "solve(distance 1e-3)": lambda: _optimal().solve_profile(1e-3, _lim()),
    "solve(dt=100)": lambda: _optimal().solve_profile(720, _lim(), dt=100),
    "solve(max_iter=1e9)": lambda: _optimal().solve_profile(720, _lim(), max_iter=10**9),
    "optimise(points=1e6)": lambda: _optimal().optimise(720, _lim(), points=1_000_000),
    "optimise(points=2.5)": lambda: _optimal().optimise(720, _lim(), points=2.5),
    "optimise(points=True)": lambda: _optimal().optimise(720, _lim(), points=True),
    "optimise(slack=1e308)": lambda: _optimal().optimise(720, _lim(), slack=1e308),
    "optimise(slack=1)": lambda: _optimal().optimise(720, _lim(), slack=1),
    "optimise(warm_start='x')": lambda: _optimal().optimise(720, _lim(), warm_start="x"),
    "optimise(slack long)": lambda: _optimal().optimise(1e5, ProfileLimits(0.5, 2, 2), slack=100),
    "minimum_time(-1)": lambda: _optimal().minimum_time(-1, _lim()),
    "references(0)": lambda: profiles.front.references(0, 15.4),
}


@pytest.mark.parametrize("case", list(API_CASES))
def test_profiles_api(case):
    with pytest.raises(ValueError) as info:
        API_CASES[case]()
    assert isinstance(info.value, profiles.ProfileError), type(info.value)
    assert len(str(info.value).splitlines()) == 1


def _design():
    from platoon import design

    return design


def _model():
    from platoon import model

    return model


DESIGN_API = {
    "DSpec(sigma=1e308)": lambda: _design().DSpec(sigma=1e308),
    "DSpec(zeta='x')": lambda: _design().DSpec(zeta="x"),
    "DSpec(omega_max=nan)": lambda: _design().DSpec(omega_max=math.nan),
    "DSpec(omega_max=1e308)": lambda: _design().DSpec(omega_max=1e308),
    "DSpec(omega < sigma)": lambda: _design().DSpec(2.0, 0.8, 1.0),
    "run_design(n_points=1e9)": lambda: _design().run_design(n_points=10**9),
    "run_design(n_points=inf)": lambda: _design().run_design(n_points=math.inf),
    "run_design(vehicle='x')": lambda: _design().run_design(vehicle="x"),
    "run_design(spec=3)": lambda: _design().run_design(spec=3),
    "run_design(controller=None)": lambda: _design().run_design(controller=None),
    "char_poly(headway=1e308)": lambda: _design().characteristic_polynomial(headway=1e308),
    "char_poly(pade_order=0)": lambda: _design().characteristic_polynomial(pade_order=0),
    "char_poly(pade_order='x')": lambda: _design().characteristic_polynomial(pade_order="x"),
    "char_poly(loop='x')": lambda: _design().characteristic_polynomial(loop="x"),
    "string_stability('x')": lambda: _design().string_stability("x", _model().Controller.new()),
    "min_headway(h_max=1e308)": lambda: _design().min_string_stable_headway(
        _model().Vehicle(), _model().Controller.new(), h_max=1e308),
    "exact_roots(im_max=-1)": lambda: _design().exact_roots(_model().Vehicle(), _model().Controller.new(), im_max=-1),
    "d_stable_region(box)": lambda: _design().d_stable_region(_design().characteristic_polynomial(), box=(1, 0, 0, 1)),
    "d_stable_region(box='x')": lambda: _design().d_stable_region(_design().characteristic_polynomial(), box="abcd"),
    "d_stable_region(poly='x')": lambda: _design().d_stable_region("x"),
}


@pytest.mark.parametrize("case", list(DESIGN_API))
def test_design_api(case):
    with pytest.raises(ValueError) as info:
        DESIGN_API[case]()
    assert len(str(info.value).splitlines()) == 1


def _pareto():
    from evaluation import pareto

    return pareto


PARETO_API = {
    "points=1e6": dict(points=1_000_000),
    "points='x'": dict(points="x"),
    "points=1": dict(points=1),
    "distance=-1": dict(distance=-1),
    "distance=1e308": dict(distance=1e308),
    "vmax=inf": dict(vmax=math.inf),
    "objective='x'": dict(objective="x"),
    "max_jerk=0": dict(max_jerk=0),
    "max_accel=1e-300": dict(max_accel=1e-300),
    "convoy_max_jerk=1e308": dict(convoy_max_jerk=1e308),
    "limits='x'": dict(limits="x"),
    "base=nosuch": dict(base="nosuch.yaml"),
}


@pytest.mark.parametrize("case", list(PARETO_API))
def test_pareto_study_api(case):
    from evaluation.errors import EvaluationError

    with pytest.raises(ValueError) as info:
        _pareto().pareto_study(**PARETO_API[case])
    assert isinstance(info.value, (EvaluationError, profiles.ProfileError)) or "nosuch" in str(info.value)


def test_pareto_budget_is_the_cli_budget():
    assert _pareto().MAX_POINTS == ecli.MAX_POINTS


SCENARIO_API = {
    "load(123)": (123, ()),
    "overrides not str": ("fig16", (5,)),
    "alias bomb": ("fig16", ("platoon.vehicles=[&a 1, " + ",".join(["*a"] * 200) + "]",)),
}


@pytest.mark.parametrize("case", list(SCENARIO_API))
def test_load_scenario_api(case):
    import platoon

    src, over = SCENARIO_API[case]
    with pytest.raises(ValueError):
        platoon.load_scenario(src, overrides=list(over))


def test_the_battery_is_big_enough():
    """Issue 12 asks for at least 150 hostile inputs."""
    n = (len(_flag_cases(SHOW_FLAGS)) + len(_flag_cases(OPT_FLAGS, skip=_OPT_IN_RANGE)) + 24 + 4 * 7 + 3 * 7
         + len(SET_CASES) * 2 + len(API_CASES) + len(DESIGN_API) + len(PARETO_API))
    assert n >= 150


def test_json_key_is_named(tmp_path):
    (tmp_path / "p.json").write_text(json.dumps({"t": [0, 1], "x": [0, 1], "v": [0, 1], "a": [0, 0]}))
    with pytest.raises(profiles.ProfileError, match="p.json: not a profile JSON \\(missing key j\\)"):
        VelocityProfile.from_json(tmp_path / "p.json")
    assert os.path.exists(tmp_path / "p.json")
