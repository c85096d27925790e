"""The sweep file: strict checks (one line each, with suggestions), axis values, combination
modes, counts and seeds, lazy generation and stable case ids."""

from __future__ import annotations

import numpy as np
import pytest

from evaluation.sweep import SweepError, load_spec
from evaluation.sweep.cases import CaseSet, base_config, case_id, resolve_config
from evaluation.sweep.engine import make_plan
from evaluation.scoring import default_limits

from .conftest import write_spec


def spec_of(tmp_path, body: str):
    return load_spec(write_spec(tmp_path, body))


def problems(tmp_path, body: str) -> list[str]:
    with pytest.raises(SweepError) as exc:
        sp = spec_of(tmp_path, body)
        make_plan(sp, default_limits())
    return exc.value.problems


def test_unknown_keys_suggest(tmp_path):
    got = problems(tmp_path, "base: tiny.yaml\naxs: {}\naxes:\n  platoon.controller.kpp: [1]\n  platoon.vehicle.lagg: [1]\n")
    assert any("axs: unknown key (did you mean axes?)" in p for p in got)
    assert any("platoon.controller.kpp: unknown scenario key (did you mean platoon.controller.kp?)" in p for p in got)
    assert any("did you mean platoon.vehicle.lag?" in p for p in got)
    assert all("\n" not in p for p in got)


@pytest.mark.parametrize("axes, needle", [
    ("platoon.controller.kp: []", "empty"),
    ("platoon.controller.kp: {linspase: [0, 1, 3]}", "did you mean linspace?"),
    ("platoon.controller.kp: {range: [1, 0, 0.1]}", "the step must be non-zero and point from start to stop"),
    ("platoon.controller.kp: {logspace: [0, 1, 3]}", "must be > 0"),
    ("platoon.controller.kp: {linspace: [0, 1, 0]}", "count must be an integer"),
    ("platoon.controller.kp: {uniform: [0.1, 1]}", "need mode random or latin"),
    ("profile.kind: [smoth]", "did you mean smooth?"),
    ("platoon.per_vehicle.x.vehicle.lag: [0.5]", "vehicle number must be an integer"),
])
def test_axis_errors(tmp_path, axes, needle):
    got = problems(tmp_path, f"base: tiny.yaml\naxes:\n  {axes}\n")
    assert any(needle in p for p in got), got


def test_modes_and_base_errors(tmp_path):
    assert any("mode: must be one of grid, zip, random, latin" in p and "did you mean grid?" in p
               for p in problems(tmp_path, "base: tiny.yaml\nmode: gird\naxes: {platoon.vehicles: [1]}\n"))
    assert any("n: missing" in p for p in problems(tmp_path, "base: tiny.yaml\nmode: random\naxes: {platoon.vehicles: [1]}\n"))
    assert any("zip mode needs axes of one length" in p for p in problems(
        tmp_path, "base: tiny.yaml\nmode: zip\naxes: {platoon.vehicles: [1, 2], platoon.controller.kp: [1]}\n"))
    assert any("base: " in p and "no such scenario file" in p
               for p in problems(tmp_path, "base: nosuch.yaml\naxes: {platoon.vehicles: [1]}\n"))


def test_bad_values_are_named_by_axis(tmp_path):
    got = problems(tmp_path, "base: tiny.yaml\naxes:\n  platoon.controller.kp: [0.5, -1.0]\n  platoon.vehicles: [2, 0]\n")
    assert any(p.startswith(f"{tmp_path.name}") or "axes: platoon.controller.kp = -1.0:" in p for p in got)
    assert any("axes: platoon.controller.kp = -1.0:" in p for p in got)
    assert any("axes: platoon.vehicles = 0:" in p for p in got)


def test_values_of_generators(tmp_path):
    sp = spec_of(tmp_path, "base: tiny.yaml\naxes:\n  platoon.controller.kp: {range: [0.1, 0.5, 0.1]}\n"
                           "  platoon.controller.kd: {linspace: [1, 2, 3]}\n  platoon.vehicle.lag: {logspace: [0.1, 10, 3]}\n"
                           "  platoon.vehicles: {range: [1, 5, 2]}\n")
    kp, kd, lag, n = sp.axes
    assert kp.values == (0.1, 0.2, 0.3, 0.4, 0.5)
    assert kd.values == (1.0, 1.5, 2.0)
    assert lag.values == (0.1, 1.0, 10.0)
    assert n.values == (1, 3, 5) and n.dtype() == "int64"
    assert sp.n_cases() == 5 * 3 * 3 * 3


