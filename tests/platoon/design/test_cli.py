"""Tests of ``platoon design`` (platoon/design/cli.py): JSON contract, bad input, --out folder."""
from __future__ import annotations

import hashlib
import json
import os

import pytest

from platoon.design import cli as design_cli
from platoon.design import min_string_stable_headway
from platoon.model import Controller, Vehicle
from profiles.cliutil import OneLineParser


def _run(argv, capsys):
    parser = OneLineParser(prog="platoon")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=OneLineParser)
    design_cli.add_parser(sub)
    try:
        args = parser.parse_args(["design"] + argv)
        code = args.func(args)
    except SystemExit as exc:  # argparse errors
        code = exc.code
    out = capsys.readouterr()
    return code, out.out, out.err


def test_json_contract_paper_defaults(capsys):
    code, out, err = _run(["--sigma", "0.5", "--zeta", "0.866", "--omega-max", "20", "--json"], capsys)
    assert code == 0 and err == ""
    d = json.loads(out)
    pg = d["paper_gains"]
    assert pg["kp_1ps2"] == 0.1609 and pg["kd_1ps"] == 0.6575 and pg["inside"] is False
    assert all(len(p) == 2 for p in pg["poles_1ps"]) and len(pg["poles_1ps"]) == 4
    assert abs(min(p[0] for p in pg["poles_1ps"]) + 20.1427) < 1e-3
    rec = d["recommended"]
    assert {"kp_1ps2", "kd_1ps", "poles_1ps", "criterion", "score"} <= set(rec)
    ss = d["string_stability"]
    assert {"peak_gain", "peak_freq_radps", "min_headway_s"} <= set(ss)
    assert d["spec"] == {"sigma_1ps": 0.5, "zeta": 0.866, "theta_deg": pytest.approx(30.0, abs=0.01),
                         "omega_max_radps": 20.0}
    assert 20.10 < d["region"]["min_feasible_omega_max_radps"] < 20.15
    assert d["region"]["empty"] is True
    assert d["model"]["loop"] == "kg" and d["model"]["pade_order"] == 1


def test_hkg_loop_recommended_inside(capsys):
    code, out, _ = _run(["--loop", "hkg", "--headway", "0.6", "--feedforward", "ideal", "--n-points", "150", "--json"],
                        capsys)
    assert code == 0
    d = json.loads(out)
    assert d["region"]["empty"] is False and d["recommended"]["inside"] is True
    assert d["string_stability"]["peak_gain"] == pytest.approx(1.0)
    # Plumbing: the CLI reports the library's numbers for the configured controller.
    assert d["string_stability"]["min_headway_s"] == min_string_stable_headway(Vehicle(), Controller.new(0.6, "ideal"))


def test_text_summary(capsys):
    code, out, _ = _run(["--loop", "hkg", "--kp", "4", "--kd", "2", "--headway", "0.3", "--feedforward", "none",
                         "--n-points", "150"],
                        capsys)
    assert code == 0
    assert "D-stable set: kP in" in out and "recommended" in out and "NOT string stable" in out
    assert "given gains: kP 4.0000" in out


