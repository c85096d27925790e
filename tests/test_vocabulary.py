"""Every key the commands emit (JSON documents and CSV headers) is in docs/vocabulary.md, and
every dimensional key ends in its unit (issue: one vocabulary for outputs)."""

import contextlib
import csv
import io
import json
import re
from pathlib import Path

import numpy as np
import pytest

VOCABULARY = Path(__file__).resolve().parents[1] / "docs" / "vocabulary.md"
#: Mappings whose keys are data (curve names, polynomial parts), not vocabulary.
DATA_MAPPINGS = ("distance_to_boundaries", "coefficients")


def documented() -> set[str]:
    """The keys of the vocabulary's tables: every `key` in a row's first cell, `<i>` as a pattern."""
    keys = set()
    for line in VOCABULARY.read_text().splitlines():
        if line.startswith("| `"):
            keys |= set(re.findall(r"`([^`]+)`", line.split(" | ")[0]))
    return keys


def _collect(obj, out: set) -> set:
    if isinstance(obj, dict):
        for k, v in obj.items():
            out.add(k)
            if k not in DATA_MAPPINGS:
                _collect(v, out)
    elif isinstance(obj, list):
        for v in obj:
            _collect(v, out)
    return out


def _in(key: str, keys: set[str]) -> bool:
    if key in keys:
        return True
    return any("<i>" in k and re.fullmatch(re.escape(k).replace("<i>", r"\d+"), key) for k in keys)


@pytest.fixture(scope="module")
def emitted(tmp_path_factory) -> dict[str, set[str]]:
    """Keys by source, from real runs of the commands (small settings where a run is costly)."""
    from evaluation.cli import main as evaluation
    from platoon.cli import main as platoon
    from profiles.cli import main as profiles

    tmp = tmp_path_factory.mktemp("vocabulary")

    def run(main, argv) -> dict:
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf):
            assert main(argv) == 0
        return json.loads(buf.getvalue())

    out = {
        "platoon simulate --json": run(platoon, ["simulate", "fig16", "--json", "--out", str(tmp / "sim")]),
        "evaluation compare --json": run(evaluation, ["compare", "fig16", "--json", "--out", str(tmp / "cmp")]),
        "profiles show --json": run(profiles, ["show", "smooth", "--json"]),
        "profiles table2 --json": run(profiles, ["table2", "--json"]),
        "profiles optimise --json": run(profiles, ["optimise", "--points", "2", "--intervals", "40", "--json",
                                                   "--out", str(tmp / "opt")]),
        "platoon design --json": run(platoon, ["design", "--json"]),
    }
    keys = {name: _collect(doc, set()) for name, doc in out.items()}
    for name in ("sim/summary.json",):
        keys[name] = _collect(json.loads((tmp / name).read_text()), set())
    for name in ("cmp/compare.csv", "opt/front.csv", "opt/references.csv"):
        with open(tmp / name, newline="") as fh:
            keys[name] = set(next(csv.reader(fh)))
    with np.load(tmp / "sim" / "trajectories.npz") as npz:
        keys["sim/trajectories.npz"] = set(npz.files)
    return keys


def test_every_emitted_key_is_in_the_vocabulary(emitted):
    keys = documented()
    missing = {src: sorted(k for k in ks if not _in(k, keys)) for src, ks in emitted.items()}
    assert not any(missing.values()), missing


def test_pareto_records_and_claims_are_in_the_vocabulary():
    """Records whose runs are costly: a Pareto point built from a real fig16 evaluation, a claim."""
    from evaluation.claims import Claim
    from evaluation.compare import run_scenario
    from evaluation.pareto import ParetoPoint

    res = run_scenario("fig16")
    rec = ParetoPoint("smooth", "smooth", res.scenario.profile, res.rows, res.summary).as_dict()
    claim = Claim("Fig. 1", "x", "1", "1", "=", True).as_dict()
    keys = documented()
    assert [k for k in (*rec, *claim, *res.summary) if not _in(k, keys)] == []


UNIT = re.compile(r"_(s|m|mps|mps2|mps3|mps2_per_ms|mps175|m2ps5|1ps|1ps2|1ps3|radps|deg|pct)$")


def test_vocabulary_units_match_key_suffixes():
    """A row with a unit names keys that end in it; a dimensionless row names keys without one."""
    for line in VOCABULARY.read_text().splitlines():
        if not line.startswith("| `"):
            continue
        cells = line.split(" | ")
        unit = cells[1].strip()
        for key in re.findall(r"`([^`]+)`", cells[0]):
            if unit == "-":
                assert not UNIT.search(key), f"{key}: dimensionless but carries a unit suffix"
            elif unit != "mixed":
                assert UNIT.search(key.replace("<i>", "1")), f"{key}: unit {unit} but no unit suffix"