def test_grid_order_zip_and_counts(tmp_path):
    sp = spec_of(tmp_path, "base: tiny.yaml\naxes:\n  platoon.controller.kp: [1, 2, 3]\n  platoon.controller.kd: [0.5, 0.7]\n")
    cs = CaseSet(sp, base_config(sp)[0])
    assert len(cs) == 6
    assert [cs.params(i) for i in range(6)] == [(1, 0.5), (1, 0.7), (2, 0.5), (2, 0.7), (3, 0.5), (3, 0.7)]
    sz = spec_of(tmp_path, "base: tiny.yaml\nmode: zip\naxes:\n  platoon.controller.kp: [1, 2, 3]\n  platoon.controller.kd: [4, 5, 6]\n")
    cz = CaseSet(sz, base_config(sz)[0])
    assert [cz.params(i) for i in range(3)] == [(1, 4), (2, 5), (3, 6)]
    assert [len(r) for _, r in cs.chunks(4)] == [4, 2]


@pytest.mark.parametrize("mode", ["random", "latin"])
def test_random_and_latin_seeds(tmp_path, mode):
    body = (f"base: tiny.yaml\nmode: {mode}\nn: 50\nseed: SEED\naxes:\n  platoon.controller.kp: {{uniform: [0.1, 1.0]}}\n"
            "  platoon.controller.headway: {loguniform: [0.3, 3.0]}\n  profile.kind: [step, ramp, smooth]\n")
    a = spec_of(tmp_path, body.replace("SEED", "7"))
    b = spec_of(tmp_path, body.replace("SEED", "7"))
    c = spec_of(tmp_path, body.replace("SEED", "8"))
    pa, pb, pc = ([CaseSet(s, base_config(s)[0]).params(i) for i in range(50)] for s in (a, b, c))
    assert pa == pb and pa != pc and len(pa) == 50
    kp = np.array([p[0] for p in pa])
    h = np.array([p[1] for p in pa])
    assert kp.min() >= 0.1 and kp.max() <= 1.0 and h.min() >= 0.3 and h.max() <= 3.0
    assert {p[2] for p in pa} == {"step", "ramp", "smooth"}
    if mode == "latin":  # one sample in each of the n strata of every axis
        assert sorted(np.floor((kp - 0.1) / 0.9 * 50).astype(int)) == list(range(50))
        assert sorted(np.floor(np.log(h / 0.3) / np.log(10) * 50).astype(int)) == list(range(50))


def test_case_ids_are_stable_and_follow_the_scenario(tmp_path):
    sp = spec_of(tmp_path, "base: tiny.yaml\naxes:\n  platoon.controller.headway: [0.6, 0.9]\n  profile.kind: [ramp, smooth]\n")
    cfg = base_config(sp)[0]
    ids = [CaseSet(sp, cfg, "s").case(i).case_id for i in range(4)]
    assert ids == [CaseSet(sp, cfg, "s").case(i).case_id for i in range(4)]
    assert len(set(ids)) == 4 and all(len(i) == 16 for i in ids)
    assert CaseSet(sp, cfg, "other salt").case(0).case_id != ids[0]
    # the id is the hash of the resolved scenario: the same configuration written otherwise hashes alike
    c = resolve_config(cfg, sp, (0.6, "ramp"))
    assert c["profile"] == {"kind": "ramp", "distance": 100.0, "vmax": 10.0}
    assert case_id(dict(reversed(list(c.items()))), "s") == ids[0]


def test_per_vehicle_keys_and_set(tmp_path):
    sp = load_spec(write_spec(tmp_path, "base: tiny.yaml\nset: {platoon.vehicles: 3}\naxes:\n"
                                        "  platoon.per_vehicle.2.vehicle.lag: [0.3, 0.7]\n"),
                   ["platoon.controller.headway=0.9"])
    plan, cs = make_plan(sp, default_limits())
    cfg = cs.config(cs.params(1))
    assert cfg["platoon"]["vehicles"] == 3 and cfg["platoon"]["controller"]["headway"] == 0.9
    assert cfg["platoon"]["per_vehicle"] == {2: {"vehicle": {"lag": 0.7}}}


def test_lazy_generation_holds_no_case_list(tmp_path):
    sp = spec_of(tmp_path, "base: tiny.yaml\naxes:\n  platoon.controller.kp: {linspace: [0.1, 4, 1000]}\n"
                           "  platoon.controller.kd: {linspace: [0.1, 4, 1000]}\n")
    cs = CaseSet(sp, base_config(sp)[0])
    assert len(cs) == 10**6
    assert cs.params(10**6 - 1) == (4.0, 4.0)
    assert cs.case(123456).index == 123456


def test_fast_ids_equal_the_hash_of_the_resolved_scenario(tmp_path):
    sp = spec_of(tmp_path, "base: tiny.yaml\naxes:\n  platoon.controller.kp: [0.5, 1.0]\n"
                           "  platoon.per_vehicle.2.vehicle.lag: [0.3, 0.7]\n  profile.kind: [ramp, optimal]\n")
    cs = CaseSet(sp, base_config(sp)[0], "salt")
    assert all(cs.case(i).case_id == case_id(cs.config(cs.params(i)), "salt") for i in range(len(cs)))
