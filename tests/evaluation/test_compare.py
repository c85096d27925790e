"""`evaluation.compare`: rows from a convoy response, and the table writers."""

import csv
import io
import json
import math
from types import SimpleNamespace

import numpy as np
import pytest

from evaluation import compare as c
from evaluation.errors import EvaluationError
from platoon.response import string_amplification, vehicle_summary
from profiles.output import jsonable

DT = 1e-3


def fake_response():
    """Two vehicles with hand-made traces (same shapes as platoon.ConvoyResponse)."""
    t = np.round(np.arange(14001) * DT, 12)
    a1 = np.interp(t, [0, 1.0, 1.5, 2.5, 10.0, 11.0, 12.0], [0, 3.0, 1.0, 2.0, 2.0, -2.0, 0.0])
    a2 = np.interp(t, [0, 0.5, 1.5, 2.0, 10.0, 11.0, 12.0], [0, 0, 2.0, 2.0, 2.0, -2.0, 0.0])
    v = np.vstack([np.cumsum(a1) * DT, np.cumsum(a2) * DT])
    v[:, -2000:] = 0.0                       # at rest from t = 12 s
    gap = np.vstack([np.full_like(t, 20.0), np.linspace(20.0, 8.0, t.size)])
    lead = SimpleNamespace(t=t, v=np.r_[0.0, np.ones(t.size - 1)], a=np.r_[0.0, np.ones(t.size - 1)])
    a = np.vstack([a1, a2])
    # the simulator's summaries of these traces (the acceleration held one step past the horizon)
    summaries = tuple(vehicle_summary(i + 1, t, v[i], a[i], a[i][-1], float(gap[i].min()), DT) for i in range(2))
    amp = string_amplification(summaries[0]["peak_abs_accel_mps2"], summaries[-1]["peak_abs_accel_mps2"])
    return SimpleNamespace(t=t, a=a, v=v, gap=gap, lead=lead, collided=np.array([False, False]), summaries=summaries,
                           string_amplification=amp)


def test_rows_carry_hand_computed_measures():
    rows = c.evaluate(fake_response(), scenario="hand")
    assert [r["vehicle"] for r in rows] == [1, 2]
    r1, r2 = rows
    assert r1["scenario"] == "hand"
    assert r1["kick_mps2"] == pytest.approx(2.0)                   # 3 -> 1 within 2 s of the peak
    assert r1["response_time_s"] == pytest.approx(1 / 6, abs=1e-9)  # 0.5 on a 3 m/s^3 rise
    assert r2["response_time_s"] == pytest.approx(0.5 + 0.25, abs=1e-9)
    assert r2["initial_bump_mps3"] == pytest.approx(1.8 / 1.4, rel=1e-9)  # 0.9 * 2 reached at 1.4 s
    assert r1["min_gap_m"] == 20.0 and r2["min_gap_m"] == pytest.approx(8.0)
    assert r1["arrival_time_s"] == pytest.approx(12.0, abs=2 * DT)
    assert r1["peak_jerk_mps2_per_ms"] == pytest.approx(r1["peak_jerk_mps3"] * 1e-3)
    for r in rows:
        assert all(0.0 <= r[k] <= 10.0 for k in r if k.startswith("score_"))
        assert 0.0 <= r["driveability_score"] <= 10.0


def test_request_time_is_the_lead_start():
    resp = fake_response()
    assert c.request_time(resp) == 0.0
    lead = resp.lead
    lead.v = np.where(resp.t < 3.0, 0.0, 1.0)
    lead.a = np.zeros_like(resp.t)
    assert c.request_time(resp) == pytest.approx(3.0 - DT)


def test_convoy_summary():
    resp = fake_response()
    rows = c.evaluate(resp)
    s = c.convoy_summary(resp, rows)
    assert s["string_amplification"] == pytest.approx(2.0 / 3.0)
    assert s["min_gap_m"] == pytest.approx(8.0) and s["collided"] is False
    assert s["worst_peak_jerk_mps3"] == max(r["peak_jerk_mps3"] for r in rows)


def test_empty_and_nan_traces_are_errors():
    resp = fake_response()
    resp.a = resp.a.copy()
    resp.a[1, 500] = np.nan
    with pytest.raises(EvaluationError, match="NaN"):
        c.evaluate(resp)
    resp.a = np.zeros((0, resp.t.size))
    with pytest.raises(EvaluationError, match="no vehicles"):
        c.evaluate(resp)


