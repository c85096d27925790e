"""Tests of ``platoon design`` (platoon/design_cli.py): JSON contract, bad input, --out folder."""
from __future__ import annotations

import argparse
import hashlib
import json
import os

import pytest

from platoon import design_cli


def _run(argv, capsys):
    parser = argparse.ArgumentParser(prog="platoon")
    sub = parser.add_subparsers(dest="command", required=True)
    design_cli.add_parser(sub)
    try:
        args = parser.parse_args(["design"] + argv)
        code = args.func(args)
    except SystemExit as exc:  # argparse errors
        code = exc.code
    out = capsys.readouterr()
    return code, out.out, out.err


def test_json_contract_paper_defaults(capsys):
    code, out, err = _run(["--sigma", "0.5", "--zeta", "0.866", "--bandwidth", "20", "--json"], capsys)
    assert code == 0 and err == ""
    d = json.loads(out)
    pg = d["paper_gains"]
    assert pg["kp"] == 0.1609 and pg["kd"] == 0.6575 and pg["inside"] is False
    assert all(len(p) == 2 for p in pg["poles"]) and len(pg["poles"]) == 4
    assert abs(min(p[0] for p in pg["poles"]) + 20.1427) < 1e-3
    rec = d["recommended"]
    assert {"kp", "kd", "poles"} <= set(rec)
    ss = d["string_stability"]
    assert {"peak_gain", "peak_freq_rad_s", "min_headway_s"} <= set(ss)
    assert d["region"]["empty"] is True
    assert d["model"]["loop"] == "kg" and d["model"]["pade_order"] == 1


def test_hkg_loop_recommended_inside(capsys):
    code, out, _ = _run(["--loop", "hkg", "--headway", "0.6", "--feedforward", "ideal", "--points", "150", "--json"],
                        capsys)
    assert code == 0
    d = json.loads(out)
    assert d["region"]["empty"] is False and d["recommended"]["inside"] is True
    assert d["string_stability"]["peak_gain"] == pytest.approx(1.0)
    # Plumbing: the CLI reports the library's numbers for the configured controller.
    from platoon.stability import min_string_stable_headway

    assert d["string_stability"]["min_headway_s"] == min_string_stable_headway(0.1609, 0.6575, "ideal")


def test_text_summary(capsys):
    code, out, _ = _run(["--loop", "hkg", "--kp", "4", "--kd", "2", "--headway", "0.3", "--feedforward", "none",
                         "--points", "150"],
                        capsys)
    assert code == 0
    assert "D-stable set: kP in" in out and "recommended" in out and "NOT string stable" in out
    assert "given gains: kP 4.0000" in out


@pytest.mark.parametrize("argv,flag", [
    (["--sigma", "-0.1"], "--sigma"),
    (["--zeta", "0"], "--zeta"),
    (["--zeta", "1.01"], "--zeta"),
    (["--bandwidth", "0.5"], "--bandwidth"),
    (["--sigma", "2", "--bandwidth", "1.5"], "--bandwidth"),
    (["--kp", "-1"], "--kp"),
    (["--kd", "-0.5"], "--kd"),
    (["--headway", "-1"], "--headway"),
    (["--lag", "nan"], "--lag"),
    (["--pade", "0"], "--pade"),
    (["--kp", "abc"], "--kp"),
    (["--loop", "hk"], "--loop"),
    (["--feedforward", "perfect"], "--feedforward"),
])
def test_bad_input_one_line_exit_2(argv, flag, capsys, tmp_path):
    out_dir = tmp_path / "out"
    code, out, err = _run(argv + ["--out", str(out_dir)], capsys)
    assert code == 2
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and flag in lines[0] and "Traceback" not in err
    assert not out_dir.exists() and os.listdir(tmp_path) == []


def _digest(folder):
    return {f: hashlib.sha256((folder / f).read_bytes()).hexdigest() for f in sorted(os.listdir(folder))}


def test_out_folder_atomic_and_reproducible(capsys, tmp_path):
    out_dir = tmp_path / "design"
    argv = ["--loop", "hkg", "--points", "120", "--out", str(out_dir), "--json"]
    code, out, _ = _run(argv, capsys)
    assert code == 0
    files = sorted(os.listdir(out_dir))
    assert files == ["design.json", "poles.png", "region.png", "string_gain.png", "string_set.png"]
    assert json.loads((out_dir / "design.json").read_text()) == json.loads(out)
    first = _digest(out_dir)
    code, _, _ = _run(argv, capsys)  # over an existing folder: replaced whole, bit for bit equal
    assert code == 0 and _digest(out_dir) == first
    assert sorted(os.listdir(tmp_path)) == ["design"]  # no temporary folders left behind


def test_main_entry_point(capsys):
    assert design_cli.main(["--loop", "hkg", "--points", "60", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["model"]["loop"] == "hkg"


def test_registered_in_platoon_cli(capsys):
    import platoon.cli as cli
    assert cli.main(["design", "--loop", "hkg", "--points", "60", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["recommended"]["inside"] is True
    assert cli.main(["design", "--zeta", "2"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--zeta" in err[0]


def test_kp_kd_zero_is_analysed_not_an_error(capsys):
    # The double root at s = 0 (kP = kD = 0) is counted with its multiplicity by exact_roots.
    code, out, err = _run(["--kp", "0", "--kd", "0", "--points", "60", "--json"], capsys)
    assert code == 0, err
    d = json.loads(out)
    assert d["string_stability"]["internally_stable"] is False
    assert d["recommended"]["kp"] >= 0 and d["recommended"]["kd"] >= 0
