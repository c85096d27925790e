"""`platoon.load_scenario`: packaged scenarios, composition, overrides and the strict schema."""

from __future__ import annotations

import textwrap

import numpy as np
import pytest

import profiles
from platoon import Controller, ScenarioError, load_scenario
from platoon.composition import packaged_names, scenario_folder

FIGURES = ["fig05", "fig06", "fig07", "fig09", "fig14", "fig16", "fig18", "fig19", "fig20", "fig21"]
EXPECT = {  # figure: (profile, gains, headway) as the issue lists them
    "fig05": ("ramp", "original", 0.3), "fig06": ("smooth", "original", 0.3),
    "fig07": ("ramp", "original", 0.6), "fig09": ("smooth", "original", 0.6),
    "fig14": ("ramp", "new", 0.6), "fig16": ("smooth", "new", 0.6),
    "fig18": ("us06", "original", 0.6), "fig19": ("us06", "new", 0.6),
    "fig20": ("us06", "original", 0.6), "fig21": ("us06", "new", 0.6),
}


def write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def test_every_paper_figure_is_packaged():
    assert packaged_names() == FIGURES


@pytest.mark.parametrize("name", ["fig05", "fig07", "fig14", "fig16", "fig20"])
def test_packaged_scenarios_match_the_issue(name):
    scen = load_scenario(name)
    prof, gains, h = EXPECT[name]
    ctl = scen.platoon.controllers[0]
    assert scen.name == name and scen.description.startswith("Figure")
    assert scen.profile.name == prof and scen.dt == 1e-3 and scen.platoon.n == 5
    assert ctl == getattr(Controller, gains)(headway=h)
    assert scen.platoon.vehicles[0].lag == 0.5 and scen.platoon.vehicles[0].delay == 0.1
    if prof == "ramp":
        assert scen.profile.peak_accel == pytest.approx(3.0) and scen.profile.distance == pytest.approx(720.0)
    if name == "fig20":
        assert scen.profile.duration == pytest.approx(60.0) and scen.duration == pytest.approx(60.0)
    # same as a scenario addressed by path
    assert load_scenario(scen.source).platoon == scen.platoon


def test_extends_overrides_and_null(tmp_path):
    write(tmp_path, "base.yaml", """
        platoon:
          vehicles: 3
          vehicle: {lag: 0.4, delay: 0.05}
          controller: {gains: original, headway: 0.6}
        simulation: {dt: 0.005}
        """)
    child = write(tmp_path, "child.yaml", """
        extends: base.yaml
        description: a child
        profile: {kind: smooth, distance: 200, vmax: 12}
        platoon:
          vehicle: {lag: 0.3}
          controller: {kd: 1.5}
        simulation: {dt: null}
        """)
    scen = load_scenario(child)
    veh, ctl = scen.platoon.vehicles[0], scen.platoon.controllers[0]
    assert (veh.lag, veh.delay) == (0.3, 0.05)         # child wins, base kept
    assert (ctl.kp, ctl.kd, ctl.headway) == (4.0, 1.5, 0.6)  # explicit kd overrides the gain set
    assert scen.dt == 1e-3                              # null: back to the default
    assert scen.profile.distance == pytest.approx(200.0) and scen.name == "child"
    over = load_scenario(child, ["platoon.vehicles=2", "platoon.controller.gains=new", "simulation.duration=60",
                                 "platoon.per_vehicle.2.vehicle.lag=0.9", "platoon.lead=cruise",
                                 "platoon.cruise.kp=2.0"])
    assert over.platoon.n == 2 and over.duration == 60.0 and over.platoon.lead == "cruise"
    assert over.platoon.cruise_kp == 2.0
    assert over.platoon.controllers[0].kp == 0.1609 and over.platoon.controllers[0].kd == 1.5
    assert over.platoon.vehicles[1].lag == 0.9 and over.platoon.vehicles[0].lag == 0.3


