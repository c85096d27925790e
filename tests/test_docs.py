"""The documentation site builds with warnings as errors, and documents every public module.

The build (sphinx-build -W, the gallery's examples executed) takes one to two minutes, so it runs
only with ``DOCS_BUILD=1`` (CI sets it) and needs the ``docs`` extra (``pip install '.[docs]'``).
The module check is instant and always runs: a new module without its ``automodule`` on the API
page would silently have no reference documentation.
"""

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
PACKAGES = ("profiles", "platoon", "evaluation")


def public_modules() -> set[str]:
    """Every module of the three packages whose name (and whose package's) has no leading underscore."""
    out = set()
    for pkg in PACKAGES:
        for path in (ROOT / pkg).rglob("*.py"):
            parts = path.relative_to(ROOT).with_suffix("").parts
            if parts[-1] == "__init__":
                parts = parts[:-1]
            if parts[-1] == "__main__" or any(p.startswith("_") for p in parts) or "__pycache__" in parts:
                continue
            out.add(".".join(parts))
    return out


def documented_modules() -> set[str]:
    text = "\n".join(p.read_text() for p in (DOCS / "api").glob("*.rst"))
    return set(re.findall(r"^\.\. automodule:: (\S+)", text, flags=re.M))


def test_every_public_module_is_on_an_api_page():
    missing = sorted(public_modules() - documented_modules())
    assert not missing, f"add an automodule for each to docs/api/<package>.rst: {', '.join(missing)}"
    stale = sorted(documented_modules() - public_modules())
    assert not stale, f"docs/api names modules that do not exist: {', '.join(stale)}"


@pytest.mark.skipif(os.environ.get("DOCS_BUILD") != "1", reason="the docs build runs with DOCS_BUILD=1")
def test_docs_build_without_warnings(tmp_path):
    pytest.importorskip("sphinx", reason="needs the docs extra: pip install '.[docs]'")
    env = {**os.environ, "MPLBACKEND": "Agg", "PYTHONHASHSEED": "0"}
    cmd = [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html",
           "-d", str(tmp_path / "doctrees"), str(DOCS), str(tmp_path / "html")]
    proc = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, f"sphinx-build -W failed ({proc.returncode}):\n{proc.stderr[-20000:]}"
    html = tmp_path / "html"
    for page in ("index", "getting-started", "model", "scenarios", "sweeps", "vocabulary",
                 "api/profiles", "api/platoon", "api/evaluation", "auto_examples/index"):
        assert (html / f"{page}.html").is_file(), page
    examples = sorted((DOCS / "examples").glob("plot_*.py"))
    assert len(examples) >= 5
    for ex in examples:
        assert (html / "auto_examples" / f"{ex.stem}.html").is_file(), ex.name
        # every example draws at least one figure
        assert list((html / "_images").glob(f"sphx_glr_{ex.stem}_0*.png")), ex.name