def test_rows_take_the_simulator_summary_and_agree_with_platoon_simulate():
    """One definition per quantity: the kinematic numbers and the arrival of a row are the
    simulator's (fig16: vehicle 5 arrives at the same time in both, 79.779 s)."""
    import platoon

    (res,) = c.compare(["fig16"])
    for row, summary in zip(res.rows, res.response.summary()):
        for key in c.SUMMARY_KEYS:
            assert row[key] == summary[key], key
    assert res.rows[-1]["arrival_time_s"] == pytest.approx(79.779, abs=1e-9)
    assert res.summary["last_arrival_time_s"] == res.rows[-1]["arrival_time_s"]
    assert res.summary["string_amplification"] == res.response.string_amplification
    sc = platoon.load_scenario("fig16")
    assert [s["arrival_time_s"] for s in sc.simulate(store=False).summary()] == [r["arrival_time_s"] for r in res.rows]


def test_markdown_csv_and_json_writers(tmp_path):
    rows = [{"scenario": "s", "vehicle": 1, "x_m": 1.0 / 3.0, "y_s": math.inf, "z": None},
            {"scenario": "s", "vehicle": 2, "x_m": 2.5e-4, "y_s": 2.0, "z": True}]
    md = c.to_markdown(rows)
    assert md.splitlines()[0] == "| scenario | vehicle | x_m | y_s | z |"
    assert "| s | 1 | 0.3333 | inf | - |" in md
    assert "| s | 2 | 0.00025 | 2 | yes |" in md
    c.to_csv(rows, tmp_path / "t.csv")
    back = list(csv.DictReader(io.StringIO((tmp_path / "t.csv").read_text())))
    assert float(back[0]["x_m"]) == 1.0 / 3.0            # full precision
    assert back[0]["y_s"] == "inf" and back[0]["z"] == ""
    doc = json.dumps(jsonable({"rows": rows, "n": np.int64(3), "f": np.float64(np.nan)}), allow_nan=False)
    assert json.loads(doc)["rows"][0]["y_s"] is None


def test_compare_packaged_scenarios():
    results = c.compare(["fig09", "fig16"])
    rows = c.all_rows(results)
    assert [r["scenario"] for r in rows] == ["fig09"] * 5 + ["fig16"] * 5
    # Later vehicles start later: response time grows strictly along the convoy (propagation).
    for res in results:
        rt = [r["response_time_s"] for r in res.rows]
        assert all(b > a for a, b in zip(rt, rt[1:]))
        # measures of the real simulation agree with a direct computation on its arrays
        a = res.response.a
        assert [r["peak_jerk_mps3"] for r in res.rows] == pytest.approx(list(np.abs(res.response.j).max(axis=1)))
        assert [r["peak_jerk_mps3"] for r in res.rows] == pytest.approx(list(np.abs(np.diff(a, axis=1)).max(axis=1) / DT))
        assert [r["peak_abs_accel_mps2"] for r in res.rows] == pytest.approx(list(np.abs(a).max(axis=1)))


def test_cruise_lead_has_no_gap_for_vehicle_one(tmp_path):
    sc = tmp_path / "cruise.yaml"
    sc.write_text("profile: {kind: smooth, distance: 200, vmax: 10}\nplatoon: {vehicles: 2, lead: cruise}\n")
    (res,) = c.compare([sc])
    assert res.rows[0]["min_gap_m"] is None and res.rows[1]["min_gap_m"] > 0
    assert res.summary["min_gap_m"] == res.rows[1]["min_gap_m"]
    assert "| - |" in c.to_markdown(list(res.rows), c.MARKDOWN_COLUMNS)


def test_unstored_response_is_an_error():
    resp = fake_response()
    resp.a = None
    with pytest.raises(EvaluationError, match="not stored"):
        c.evaluate(resp)


def test_rows_without_trajectories_equal_the_stored_rows_bit_for_bit(monkeypatch):
    """run_scenario(store=False): each vehicle measured as the simulator finishes it, on one
    thread or two, gives the stored path's rows and summary exactly (fig16 at 1 ms; fig09 at
    2 ms, where Wd is not taken, and at 5 ms, where neither Wd nor the VDV's band is; a divergent
    and a colliding convoy)."""
    import platoon

    cases = [("fig16", []), ("fig09", ["simulation.dt=0.002"]), ("fig09", ["simulation.dt=0.005"]),
             ("fig07", ["platoon.controller.kp=40", "platoon.controller.kd=0.01", "platoon.vehicles=3"]),
             ("fig07", ["platoon.vehicle.standstill_gap=0.5", "platoon.controller.headway=0.1"])]
    for name, overrides in cases:
        sc = platoon.load_scenario(name, overrides=overrides)
        stored = c.run_scenario(sc)
        for threads in ("1", "2"):
            monkeypatch.setenv("PLATOON_THREADS", threads)
            fast = c.run_scenario(sc, store=False)
            assert not fast.response.stored
            assert _bits(fast.rows) == _bits(stored.rows), (name, overrides, threads)
            assert _bits(fast.summary) == _bits(stored.summary)