def test_all_problems_reported_at_once_with_file_and_key(tmp_path):
    path = write(tmp_path, "bad.yaml", """
        profile: {kind: ramp, distance: -5, peak_accel: 2}
        platoon:
          vehicles: 0
          controler: {kp: 1}
          vehicle: {lag: -0.5, delay: "soon"}
          controller: {headway: -1, feedforward: filterd, kp: -2}
        simulation: {dt: 0.003, duraton: 5}
        """)
    with pytest.raises(ScenarioError) as exc:
        load_scenario(path)
    src = str(path) if not str(path).startswith("/") else None
    lines = exc.value.problems
    text = "\n".join(lines)
    for expected in ("platoon.controler: unknown key (did you mean controller?)",
                     "simulation.duraton: unknown key (did you mean duration?)",
                     "profile.peak_accel: not used by this kind (used by kind smooth)",
                     "profile.distance: must be > 0 m, got -5",
                     "platoon.vehicles: must be an integer in 1..10,000 (the budget: the work grows as vehicles x samples), got 0",
                     "platoon.vehicle.lag: must be > 0 s, got -0.5",
                     "platoon.vehicle.delay: must be a number >= 0 s, got 'soon'",
                     "platoon.controller.headway: must be >= 0 s, got -1",
                     "platoon.controller.feedforward: must be one of none, filtered, ideal, got 'filterd' "
                     "(did you mean filtered?)",
                     "platoon.controller.kp: must be > 0 1/s^2, got -2"):
        assert expected in text
    assert all(line.split(": ")[0].endswith("bad.yaml") for line in lines)
    assert len(lines) == len(set(lines)) >= 10
    del src


def test_dt_delay_duration_and_files(tmp_path):
    path = write(tmp_path, "s.yaml", """
        profile: {kind: ramp}
        simulation: {dt: 0.003, duration: 10}
        """)
    with pytest.raises(ScenarioError) as exc:
        load_scenario(path)
    text = str(exc.value)
    assert "simulation.dt: 0.003 s does not divide the delay 0.1 s" in text
    with pytest.raises(ScenarioError, match=r"simulation.duration: must be >= the profile's duration 55.7\d* s, got 10 s"):
        load_scenario(path, ["simulation.dt=0.001"])
    missing = write(tmp_path, "m.yaml", "profile: {kind: csv, file: nothere.csv}\n")
    with pytest.raises(ScenarioError, match=r"m.yaml: profile.file: no such file .*nothere.csv"):
        load_scenario(missing)
    cyc = write(tmp_path, "c.yaml", "profile: {kind: cycle, name: us07}\n")
    with pytest.raises(ScenarioError, match=r"profile.name: unknown cycle 'us07'.*\(did you mean us06\?\)"):
        load_scenario(cyc)
    kind = write(tmp_path, "k.yaml", "profile: {kind: rmp}\n")
    with pytest.raises(ScenarioError, match=r"profile.kind: unknown kind 'rmp'.*did you mean ramp"):
        load_scenario(kind)
    with pytest.raises(ScenarioError, match="fig99: no such scenario file, and no packaged scenario"):
        load_scenario("fig99")
    with pytest.raises(ScenarioError, match=r"--set: platoon.vehicle.lagg: unknown key \(did you mean lag\?\)"):
        load_scenario("fig14", ["platoon.vehicle.lagg=1"])
    with pytest.raises(ScenarioError, match="--set platoon: expected key=value"):
        load_scenario("fig14", ["platoon"])
    yml = write(tmp_path, "y.yaml", "profile: [kind: ramp\n")
    with pytest.raises(ScenarioError, match=r"y.yaml: line \d+: not valid YAML \(expected ',' or ']'"):
        load_scenario(yml)
    loop = write(tmp_path, "loop.yaml", "extends: loop.yaml\n")
    with pytest.raises(ScenarioError, match="extends: circular"):
        load_scenario(loop)


