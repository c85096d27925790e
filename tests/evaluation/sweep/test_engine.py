"""Running sweeps: a packaged case equals the simulator, the same table bit for bit from the
in-process scheduler, a LocalCluster and a two-worker cluster on 127.0.0.1, resume after SIGKILL
of the driver, completion after a worker is killed mid-run, and one-line errors with nothing written."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

import platoon
from evaluation import compare
from evaluation.cli import main as evaluation
from evaluation.sweep import SweepError, read_results, run

from .conftest import BIN, write_spec



@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The grid sweep run in this process: (spec file, table)."""
    from .conftest import GRID

    spec = write_spec(tmp_path_factory.mktemp("ref"), GRID)
    return spec, run(spec, scheduler="synchronous")


def test_table_columns_and_types(reference):
    _, df = reference
    assert len(df) == 12
    assert list(df.columns[:5]) == ["case_id", "case_index", "platoon.controller.kp", "platoon.controller.kd",
                                    "platoon.controller.headway"]
    assert list(df["case_id"]) == sorted(df["case_id"])
    assert str(df["collided"].dtype) == "boolean" and str(df["worst_vdv_mps175"].dtype) == "Float64"
    assert df["error"].isna().all()
    assert df["peak_gain"].notna().all() and df["min_headway_s"].isna().all()  # stability: fast
    # the paper's new gains: string stable from h = 1.2464 s on (platoon design)
    new = df[(df["platoon.controller.kp"] == 0.1609) & (df["platoon.controller.kd"] == 0.6575)]
    assert list(new.sort_values("platoon.controller.headway")["string_stable"]) == [False, True]


def test_packaged_case_equals_platoon_simulate():
    df = run({"base": "fig16", "axes": {"platoon.controller.headway": [0.6]}, "stability": "full"},
             scheduler="synchronous")
    sc = platoon.load_scenario("fig16")
    resp = platoon.simulate(sc.profile, sc.platoon, dt=sc.dt, duration=sc.duration)
    rows = compare.evaluate(resp)
    s = compare.convoy_summary(resp, rows)
    row = df.iloc[0]
    for key in ("worst_driveability_score", "mean_driveability_score", "worst_peak_jerk_mps3", "worst_vdv_mps175",
                "string_amplification", "min_gap_m", "min_time_gap_s", "last_arrival_time_s"):
        assert row[key] == s[key], key
    assert row["travel_time_s"] == sc.profile.travel_time
    assert row["peak_gain"] == pytest.approx(1.1476, abs=1e-4) and row["min_headway_s"] == pytest.approx(1.2464, abs=1e-3)
    assert not row["d_stable"] and row["d_stability_margin"] < 0  # the paper's gains are just outside D


def test_local_cluster_gives_the_same_table(reference, tmp_path):
    spec, ref = reference
    df = run(spec, tmp_path / "out", scheduler="local", workers=1)  # the two-process cluster below covers two
    pd.testing.assert_frame_equal(df, ref)
    pd.testing.assert_frame_equal(read_results(tmp_path / "out" / "results.parquet"), ref)


def test_two_worker_cluster_gives_the_same_table(reference, cluster, tmp_path):
    spec, ref = reference
    address, _ = cluster
    pd.testing.assert_frame_equal(run(spec, tmp_path / "out", scheduler=address), ref)


def test_worker_killed_mid_run_completes(reference, cluster, tmp_path):
    spec, ref = reference
    address, workers = cluster
    killed = []

    def kill_one(_msg: str) -> None:  # at the first finished chunk, while the others are in flight
        if not killed:
            os.kill(workers[0], signal.SIGKILL)
            killed.append(workers[0])

    df = run(spec, tmp_path / "out", scheduler=address, progress=kill_one)
    assert killed
    pd.testing.assert_frame_equal(df, ref)


def _driver(spec, out) -> None:  # the sweep in a forked child (no interpreter start-up to wait for)
    run(spec, out, scheduler="synchronous")
    os._exit(0)


def test_resume_after_sigkill_of_the_driver(reference, tmp_path):
    import multiprocessing

    spec, ref = reference
    spec1 = spec.parent / "one.yaml"  # one case a chunk: many chunks, and the kill lands between them
    spec1.write_text(spec.read_text().replace("chunk_size: 2", "chunk_size: 1"))
    out = tmp_path / "out"
    proc = multiprocessing.get_context("fork").Process(target=_driver, args=(spec1, out))
    proc.start()
    try:
        deadline = time.monotonic() + 60
        while len(list((out / "parts").glob("part-*.parquet")) if (out / "parts").is_dir() else []) < 3:
            assert proc.is_alive() and time.monotonic() < deadline, "the sweep ended before it could be killed"
            time.sleep(0.005)
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.join(10)
    before = {p.name: p.stat().st_mtime_ns for p in (out / "parts").glob("part-*.parquet")}
    assert 3 <= len(before) < 12 and not (out / "results.parquet").exists()
    # what a writer killed mid-write leaves (the kill above may or may not have): an old temporary
    # file is a dead writer's and goes; a fresh one may be a live driver's and stays
    stale, fresh = out / "parts" / ".part-0000011.parquet.dead.tmp", out / "parts" / ".part-0000011.parquet.live.tmp"
    for f in (stale, fresh):
        f.write_bytes(b"PAR1 half")
    old = time.time() - 3600
    os.utime(stale, (old, old))
    said: list[str] = []
    df = run(spec1, out, scheduler="synchronous", note=said.append)
    pd.testing.assert_frame_equal(df, ref)  # the chunking does not change the table
    assert said == [f"resuming in {out}: {len(before)} of 12 cases already done ({len(before)} of 12 chunks)"]
    assert {p.name: p.stat().st_mtime_ns for p in (out / "parts").glob("part-*.parquet") if p.name in before} == before
    assert not stale.exists() and fresh.exists()