def _bits(x):
    """x with every float as its exact bit pattern (so that -0.0, nan and the last bit count)."""
    if isinstance(x, float):
        return ("float", x.hex())
    if isinstance(x, dict):
        return {k: _bits(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_bits(v) for v in x]
    return x


def test_evaluate_of_an_unstored_response_needs_its_measures():
    import platoon

    sc = platoon.load_scenario("fig16", overrides=["platoon.vehicles=2", "simulation.dt=0.01"])
    bare = platoon.simulate(sc.profile, sc.platoon, dt=sc.dt, store=False)
    with pytest.raises(EvaluationError, match="not stored"):
        c.evaluate(bare)
    measured = platoon.simulate(sc.profile, sc.platoon, dt=sc.dt, store=False, on_vehicle=c.VehicleMeasurer())
    assert len(measured.vehicle_results) == 2 and len(c.evaluate(measured)) == 2
    with pytest.raises(EvaluationError, match="t_request"):
        c.evaluate(measured, t_request=1.0)


def test_evaluate_validates_each_trace_with_the_measures_messages():
    resp = fake_response()
    resp.t = resp.t.copy()
    resp.t[100] = resp.t[99]
    with pytest.raises(EvaluationError, match="strictly increasing"):
        c.evaluate(resp)
    resp = fake_response()
    resp.gap = resp.gap.copy()
    resp.gap[1, 7] = np.inf
    with pytest.raises(EvaluationError, match="gap and v"):
        c.evaluate(resp)


def test_rows_without_numba_kernels_are_the_same(monkeypatch):
    """Where numba is missing, the measures run as NumPy/scipy code: the same rows bit for bit."""
    import platoon
    from evaluation import _scans as scans
    from platoon import response
    from profiles import comfort

    for overrides in (["platoon.vehicles=2"], ["platoon.vehicles=2", "simulation.dt=0.005"],
                      ["platoon.controller.kp=40", "platoon.controller.kd=0.01", "platoon.vehicles=3"]):
        sc = platoon.load_scenario("fig07", overrides=overrides)
        compiled = c.run_scenario(sc, store=False)
        with monkeypatch.context() as m:
            for module, name in ((comfort, "_sos_kernel"), (comfort, "_pair_kernel"), (comfort, "_pass_kernel"),
                                 (comfort, "_sums_kernel"), (scans, "_scan_kernel"), (scans, "_gap_kernel"),
                                 (response, "_finish_kernel")):
                m.setattr(module, name, lambda: None)
            assert _bits(c.run_scenario(sc, store=False).rows) == _bits(compiled.rows), overrides
            assert _bits(c.run_scenario(sc).rows) == _bits(compiled.rows), overrides


@pytest.mark.parametrize("n, k", [(10, -1), (1000, 0), (1000, 999), (100_000, 256), (100_000, 5000), (5, 3)])
def test_first_departure_in_chunks_is_the_first_nonzero_sample(n, k):
    """`request_time`'s chunked search finds what one pass over the whole lead finds."""
    v, a = np.zeros(n), np.zeros(n)
    if k >= 0:
        (a if k % 2 else v)[k] = 1e-300
    ref = np.flatnonzero((v != 0.0) | (a != 0.0))
    assert c._first_departure(v, a) == (int(ref[0]) if ref.size else -1)


def test_rows_under_numba_disable_jit_are_the_compiled_rows():
    """NUMBA_DISABLE_JIT=1 (every kernel its Python source or the NumPy path): the same rows, bit
    for bit, as the compiled kernels give in this process (a small case: the recursion then
    runs as Python)."""
    import os
    import subprocess
    import sys

    import platoon

    overrides = ["platoon.vehicles=2", "simulation.dt=0.001", "profile.distance=60", "profile.vmax=8"]
    code = ("import json, platoon; from evaluation import compare as c; "
            f"sc = platoon.load_scenario('fig07', overrides={overrides!r}); "
            "rows = c.run_scenario(sc, store=False).rows; "
            "print(json.dumps([{k: v.hex() if isinstance(v, float) else v for k, v in r.items()} for r in rows]))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300,
                          env={**os.environ, "NUMBA_DISABLE_JIT": "1"})
    assert proc.returncode == 0, proc.stderr[-2000:]
    rows = c.run_scenario(platoon.load_scenario("fig07", overrides=overrides), store=False).rows
    want = [{k: v.hex() if isinstance(v, float) else v for k, v in r.items()} for r in rows]
    assert json.loads(proc.stdout.strip().splitlines()[-1]) == want