def test_csv_and_cycle_window(tmp_path):
    t = np.arange(0, 41.0)
    v = np.clip(np.minimum(t, 40 - t), 0, 10.0)
    (tmp_path / "data").mkdir()
    (tmp_path / "data" / "trace.csv").write_text("time_s,speed_mps\n" + "\n".join(f"{a:g},{b:g}" for a, b in zip(t, v)))
    path = write(tmp_path, "csv.yaml", """
        profile: {kind: csv, file: data/trace.csv, window: [0, 30]}
        platoon: {vehicles: 2}
        """)
    scen = load_scenario(path)
    ref = profiles.cycles.load(str(tmp_path / "data" / "trace.csv"), 1e-3).window(0, 30)
    np.testing.assert_array_equal(scen.profile.v, ref.v)
    assert scen.duration == pytest.approx(30.0)  # window ends moving: no tail
    res = scen.simulate(store=False)
    assert len(res.summary()) == 2
    us06 = load_scenario("fig21").profile
    full = profiles.cycles.load("us06", 1e-3)
    np.testing.assert_array_equal(us06.v, full.v[: us06.n_samples])


def test_optimal_profile_kind(tmp_path):
    path = write(tmp_path, "opt.yaml", """
        profile:
          kind: optimal
          distance: 100
          limits: {max_speed: 10, max_accel: 2.0, max_decel: 2.0, max_jerk: 2.0}
          objective: jerk
        platoon: {vehicles: 2}
        """)
    scen = load_scenario(path)
    assert scen.profile.distance == pytest.approx(100.0, rel=1e-3)
    assert scen.profile.peak_accel <= 2.0 + 1e-6
    bad = write(tmp_path, "opt2.yaml", "profile: {kind: optimal, distance: 100, limits: {max_speed: 10}}\n")
    with pytest.raises(ScenarioError) as exc:
        load_scenario(bad)
    assert "profile.limits.max_accel: missing" in str(exc.value)
    assert "profile.limits.max_decel: missing" in str(exc.value)


def test_exponent_floats_read_as_numbers(tmp_path):
    # YAML 1.1 (PyYAML's default) reads 1e-3 as a string; scenarios take it as 0.001 s.
    (tmp_path / "s.yaml").write_text(f"extends: {scenario_folder() / 'fig14.yaml'}\nsimulation: {{dt: 1e-3}}\n")
    sc = load_scenario(tmp_path / "s.yaml")
    assert sc.dt == 0.001
    assert load_scenario("fig14", ["simulation.dt=5e-3"]).dt == 0.005


def test_a_users_scenario_extends_a_packaged_one_by_name(tmp_path):
    """``extends: base.yaml`` / ``extends: fig16`` from a folder of one's own take the packaged
    scenario; a local file of the same name wins; an unknown name is one line naming both."""
    import platoon

    (tmp_path / "mine.yaml").write_text("extends: fig16\nplatoon: {vehicles: 3}\n")
    mine = platoon.load_scenario(tmp_path / "mine.yaml")
    assert mine.platoon.n == 3 and mine.platoon.controllers[0].kp == 0.1609 and mine.profile.name == "smooth"
    (tmp_path / "from_base.yaml").write_text("extends: base.yaml\nprofile: {kind: step, distance: 100, vmax: 10}\n")
    assert platoon.load_scenario(tmp_path / "from_base.yaml").platoon.n == 5
    (tmp_path / "fig16.yaml").write_text("extends: base.yaml\nprofile: {kind: ramp, distance: 100, vmax: 10}\n")
    assert platoon.load_scenario(tmp_path / "mine.yaml").profile.name == "ramp"  # the local fig16 wins
    (tmp_path / "bad.yaml").write_text("extends: nosuch\n")
    with pytest.raises(platoon.ScenarioError, match=r"bad.yaml: extends: no such file .*nosuch, and no packaged"):
        platoon.load_scenario(tmp_path / "bad.yaml")