def test_another_sweep_in_the_folder_is_refused(reference, tmp_path):
    spec, _ = reference
    run(spec, tmp_path / "out", scheduler="synchronous")
    with pytest.raises(SweepError, match="holds the results of another sweep"):
        run(spec, tmp_path / "out", scheduler="synchronous", overrides=["platoon.controller.feedforward=ideal"])


@pytest.mark.parametrize("argv, needle", [
    (["--scheduler", "tcp://127.0.0.1:9"], "cannot reach the scheduler"),
    (["--max-cases", "5"], "12 cases, more than --max-cases 5"),
    (["--set", "platoon.controler.kp=1"], "unknown key (did you mean controller?)"),
])
def test_bad_input_one_line_exit_2_nothing_written(reference, tmp_path, capsys, monkeypatch, argv, needle):
    from evaluation.sweep import engine

    monkeypatch.setattr(engine, "CONNECT_TIMEOUT", 1.0)
    spec, _ = reference
    out = tmp_path / "out"
    assert evaluation(["sweep", str(spec), "--out", str(out), "--quiet", *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0], err
    assert not out.exists()


def test_cli_runs_and_plots(reference, tmp_path, capsys):
    spec, ref = reference
    out = tmp_path / "out"
    assert evaluation(["sweep", str(spec), "--out", str(out), "--scheduler", "synchronous", "--quiet", "--csv"]) == 0
    assert "12 cases, 0 failed" in capsys.readouterr().out
    assert (out / "results.csv").is_file()
    pd.testing.assert_frame_equal(read_results(out / "results.parquet"), ref)
    # the same command again: every chunk is done, and it says so (a note: shown unless --quiet)
    assert evaluation(["sweep", str(spec), "--out", str(out), "--scheduler", "synchronous"]) == 0
    assert f"evaluation sweep: resuming in {out}: 12 of 12 cases already done (6 of 6 chunks)" in capsys.readouterr().err
    assert evaluation(["sweep", "plot", str(out / "results.parquet"), "--out", str(tmp_path / "figs")]) == 0
    assert [p.name for p in (tmp_path / "figs").glob("*.png")] == ["gain_plane_worst_driveability_score.png"]
    assert evaluation(["sweep", "plot", str(out / "results.parquet"), "--measure", "nope"]) == 2


def test_compare_takes_set(capsys):
    assert evaluation(["compare", "fig16", "--set", "platoon.vehicles=2", "--json"]) == 0
    assert '"n_vehicles": 2' in capsys.readouterr().out


def test_profile_axis_with_optimised_leads_and_vehicle_rows(tmp_path):
    spec = write_spec(tmp_path, "base: tiny.yaml\naxes:\n  profile.kind: [ramp, smooth, optimal, convoy-optimal]\n"
                                "stability: none\nper_vehicle: true\n")
    df = run(spec, tmp_path / "out", scheduler="synchronous")
    assert df["error"].isna().all(), list(df["error"])
    t = dict(zip(df["profile.kind"], df["travel_time_s"]))
    # optimised leads within the smooth profile's travel time (their jerk limit raised as evaluation.pareto does)
    assert t["optimal"] <= t["smooth"] + 2e-3 and t["convoy-optimal"] <= t["smooth"] and t["ramp"] < t["smooth"]
    jerk = dict(zip(df["profile.kind"], df["worst_peak_jerk_mps3"]))
    assert jerk["convoy-optimal"] < jerk["smooth"]  # it minimises the worst follower's peak jerk
    veh = read_results(tmp_path / "out" / "vehicles.parquet")
    assert len(veh) == 2 * len(df) and set(veh["case_id"]) == set(df["case_id"])


def test_a_worker_without_the_toolkit_is_one_line(reference, tmp_path):
    """A worker whose Python cannot import the toolkit (a shadowing package on its path)."""
    import json

    spec, _ = reference
    shadow = tmp_path / "shadow" / "evaluation"
    shadow.mkdir(parents=True)
    (shadow / "__init__.py").write_text("raise ImportError('no toolkit on this worker')\n")
    sched_file = tmp_path / "scheduler.json"
    env = {**os.environ, "PYTHONPATH": str(shadow.parent)}
    procs = []
    try:
        procs.append(subprocess.Popen([str(BIN / "dask"), "scheduler", "--host", "127.0.0.1", "--port", "0",
                                       "--no-dashboard", "--scheduler-file", str(sched_file)],
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True))
        deadline = time.monotonic() + 30
        while not sched_file.is_file():
            assert time.monotonic() < deadline
            time.sleep(0.05)
        address = json.loads(sched_file.read_text())["address"]
        procs.append(subprocess.Popen([str(BIN / "dask"), "worker", address, "--host", "127.0.0.1", "--nthreads", "1",
                                       "--no-nanny", "--no-dashboard"], stdout=subprocess.DEVNULL,
                                      stderr=subprocess.DEVNULL, env=env, start_new_session=True))
        with pytest.raises(SweepError) as exc:
            run(spec, tmp_path / "out", scheduler=address)
        assert len(exc.value.problems) == 1 and "cannot import the toolkit" in exc.value.problems[0]
        assert not (tmp_path / "out").exists()
    finally:
        for p in procs:
            p.send_signal(signal.SIGKILL)
            p.wait(timeout=10)
