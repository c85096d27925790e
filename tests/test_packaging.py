"""What `pip install .` ships: every package of the source tree and the data files the code reads.

The suite runs from the source tree, where a package missing from pyproject.toml's list still
imports; an installed toolkit would fail on it (``evaluation.convoy_optimal`` once did: the
README's first command stopped at the report's Pareto section). So the list is checked against
the tree here, and the data globs against the files they must match.
"""

from __future__ import annotations

import sys
import tomllib  # the toolkit requires Python >= 3.11
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _setuptools() -> dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]


def test_every_package_of_the_tree_is_shipped():
    cfg = _setuptools()
    listed = set(cfg["packages"])
    found = {".".join(p.parent.relative_to(ROOT).parts) for top in ("profiles", "platoon", "evaluation")
             for p in (ROOT / top).rglob("__init__.py") if "__pycache__" not in p.parts}
    assert found - listed == set(), "packages missing from pyproject.toml [tool.setuptools] packages"
    mapped = {name: ROOT / path for name, path in cfg.get("package-dir", {}).items()}
    for name in listed - found:  # the renamed ones (scenarios/ as platoon.paper_scenarios)
        assert name in mapped and (mapped[name] / "__init__.py").is_file(), name


def test_every_package_data_glob_matches_a_file():
    cfg = _setuptools()
    dirs = {name: ROOT / Path(*name.split(".")) for name in cfg["packages"]}
    dirs.update({name: ROOT / path for name, path in cfg.get("package-dir", {}).items()})
    for name, globs in cfg["package-data"].items():
        for pattern in globs:
            assert list(dirs[name].glob(pattern)), f"{name}: {pattern} matches nothing"


def test_the_installed_toolkit_imports_every_module_and_finds_its_data(tmp_path):
    """Run from outside the tree: under CI's ``pip install .`` this is the installed copy (an
    editable install maps back to the tree): every module imports, the paper's scenarios, the
    sweeps, the drive cycles and the scoring limits are found."""
    import subprocess

    modules = sorted(".".join(p.relative_to(ROOT).with_suffix("").parts).removesuffix(".__init__")
                     for top in ("profiles", "platoon", "evaluation") for p in (ROOT / top).rglob("*.py")
                     if "__pycache__" not in p.parts and p.name != "__main__.py")
    code = f"""
import importlib, sys
for m in {modules!r}:
    importlib.import_module(m)
import platoon
from evaluation import scoring
from evaluation.sweep.spec import load_spec
from platoon.composition import packaged_names
from profiles import cycles
assert len(packaged_names()) >= 10, packaged_names()
platoon.load_scenario("fig16")
load_spec("gains_headway")
cycles.load("us06")
scoring.default_limits()
print(sys.modules["evaluation"].__file__)
"""
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