@pytest.mark.parametrize("argv,flag", [
    (["--sigma", "-0.1"], "--sigma"),
    (["--zeta", "0"], "--zeta"),
    (["--zeta", "1.01"], "--zeta"),
    (["--zeta", "2"], "--zeta"),
    (["--omega-max", "0"], "--omega-max"),
    (["--sigma", "2", "--omega-max", "1.5"], "--omega-max"),  # a library check (omega_max > sigma)
    (["--kp", "-1"], "--kp"),
    (["--kp", "0"], "--kp"),
    (["--kp", "nan"], "--kp"),
    (["--kd", "-0.5"], "--kd"),
    (["--headway", "-1"], "--headway"),
    (["--feedforward", "ideal", "--headway", "0"], "--headway"),  # a model check (Controller)
    (["--lag", "nan"], "--lag"),
    (["--lag", "0"], "--lag"),
    (["--delay", "-0.1"], "--delay"),
    (["--pade-order", "0"], "--pade-order"),
    (["--pade", "0"], "--pade-order"),  # argparse accepts the unambiguous prefix
    (["--n-points", "3"], "--n-points"),
    (["--kp", "abc"], "--kp"),
    (["--loop", "hk"], "--loop"),
    (["--feedforward", "perfect"], "--feedforward"),
])
def test_bad_input_one_line_exit_2(argv, flag, capsys, tmp_path):
    """One line naming the flag (argparse) or the parameter the flag sets (library), exit 2, no files."""
    out_dir = tmp_path / "out"
    code, out, err = _run(argv + ["--out", str(out_dir)], capsys)
    assert code == 2
    assert out == ""
    lines = err.strip().splitlines()
    param = flag.lstrip("-").replace("-", "_")
    assert len(lines) == 1 and (flag in lines[0] or f"error: {param}:" in lines[0]) and "Traceback" not in err
    assert not out_dir.exists() and os.listdir(tmp_path) == []


def _digest(folder):
    return {f: hashlib.sha256((folder / f).read_bytes()).hexdigest() for f in sorted(os.listdir(folder))}


def test_out_folder_atomic_and_reproducible(capsys, tmp_path):
    out_dir = tmp_path / "design"
    argv = ["--loop", "hkg", "--n-points", "120", "--out", str(out_dir), "--json"]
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
    assert design_cli.main(["--loop", "hkg", "--n-points", "60", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["model"]["loop"] == "hkg"


def test_registered_in_platoon_cli(capsys):
    from platoon import cli
    assert cli.main(["design", "--loop", "hkg", "--n-points", "60", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["recommended"]["inside"] is True
    try:
        code = cli.main(["design", "--zeta", "2"])
    except SystemExit as exc:  # argparse's error exits
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--zeta" in err[0]


def test_json_keys_carry_units(capsys):
    """Every dimensional key ends in its unit; the dimensionless ones are listed here."""
    code, out, _ = _run(["--loop", "hkg", "--n-points", "60", "--json"], capsys)
    d = json.loads(out)
    units = ("_s", "_1ps", "_1ps2", "_1ps3", "_radps", "_deg")
    plain = {"spec", "zeta", "model", "pade_order", "loop", "feedforward", "polynomial_degree", "coefficients",
             "base", "kp", "kd", "region", "empty", "window", "boundaries", "name", "kind", "label", "n_points",
             "active_boundaries", "n_loops", "n_test_points", "closed", "clipped_by_window", "paper_gains", "gains",
             "recommended", "inside", "margins", "min_damping", "damping_margin", "distance_to_boundaries",
             "criterion", "score", "string_stability", "peak_gain", "internally_stable", "string_stable",
             "real_sigma", "real_omega", "complex_sigma", "complex_theta", "complex_omega", "infinite"}

    def keys(obj, path=""):
        if isinstance(obj, dict):
            for k, v in obj.items():
                yield k, path
                yield from keys(v, f"{path}/{k}")
        elif isinstance(obj, list):
            for v in obj:
                yield from keys(v, path)

    for k, path in keys(d):
        # "coefficients/kp" are polynomial coefficients (mixed units per power), not gains
        assert k.endswith(units) or k in plain, f"{path}/{k}"


def test_the_flags_of_before_the_rename_still_work(capsys):
    """--bandwidth, --pade and --points (the names before they were spelt as the library's
    parameters) are aliases of --omega-max, --pade-order and --n-points: same output."""
    from platoon.cli import main

    assert main(["design", "--omega-max", "20.5", "--pade-order", "1", "--n-points", "200", "--json"]) == 0
    new = capsys.readouterr().out
    assert main(["design", "--bandwidth", "20.5", "--pade", "1", "--points", "200", "--json"]) == 0
    assert capsys.readouterr().out == new
